// The Anthropic Messages client against the fake loopback server.
#include "llm/anthropic.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <nlohmann/json.hpp>

#include "tests/llm/fake_server.h"

namespace rewardc::llm::anthropic_test {
namespace {

using fake_http::AnthropicAnswer;
using fake_http::FakeServer;
using fake_http::ScriptedResponse;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kKeyEnv = "REWARDC_TEST_ANTHROPIC_KEY";
constexpr const char* kKey = "ak-test-4711-do-not-print";

class AnthropicClientTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv(kKeyEnv, kKey, 1); }
  void TearDown() override { unsetenv(kKeyEnv); }

  LlmOptions Options(const FakeServer& server) {
    LlmOptions options;
    options.provider = Provider::kAnthropic;
    options.model = "claude-test";
    options.base_url = server.url() + "/v1";
    options.api_key_env = kKeyEnv;
    options.transport.connect_timeout_seconds = 0.2;
    options.transport.total_timeout_seconds = 2;
    options.retry.max_attempts = 3;
    options.retry.initial_backoff_seconds = 0.01;
    options.retry.max_backoff_seconds = 0.02;
    return options;
  }

  std::unique_ptr<AnthropicClient> MakeClient(const LlmOptions& options) {
    auto created = AnthropicClient::Create(options);
    if (!created) {
      ADD_FAILURE() << created.error().message;
      return nullptr;
    }
    return std::move(created).value();
  }
};

ChatRequest SimpleRequest() {
  ChatRequest request;
  request.messages = {{"system", "Be brief."}, {"user", "Write a reward."}};
  request.temperature = 0.5;
  request.max_tokens = 111;
  request.seed = 3;
  return request;
}

TEST_F(AnthropicClientTest, GoodAnswerAndRequestShape) {
  FakeServer server({ScriptedResponse::Json(AnthropicAnswer("return 1.0", 21, 5, "claude-x"))});
  auto client = MakeClient(Options(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(result.ok()) << result.error().message;
  const ChatResponse& response = result.value();
  EXPECT_EQ(response.content, "return 1.0");
  EXPECT_EQ(response.model, "claude-x");
  EXPECT_EQ(response.finish_reason, "end_turn");
  EXPECT_EQ(response.usage.prompt_tokens, 21);
  EXPECT_EQ(response.usage.completion_tokens, 5);

  const auto received = server.requests();
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0].path, "/v1/messages");
  EXPECT_EQ(received[0].Header("x-api-key"), std::string(kKey));
  EXPECT_EQ(received[0].Header("anthropic-version"), std::string(kAnthropicApiVersion));
  EXPECT_FALSE(received[0].Header("authorization").has_value());
  const nlohmann::json body = nlohmann::json::parse(received[0].body);
  EXPECT_EQ(body["model"], "claude-test");
  EXPECT_EQ(body["system"], "Be brief.");
  EXPECT_EQ(body["max_tokens"], 111);
  EXPECT_DOUBLE_EQ(body["temperature"].get<double>(), 0.5);
  EXPECT_FALSE(body.contains("seed"));
  ASSERT_EQ(body["messages"].size(), 1u);
  EXPECT_EQ(body["messages"][0]["role"], "user");
  EXPECT_EQ(body["messages"][0]["content"], "Write a reward.");
}

TEST_F(AnthropicClientTest, OverloadedIsRetried) {
  FakeServer server({ScriptedResponse::Json(R"({"type":"error","error":{"type":"overloaded_error",)"
                                            R"("message":"Overloaded"}})",
                                            529),
                     ScriptedResponse::Json(AnthropicAnswer("fine now"))});
  auto client = MakeClient(Options(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result.value().attempts, 2);
}

TEST_F(AnthropicClientTest, NoTextContentIsProtocolError) {
  FakeServer server({ScriptedResponse::Json(R"({"content":[],"usage":{}})")});
  auto client = MakeClient(Options(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(!result.ok());
  EXPECT_EQ(result.error().kind, ChatError::Kind::kProtocol);
}

TEST_F(AnthropicClientTest, KeyNotInDescribeOrErrors) {
  FakeServer server({ScriptedResponse::Json(
      std::string(R"({"type":"error","error":{"message":"bad key )") + kKey + R"("}})", 401)});
  auto client = MakeClient(Options(server));
  ASSERT_TRUE(client);
  EXPECT_THAT(client->Describe(), Not(HasSubstr(kKey)));
  EXPECT_THAT(client->Describe(), HasSubstr("anthropic:claude-test"));
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(!result.ok());
  EXPECT_EQ(result.error().http_status, 401);
  EXPECT_THAT(result.error().message, Not(HasSubstr(kKey)));
}

TEST(AnthropicOptionsTest, BaseUrlIsRequired) {
  LlmOptions options;
  options.provider = Provider::kAnthropic;
  options.model = "claude-test";
  auto created = AnthropicClient::Create(options);
  ASSERT_TRUE(!created.ok());
  EXPECT_EQ(created.error().kind, ChatError::Kind::kConfig);
  EXPECT_THAT(created.error().message, HasSubstr("--base-url"));
}

}  // namespace
}  // namespace rewardc::llm::anthropic_test
