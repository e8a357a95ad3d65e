// A ChatClient for the OpenAI Chat Completions protocol, which vLLM,
// llama.cpp's server and Ollama's /v1 endpoint speak as well.
//
// Consumes: a ChatRequest. Produces: the first choice's message content, the
// reported model, finish reason and token usage, or a ChatError. Sends
// POST {base_url}/chat/completions with {model, messages, temperature,
// max_tokens, seed?} and `Authorization: Bearer KEY` when a key is set;
// retries per the options' RetryPolicy (llm/http.h).
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "llm/chat.h"
#include "llm/http.h"
#include "llm/options.h"

namespace rewardc::llm {

class OpenAiClient final : public ChatClient {
 public:
  // Validates the options and reads the key from the variable they name
  // (EffectiveKeyEnv). A missing or empty key is a kConfig error unless the
  // base URL is loopback.
  static base::Expected<std::unique_ptr<OpenAiClient>, ChatError> Create(const LlmOptions& options);

  ChatResult Complete(const ChatRequest& request) override;
  // "openai:MODEL at BASE_URL (key from $NAME)"; never the key itself.
  std::string Describe() const override;

 private:
  OpenAiClient(LlmOptions options, std::string api_key);

  LlmOptions options_;
  std::string base_url_;  // without a trailing slash
  std::string api_key_;   // may be empty for local servers; never printed
  Jitter jitter_;
};

// The request body for `request` (exposed for tests).
std::string OpenAiRequestBody(std::string_view model, const ChatRequest& request);

// Reads a Chat Completions answer body; kProtocol errors for invalid JSON,
// no choices or a missing message content (exposed for tests).
base::Expected<ChatResponse, ChatError> ParseOpenAiResponse(std::string_view body);

}  // namespace rewardc::llm
