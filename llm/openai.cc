#include "llm/openai.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <utility>

#include "llm/answer.h"

namespace rewardc::llm {
using nlohmann::json;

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
  base::Expected<json, ChatError> answer = ParseAnswerObject(body);
  if (!answer) return base::Unexpected(answer.error());
  const json& parsed = answer.value();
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
  response.model = StringOrEmpty(parsed, "model");
  response.finish_reason = StringOrEmpty(choice, "finish_reason");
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
