#include "llm/anthropic.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <utility>

#include "llm/answer.h"

namespace rewardc::llm {
using nlohmann::json;

std::string AnthropicRequestBody(std::string_view model, const ChatRequest& request) {
  std::string system;
  json messages = json::array();
  for (const Message& message : request.messages) {
    if (message.role == "system") {
      if (!system.empty()) system += "\n\n";
      system += message.content;
    } else {
      messages.push_back({{"role", message.role}, {"content", message.content}});
    }
  }
  json body = {{"model", model},
               {"messages", std::move(messages)},
               {"temperature", request.temperature},
               {"max_tokens", request.max_tokens}};
  if (!system.empty()) body["system"] = system;
  return body.dump(-1, ' ', false, json::error_handler_t::replace);
}

base::Expected<ChatResponse, ChatError> ParseAnthropicResponse(std::string_view body) {
  base::Expected<json, ChatError> answer = ParseAnswerObject(body);
  if (!answer) return base::Unexpected(answer.error());
  const json& parsed = answer.value();
  if (!parsed.contains("content") || !parsed["content"].is_array()) {
    return ProtocolError("answer has no content array");
  }
  // content is a list of blocks; the text ones, in order, are the answer
  // (normally there is exactly one, content[0]).
  ChatResponse response;
  bool any_text = false;
  for (const json& block : parsed["content"]) {
    if (block.is_object() && block.value("type", "") == "text" && block.contains("text") &&
        block["text"].is_string()) {
      response.content += block["text"].get<std::string>();
      any_text = true;
    }
  }
  if (!any_text) return ProtocolError("answer has no text content block");
  response.model = StringOrEmpty(parsed, "model");
  response.finish_reason = StringOrEmpty(parsed, "stop_reason");
  if (parsed.contains("usage")) {
    response.usage.prompt_tokens = CountOrZero(parsed["usage"], "input_tokens");
    response.usage.completion_tokens = CountOrZero(parsed["usage"], "output_tokens");
  }
  return response;
}

base::Expected<std::unique_ptr<AnthropicClient>, ChatError> AnthropicClient::Create(
    const LlmOptions& options) {
  base::Expected<std::string, ChatError> api_key = ReadApiKey(options);
  if (!api_key) return base::Unexpected(api_key.error());
  return std::unique_ptr<AnthropicClient>(new AnthropicClient(options, std::move(api_key).value()));
}

AnthropicClient::AnthropicClient(LlmOptions options, std::string api_key)
    : options_(std::move(options)),
      base_url_(EffectiveBaseUrl(options_)),
      api_key_(std::move(api_key)),
      jitter_(options_.retry.jitter_seed) {}

ChatResult AnthropicClient::Complete(const ChatRequest& request) {
  HttpRequest http;
  http.url = base_url_ + "/messages";
  if (!api_key_.empty()) http.headers.push_back({"x-api-key", api_key_});
  http.headers.push_back({"anthropic-version", std::string(kAnthropicApiVersion)});
  http.body = AnthropicRequestBody(options_.model, request);

  return SendChat(http, options_.transport, options_.retry, jitter_, api_key_,
                  ParseAnthropicResponse);
}

std::string AnthropicClient::Describe() const {
  return fmt::format("anthropic:{} at {} (key from ${}{})", options_.model, base_url_,
                     EffectiveKeyEnv(options_), api_key_.empty() ? ", unset" : "");
}

}  // namespace rewardc::llm
