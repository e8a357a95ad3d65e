// Parsing and validating the --llm flags; building clients from them.
#include "llm/options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

namespace rewardc::llm::options_test {
namespace {

using ::testing::HasSubstr;

const ChatError& ErrorOf(const base::Expected<LlmOptions, ChatError>& parsed) {
  static const ChatError kNone{};
  if (parsed.ok()) {
    ADD_FAILURE() << "expected an error";
    return kNone;
  }
  return parsed.error();
}

TEST(ParseLlmSpecTest, OpenAiWithDefaults) {
  auto parsed = ParseLlmSpec("openai:gpt-4o");
  ASSERT_TRUE(parsed.ok());
  const LlmOptions& options = parsed.value();
  EXPECT_EQ(options.provider, Provider::kOpenAi);
  EXPECT_EQ(options.model, "gpt-4o");
  EXPECT_EQ(EffectiveBaseUrl(options), kOpenAiDefaultBaseUrl);
  EXPECT_EQ(EffectiveKeyEnv(options), "OPENAI_API_KEY");
  EXPECT_EQ(options.retry.max_attempts, 5);
  EXPECT_EQ(options.transport.max_response_bytes, 8 << 20);
}

TEST(ParseLlmSpecTest, ModelMayContainColons) {
  auto parsed = ParseLlmSpec("openai:llama3.1:8b");
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(parsed.value().model, "llama3.1:8b");
}

TEST(ParseLlmSpecTest, UnknownProvider) {
  const ChatError error = ErrorOf(ParseLlmSpec("gemini:pro"));
  EXPECT_EQ(error.kind, ChatError::Kind::kConfig);
  EXPECT_THAT(error.message, HasSubstr("unknown provider `gemini`"));
}

TEST(ParseLlmSpecTest, MissingModel) {
  EXPECT_THAT(ErrorOf(ParseLlmSpec("openai:")).message, HasSubstr("names no model"));
  EXPECT_THAT(ErrorOf(ParseLlmSpec("openai")).message, HasSubstr("PROVIDER:MODEL"));
}

TEST(ParseLlmFlagsTest, AllFlags) {
  const std::vector<std::string> args = {"--llm",
                                         "openai:qwen",
                                         "--base-url=http://localhost:8000/v1/",
                                         "--api-key-env",
                                         "MY_KEY",
                                         "--temperature",
                                         "0.3",
                                         "--max-tokens",
                                         "900",
                                         "--seed",
                                         "17",
                                         "--llm-timeout",
                                         "45",
                                         "--llm-connect-timeout=3",
                                         "--llm-attempts",
                                         "2",
                                         "--llm-max-response-bytes",
                                         "1000000"};
  auto parsed = ParseLlmFlags(args);
  ASSERT_TRUE(parsed.ok()) << ErrorOf(parsed).message;
  const LlmOptions& options = parsed.value();
  EXPECT_EQ(options.model, "qwen");
  EXPECT_EQ(EffectiveBaseUrl(options), "http://localhost:8000/v1");
  EXPECT_EQ(EffectiveKeyEnv(options), "MY_KEY");
  EXPECT_DOUBLE_EQ(options.temperature, 0.3);
  EXPECT_EQ(options.max_tokens, 900);
  EXPECT_EQ(options.seed, 17);
  EXPECT_DOUBLE_EQ(options.transport.total_timeout_seconds, 45);
  EXPECT_DOUBLE_EQ(options.transport.connect_timeout_seconds, 3);
  EXPECT_EQ(options.retry.max_attempts, 2);
  EXPECT_EQ(options.transport.max_response_bytes, 1000000);

  const ChatRequest request = MakeRequest(options, {{"user", "hi"}});
  EXPECT_DOUBLE_EQ(request.temperature, 0.3);
  EXPECT_EQ(request.max_tokens, 900);
  EXPECT_EQ(request.seed, 17);
}

TEST(ParseLlmFlagsTest, OtherArgumentsGoToRest) {
  const std::vector<std::string> args = {"design", "--llm", "openai:m", "--rounds", "3"};
  std::vector<std::string> rest;
  auto parsed = ParseLlmFlags(args, &rest);
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(rest, (std::vector<std::string>{"design", "--rounds", "3"}));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(args)).message, HasSubstr("unknown LLM option `design`"));
}

TEST(ParseLlmFlagsTest, Errors) {
  using Args = std::vector<std::string>;
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{})).message, HasSubstr("no --llm"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm"})).message, HasSubstr("needs a value"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "nope:x"})).message,
              HasSubstr("unknown provider"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "openai:"})).message,
              HasSubstr("names no model"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "openai:m", "--temperature", "hot"})).message,
              HasSubstr("--temperature `hot` is not a number"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "openai:m", "--temperature", "5"})).message,
              HasSubstr("outside 0..2"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "openai:m", "--max-tokens", "0"})).message,
              HasSubstr("positive integer"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "openai:m", "--base-url", "ftp://x"})).message,
              HasSubstr("http://"));
  EXPECT_THAT(ErrorOf(ParseLlmFlags(Args{"--llm", "anthropic:m"})).message,
              HasSubstr("--base-url"));
}

TEST(MakeChatClientTest, BuildsEitherProvider) {
  setenv("REWARDC_TEST_FACTORY_KEY", "k-123", 1);
  LlmOptions options;
  options.model = "m";
  options.base_url = "http://127.0.0.1:9/v1";
  options.api_key_env = "REWARDC_TEST_FACTORY_KEY";
  auto openai = MakeChatClient(options);
  ASSERT_TRUE(openai.ok());
  EXPECT_EQ(openai.value()->Describe(),
            "openai:m at http://127.0.0.1:9/v1 (key from $REWARDC_TEST_FACTORY_KEY)");
  options.provider = Provider::kAnthropic;
  auto anthropic = MakeChatClient(options);
  ASSERT_TRUE(anthropic.ok());
  EXPECT_THAT(anthropic.value()->Describe(), HasSubstr("anthropic:m"));
  unsetenv("REWARDC_TEST_FACTORY_KEY");
}

}  // namespace
}  // namespace rewardc::llm::options_test
