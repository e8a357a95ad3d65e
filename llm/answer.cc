#include "llm/answer.h"

#include <fmt/format.h>

#include <utility>

namespace rewardc::llm {

using nlohmann::json;

base::Unexpected<ChatError> ProtocolError(std::string message) {
  ChatError error;
  error.kind = ChatError::Kind::kProtocol;
  error.message = std::move(message);
  return base::Unexpected(std::move(error));
}

base::Expected<json, ChatError> ParseAnswerObject(std::string_view body) {
  json parsed = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded()) {
    return ProtocolError(
        fmt::format("answer is not valid JSON ({} bytes, truncated?)", body.size()));
  }
  if (!parsed.is_object()) return ProtocolError("answer is not a JSON object");
  return parsed;
}

int64_t CountOrZero(const json& object, const char* key) {
  if (!object.is_object() || !object.contains(key)) return 0;
  const json& value = object[key];
  return value.is_number() ? value.get<int64_t>() : 0;
}

std::string StringOrEmpty(const json& object, const char* key) {
  if (!object.is_object() || !object.contains(key)) return "";
  const json& value = object[key];
  return value.is_string() ? value.get<std::string>() : "";
}

}  // namespace rewardc::llm
