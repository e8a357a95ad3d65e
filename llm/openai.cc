#include "llm/openai.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <utility>

namespace rewardc::llm {
namespace {

using nlohmann::json;

base::Unexpected<ChatError> ProtocolError(std::string message) {
  ChatError error;
  error.kind = ChatError::Kind::kProtocol;
  error.message = std::move(message);
  return base::Unexpected(std::move(error));
}

// A JSON integer field, or 0 when it is missing or not a number (some local
// servers leave usage out).
int64_t CountOrZero(const json& object, const char* key) {
  if (!object.is_object() || !object.contains(key)) return 0;
  const json& value = object[key];
  return value.is_number() ? value.get<int64_t>() : 0;
}

}  // namespace

std::string OpenAiRequestBody(std::string_view model, const ChatRequest& request) {
  json messages = json::array();
  for (const Message& message : request.messages) {
    messages.push_back({{"role", message.role}, {"content", message.content}});
  }
  json body = {{"model", model},
               {"messages", std::move(messages)},
               {"temperature", request.temperature},
               {"max_tokens", request.max_tokens}};
  if (request.seed) body["seed"] = *request.seed;
  // Replace, not throw, on invalid UTF-8 in prompt text.
  return body.dump(-1, ' ', false, json::error_handler_t::replace);
}

base::Expected<ChatResponse, ChatError> ParseOpenAiResponse(std::string_view body) {
  const json parsed = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded()) {
    return ProtocolError(
        fmt::format("answer is not valid JSON ({} bytes, truncated?)", body.size()));
  }
  if (!parsed.is_object()) return ProtocolError("answer is not a JSON object");
  if (!parsed.contains("choices") || !parsed["choices"].is_array() || parsed["choices"].empty()) {
    return ProtocolError("answer has no choices");
  }
  const json& choice = parsed["choices"][0];
  if (!choice.is_object() || !choice.contains("message") || !choice["message"].is_object()) {
    return ProtocolError("answer's choices[0] has no message");
  }
  const json& message = choice["message"];
  if (!message.contains("content") || !message["content"].is_string()) {
    return ProtocolError("answer's choices[0].message.content is not a string");
  }

  ChatResponse response;
  response.content = message["content"].get<std::string>();
  if (parsed.contains("model") && parsed["model"].is_string()) {
    response.model = parsed["model"].get<std::string>();
  }
  if (choice.contains("finish_reason") && choice["finish_reason"].is_string()) {
    response.finish_reason = choice["finish_reason"].get<std::string>();
  }
  if (parsed.contains("usage")) {
    response.usage.prompt_tokens = CountOrZero(parsed["usage"], "prompt_tokens");
    response.usage.completion_tokens = CountOrZero(parsed["usage"], "completion_tokens");
  }
  return response;
}

base::Expected<std::unique_ptr<OpenAiClient>, ChatError> OpenAiClient::Create(
    const LlmOptions& options) {
  base::Expected<std::string, ChatError> api_key = ReadApiKey(options);
  if (!api_key) return base::Unexpected(api_key.error());
  return std::unique_ptr<OpenAiClient>(new OpenAiClient(options, std::move(api_key).value()));
}

OpenAiClient::OpenAiClient(LlmOptions options, std::string api_key)
    : options_(std::move(options)),
      base_url_(EffectiveBaseUrl(options_)),
      api_key_(std::move(api_key)),
      jitter_(options_.retry.jitter_seed) {}

ChatResult OpenAiClient::Complete(const ChatRequest& request) {
  HttpRequest http;
  http.url = base_url_ + "/chat/completions";
  if (!api_key_.empty()) http.headers.push_back({"Authorization", "Bearer " + api_key_});
  http.body = OpenAiRequestBody(options_.model, request);

  return SendChat(http, options_.transport, options_.retry, jitter_, api_key_, ParseOpenAiResponse);
}

std::string OpenAiClient::Describe() const {
  return fmt::format("openai:{} at {} (key from ${}{})", options_.model, base_url_,
                     EffectiveKeyEnv(options_), api_key_.empty() ? ", unset" : "");
}

}  // namespace rewardc::llm
