// LLM endpoint settings and the command-line flags that set them.
//
// Consumes: flags such as `--llm openai:MODEL [--base-url URL]
// [--api-key-env NAME]`, or an LlmOptions filled in by code. Produces: a
// validated LlmOptions, and from it a ChatClient for the chosen provider
// (MakeChatClient). Errors are ChatError values of kind kConfig.
//
// The API key itself never appears here: the options name the environment
// variable that holds it, and the client reads it once at construction.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "llm/chat.h"
#include "llm/http.h"

namespace rewardc::llm {

enum class Provider {
  kOpenAi,     // OpenAI Chat Completions; also vLLM, llama.cpp server, Ollama /v1
  kAnthropic,  // Anthropic Messages API
};

// The official OpenAI endpoint, the default base URL of the openai provider.
inline constexpr std::string_view kOpenAiDefaultBaseUrl = "https://api.openai.com/v1";
inline constexpr std::string_view kOpenAiDefaultKeyEnv = "OPENAI_API_KEY";
// The anthropic provider has no built-in base URL: pass --base-url.
inline constexpr std::string_view kAnthropicDefaultKeyEnv = "ANTHROPIC_API_KEY";

struct LlmOptions {
  Provider provider = Provider::kOpenAi;
  std::string model;        // required, e.g. "gpt-4o", "llama3.1:8b"
  std::string base_url;     // "" means the provider's default
  std::string api_key_env;  // "" means the provider's default variable

  // Sampling settings the design loop copies into each request (MakeRequest).
  double temperature = 0.7;     // 0 .. 2
  int max_tokens = 2048;        // answer length limit, > 0
  std::optional<int64_t> seed;  // sent where the provider supports it

  TransportOptions transport;  // time-outs, response size limit
  RetryPolicy retry;           // attempts, backoff, jitter seed
};

// "openai" or "anthropic".
std::string_view ProviderName(Provider provider);

// The base URL and key variable in effect (the defaults filled in; the
// base URL without a trailing slash).
std::string EffectiveBaseUrl(const LlmOptions& options);
std::string EffectiveKeyEnv(const LlmOptions& options);

// Parses "PROVIDER:MODEL" (e.g. "openai:gpt-4o", "anthropic:claude-x",
// "openai:llama3.1:8b" — the model is everything after the first colon)
// into options with every other field at its default.
base::Expected<LlmOptions, ChatError> ParseLlmSpec(std::string_view spec);

// Parses the LLM flags, each as `--flag VALUE` or `--flag=VALUE`:
//   --llm PROVIDER:MODEL       required
//   --base-url URL             default per provider (see above)
//   --api-key-env NAME         default OPENAI_API_KEY / ANTHROPIC_API_KEY
//   --temperature X            --max-tokens N
//   --seed N                   sent to the model; also seeds the retry jitter
//   --llm-connect-timeout S    --llm-timeout S (total per attempt)
//   --llm-attempts N           --llm-max-response-bytes N
// Arguments that are not LLM flags go to `rest` when it is given, and are
// an error otherwise. The result is validated (ValidateLlmOptions).
base::Expected<LlmOptions, ChatError> ParseLlmFlags(std::span<const std::string> args,
                                                    std::vector<std::string>* rest = nullptr);

// The options when their ranges and required fields are usable, else a
// kConfig error. Does not look at the environment (the key is checked by
// MakeChatClient).
base::Expected<LlmOptions, ChatError> ValidateLlmOptions(LlmOptions options);

// The API key from the variable EffectiveKeyEnv names, after the options are
// validated (ValidateLlmOptions errors come first). "" is returned for an
// unset or empty variable when the base URL is loopback; otherwise that is a
// kConfig error naming the variable (never a value). What every client's
// Create does before constructing.
base::Expected<std::string, ChatError> ReadApiKey(const LlmOptions& options);

// A request with the options' sampling settings.
ChatRequest MakeRequest(const LlmOptions& options, std::vector<Message> messages);

// Validates the options, reads the API key from the environment and builds
// the provider's client. A missing key is a kConfig error naming the
// variable, except for loopback base URLs, where local servers run keyless.
base::Expected<std::unique_ptr<ChatClient>, ChatError> MakeChatClient(const LlmOptions& options);

}  // namespace rewardc::llm
