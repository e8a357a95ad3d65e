// The interface between the design loop and a language model.
//
// Consumes: a chat request (messages, sampling settings). Produces: the
// model's answer with token usage, or an error that says whether retrying
// could help. Implementations: an OpenAI-compatible HTTP client (llm/openai.h)
// and, in design/, a replay of a recorded session.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "base/status.h"

namespace rewardc::llm {

struct Message {
  std::string role;  // "system" | "user" | "assistant"
  std::string content;
};

struct Usage {
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
  int64_t total() const { return prompt_tokens + completion_tokens; }
};

struct ChatRequest {
  std::vector<Message> messages;
  double temperature = 0.7;
  int max_tokens = 2048;
  std::optional<int64_t> seed;  // passed on where the provider supports it
};

struct ChatResponse {
  std::string content;        // the answer text
  std::string model;          // as the server reports it
  std::string finish_reason;  // "stop", "length", ...
  Usage usage;
  int attempts = 1;    // requests sent, retries included
  double seconds = 0;  // wall time, retries included
};

struct ChatError {
  enum class Kind {
    kNetwork,   // connection refused, DNS, reset
    kTimeout,   // connect or total time-out
    kHttp,      // a non-success status
    kProtocol,  // a body that is not the expected JSON
    kConfig,    // bad settings (missing API key, malformed URL)
  };
  Kind kind = Kind::kNetwork;
  int http_status = 0;  // kHttp
  std::string message;  // one line, never containing the API key
  int attempts = 1;
};

using ChatResult = base::Expected<ChatResponse, ChatError>;

class ChatClient {
 public:
  virtual ~ChatClient() = default;
  virtual ChatResult Complete(const ChatRequest& request) = 0;
  // "openai:gpt-4o at https://..." (no secrets)
  virtual std::string Describe() const = 0;
};

}  // namespace rewardc::llm
