// A ChatClient for Anthropic's Messages API.
//
// Consumes: a ChatRequest. Produces: the answer's text blocks joined, the
// reported model, stop reason and token usage, or a ChatError. Sends
// POST {base_url}/messages with {model, system?, messages, temperature,
// max_tokens} and the headers `x-api-key` and `anthropic-version`. System
// messages move to the top-level `system` field (joined by blank lines);
// the seed is not sent, as the API has none. There is no built-in base URL:
// the options must set one. Retries as llm/http.h describes.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "llm/chat.h"
#include "llm/http.h"
#include "llm/options.h"

namespace rewardc::llm {

// The API version this client speaks, sent as `anthropic-version`.
inline constexpr std::string_view kAnthropicApiVersion = "2023-06-01";

class AnthropicClient final : public ChatClient {
 public:
  // Validates the options (a base URL is required) and reads the key from
  // the variable they name; a missing key is a kConfig error unless the
  // base URL is loopback.
  static base::Expected<std::unique_ptr<AnthropicClient>, ChatError> Create(
      const LlmOptions& options);

  ChatResult Complete(const ChatRequest& request) override;
  // "anthropic:MODEL at BASE_URL (key from $NAME)"; never the key itself.
  std::string Describe() const override;

 private:
  AnthropicClient(LlmOptions options, std::string api_key);

  LlmOptions options_;
  std::string base_url_;  // without a trailing slash
  std::string api_key_;   // never printed
  Jitter jitter_;
};

// The request body for `request` (exposed for tests).
std::string AnthropicRequestBody(std::string_view model, const ChatRequest& request);

// Reads a Messages answer body; kProtocol errors for invalid JSON or an
// answer without text content (exposed for tests).
base::Expected<ChatResponse, ChatError> ParseAnthropicResponse(std::string_view body);

}  // namespace rewardc::llm
