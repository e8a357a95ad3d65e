// Reading a provider's answer body: the JSON steps both clients share.
//
// Consumes: the body of a 2xx answer (llm/http.h has dealt with the status).
// Produces: the parsed top-level object, or a kProtocol ChatError saying why
// the body is not one; and small readers for optional fields. Each provider
// file (llm/openai.cc, llm/anthropic.cc) keeps its own format: where the
// text, the stop reason and the token counts sit. Internal to llm/.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "llm/chat.h"

namespace rewardc::llm {

// A kProtocol error: the answer is not what the protocol promises.
base::Unexpected<ChatError> ProtocolError(std::string message);

// The body parsed as a JSON object; kProtocol when it is not valid JSON
// (often a truncated answer) or not an object.
base::Expected<nlohmann::json, ChatError> ParseAnswerObject(std::string_view body);

// A JSON integer field, or 0 when it is missing or not a number (some local
// servers leave usage out).
int64_t CountOrZero(const nlohmann::json& object, const char* key);

// A string field, or "" when it is missing or not a string.
std::string StringOrEmpty(const nlohmann::json& object, const char* key);

}  // namespace rewardc::llm
