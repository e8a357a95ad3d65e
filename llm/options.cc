#include "llm/options.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "llm/anthropic.h"
#include "llm/openai.h"

namespace rewardc::llm {
namespace {

base::Unexpected<ChatError> ConfigError(std::string message) {
  ChatError error;
  error.kind = ChatError::Kind::kConfig;
  error.message = std::move(message);
  error.attempts = 0;
  return base::Unexpected(std::move(error));
}

bool ParseInt(std::string_view text, int64_t* out) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, *out);
  return ec == std::errc() && ptr == end && !text.empty();
}

bool ParseDouble(std::string_view text, double* out) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, *out);
  return ec == std::errc() && ptr == end && !text.empty() && std::isfinite(*out);
}

// The flags ParseLlmFlags knows, each taking one value.
enum class Flag {
  kLlm,
  kBaseUrl,
  kApiKeyEnv,
  kTemperature,
  kMaxTokens,
  kSeed,
  kConnectTimeout,
  kTimeout,
  kAttempts,
  kMaxResponseBytes,
};

std::optional<Flag> LookUpFlag(std::string_view name) {
  static constexpr std::pair<std::string_view, Flag> kFlags[] = {
      {"--llm", Flag::kLlm},
      {"--base-url", Flag::kBaseUrl},
      {"--api-key-env", Flag::kApiKeyEnv},
      {"--temperature", Flag::kTemperature},
      {"--max-tokens", Flag::kMaxTokens},
      {"--seed", Flag::kSeed},
      {"--llm-connect-timeout", Flag::kConnectTimeout},
      {"--llm-timeout", Flag::kTimeout},
      {"--llm-attempts", Flag::kAttempts},
      {"--llm-max-response-bytes", Flag::kMaxResponseBytes},
  };
  for (const auto& [flag_name, flag] : kFlags) {
    if (flag_name == name) return flag;
  }
  return std::nullopt;
}

}  // namespace

std::string_view ProviderName(Provider provider) {
  switch (provider) {
    case Provider::kOpenAi: return "openai";
    case Provider::kAnthropic: return "anthropic";
  }
  return "unknown";
}

std::string EffectiveBaseUrl(const LlmOptions& options) {
  std::string url = options.base_url;
  if (url.empty() && options.provider == Provider::kOpenAi) url = kOpenAiDefaultBaseUrl;
  while (url.ends_with('/')) url.pop_back();
  return url;
}

std::string EffectiveKeyEnv(const LlmOptions& options) {
  if (!options.api_key_env.empty()) return options.api_key_env;
  return std::string(options.provider == Provider::kAnthropic ? kAnthropicDefaultKeyEnv
                                                              : kOpenAiDefaultKeyEnv);
}

base::Expected<LlmOptions, ChatError> ParseLlmSpec(std::string_view spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string_view::npos) {
    return ConfigError(fmt::format(
        "--llm `{}` is not PROVIDER:MODEL (e.g. openai:gpt-4o or anthropic:MODEL)", spec));
  }
  const std::string_view provider = spec.substr(0, colon);
  const std::string_view model = spec.substr(colon + 1);
  LlmOptions options;
  if (provider == "openai") {
    options.provider = Provider::kOpenAi;
  } else if (provider == "anthropic") {
    options.provider = Provider::kAnthropic;
  } else {
    return ConfigError(fmt::format(
        "--llm: unknown provider `{}` (known: openai, anthropic; vLLM, llama.cpp and Ollama "
        "use openai with --base-url)",
        provider));
  }
  if (model.empty()) {
    return ConfigError(fmt::format("--llm `{}` names no model (write {}:MODEL)", spec, provider));
  }
  options.model = std::string(model);
  return options;
}

base::Expected<LlmOptions, ChatError> ParseLlmFlags(std::span<const std::string> args,
                                                    std::vector<std::string>* rest) {
  // The --llm flag decides the provider, so collect every value first.
  std::vector<std::pair<Flag, std::string>> values;
  std::optional<std::string> spec;
  for (size_t i = 0; i < args.size(); ++i) {
    std::string_view arg = args[i];
    std::string_view name = arg;
    std::optional<std::string> value;
    if (size_t eq = arg.find('='); arg.starts_with("--") && eq != std::string_view::npos) {
      name = arg.substr(0, eq);
      value = std::string(arg.substr(eq + 1));
    }
    std::optional<Flag> flag = LookUpFlag(name);
    if (!flag) {
      if (rest == nullptr) return ConfigError(fmt::format("unknown LLM option `{}`", arg));
      rest->push_back(args[i]);
      continue;
    }
    if (!value) {
      if (i + 1 >= args.size()) return ConfigError(fmt::format("{} needs a value", name));
      value = args[++i];
    }
    if (*flag == Flag::kLlm) {
      spec = *value;
    } else {
      values.emplace_back(*flag, *value);
    }
  }
  if (!spec) return ConfigError("no --llm PROVIDER:MODEL given");

  base::Expected<LlmOptions, ChatError> parsed = ParseLlmSpec(*spec);
  if (!parsed) return parsed;
  LlmOptions options = std::move(parsed).value();
  for (const auto& [flag, value] : values) {
    int64_t integer = 0;
    double number = 0;
    auto bad = [&](std::string_view name, std::string_view expected) {
      return ConfigError(fmt::format("{} `{}` is not {}", name, value, expected));
    };
    switch (flag) {
      case Flag::kLlm: break;
      case Flag::kBaseUrl: options.base_url = value; break;
      case Flag::kApiKeyEnv: options.api_key_env = value; break;
      case Flag::kTemperature:
        if (!ParseDouble(value, &number)) return bad("--temperature", "a number");
        options.temperature = number;
        break;
      case Flag::kMaxTokens:
        if (!ParseInt(value, &integer) || integer <= 0 || integer > INT32_MAX) {
          return bad("--max-tokens", "a positive integer");
        }
        options.max_tokens = static_cast<int>(integer);
        break;
      case Flag::kSeed:
        if (!ParseInt(value, &integer)) return bad("--seed", "an integer");
        options.seed = integer;
        options.retry.jitter_seed = static_cast<uint64_t>(integer);
        break;
      case Flag::kConnectTimeout:
        if (!ParseDouble(value, &number))
          return bad("--llm-connect-timeout", "a number of seconds");
        options.transport.connect_timeout_seconds = number;
        break;
      case Flag::kTimeout:
        if (!ParseDouble(value, &number)) return bad("--llm-timeout", "a number of seconds");
        options.transport.total_timeout_seconds = number;
        break;
      case Flag::kAttempts:
        if (!ParseInt(value, &integer) || integer <= 0 || integer > 100) {
          return bad("--llm-attempts", "an integer in 1..100");
        }
        options.retry.max_attempts = static_cast<int>(integer);
        break;
      case Flag::kMaxResponseBytes:
        if (!ParseInt(value, &integer)) return bad("--llm-max-response-bytes", "an integer");
        options.transport.max_response_bytes = integer;
        break;
    }
  }
  return ValidateLlmOptions(std::move(options));
}

base::Expected<LlmOptions, ChatError> ValidateLlmOptions(LlmOptions options) {
  if (options.model.empty()) return ConfigError("no model given (--llm PROVIDER:MODEL)");
  if (options.provider == Provider::kAnthropic && options.base_url.empty()) {
    return ConfigError("the anthropic provider has no built-in endpoint: give --base-url");
  }
  const std::string url = EffectiveBaseUrl(options);
  if (!url.starts_with("http://") && !url.starts_with("https://")) {
    return ConfigError(fmt::format("--base-url `{}` must start with http:// or https://", url));
  }
  if (options.api_key_env.find_first_of("= \t\n") != std::string::npos) {
    return ConfigError(
        fmt::format("--api-key-env `{}` is not an environment variable name", options.api_key_env));
  }
  if (!(options.temperature >= 0 && options.temperature <= 2)) {
    return ConfigError(fmt::format("temperature {} is outside 0..2", options.temperature));
  }
  if (options.max_tokens <= 0) {
    return ConfigError(fmt::format("max_tokens {} must be positive", options.max_tokens));
  }
  const TransportOptions& transport = options.transport;
  if (!(transport.connect_timeout_seconds > 0) || !(transport.total_timeout_seconds > 0)) {
    return ConfigError("LLM time-outs must be positive numbers of seconds");
  }
  if (transport.max_response_bytes <= 0) {
    return ConfigError("max_response_bytes must be positive");
  }
  const RetryPolicy& retry = options.retry;
  if (retry.max_attempts < 1) return ConfigError("max_attempts must be at least 1");
  if (!(retry.initial_backoff_seconds >= 0) || !(retry.backoff_multiplier >= 1) ||
      !(retry.max_backoff_seconds >= 0) || !(retry.max_retry_after_seconds >= 0)) {
    return ConfigError(
        "retry backoff settings must be non-negative, with a multiplier of at least 1");
  }
  return options;
}

base::Expected<std::string, ChatError> ReadApiKey(const LlmOptions& options) {
  if (auto valid = ValidateLlmOptions(options); !valid) return base::Unexpected(valid.error());
  const std::string key_env = EffectiveKeyEnv(options);
  const std::string base_url = EffectiveBaseUrl(options);
  const char* key = std::getenv(key_env.c_str());
  if (key != nullptr && key[0] != '\0') return std::string(key);
  if (IsLoopbackUrl(base_url)) return std::string();
  return ConfigError(
      fmt::format("environment variable {} is not set or empty; it must hold the API key for {} "
                  "(only loopback servers may run without a key)",
                  key_env, base_url));
}

ChatRequest MakeRequest(const LlmOptions& options, std::vector<Message> messages) {
  ChatRequest request;
  request.messages = std::move(messages);
  request.temperature = options.temperature;
  request.max_tokens = options.max_tokens;
  request.seed = options.seed;
  return request;
}

base::Expected<std::unique_ptr<ChatClient>, ChatError> MakeChatClient(const LlmOptions& options) {
  auto upcast = [](auto created) -> base::Expected<std::unique_ptr<ChatClient>, ChatError> {
    if (!created) return base::Unexpected(created.error());
    return std::unique_ptr<ChatClient>(std::move(created).value());
  };
  switch (options.provider) {
    case Provider::kOpenAi: return upcast(OpenAiClient::Create(options));
    case Provider::kAnthropic: return upcast(AnthropicClient::Create(options));
  }
  return ConfigError("unknown provider");
}

}  // namespace rewardc::llm
