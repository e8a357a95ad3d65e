// The OpenAI-compatible client against the fake loopback server.
#include "llm/openai.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "tests/llm/fake_server.h"

namespace rewardc::llm::openai_test {
namespace {

using fake_http::FakeServer;
using fake_http::OpenAiAnswer;
using fake_http::ScriptedResponse;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kKeyEnv = "REWARDC_TEST_OPENAI_KEY";
constexpr const char* kKey = "sk-test-Zq81-very-secret-value";

// Short time-outs and tiny backoffs keep the suite fast.
LlmOptions FastOptions(const FakeServer& server) {
  LlmOptions options;
  options.model = "test-model";
  options.base_url = server.url() + "/v1";
  options.api_key_env = kKeyEnv;
  options.transport.connect_timeout_seconds = 0.2;
  options.transport.total_timeout_seconds = 2;
  options.retry.max_attempts = 3;
  options.retry.initial_backoff_seconds = 0.01;
  options.retry.max_backoff_seconds = 0.02;
  options.retry.max_retry_after_seconds = 1;
  options.retry.jitter_seed = 7;
  return options;
}

ChatRequest SimpleRequest() {
  ChatRequest request;
  request.messages = {{"system", "You write reward functions."}, {"user", "Hover at 1 m."}};
  request.temperature = 0.25;
  request.max_tokens = 321;
  return request;
}

class OpenAiClientTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv(kKeyEnv, kKey, 1); }
  void TearDown() override { unsetenv(kKeyEnv); }

  std::unique_ptr<OpenAiClient> MakeClient(const LlmOptions& options) {
    auto created = OpenAiClient::Create(options);
    if (!created) {
      ADD_FAILURE() << created.error().message;
      return nullptr;
    }
    return std::move(created).value();
  }
};

const ChatError& ErrorOf(const ChatResult& result) {
  static const ChatError kNone{};
  if (result.ok()) {
    ADD_FAILURE() << "expected an error, got an answer";
    return kNone;
  }
  return result.error();
}

TEST_F(OpenAiClientTest, GoodAnswer) {
  FakeServer server({ScriptedResponse::Json(OpenAiAnswer("def reward(): ...", 12, 34, "m-1"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(result.ok()) << ErrorOf(result).message;
  const ChatResponse& response = result.value();
  EXPECT_EQ(response.content, "def reward(): ...");
  EXPECT_EQ(response.model, "m-1");
  EXPECT_EQ(response.finish_reason, "stop");
  EXPECT_EQ(response.usage.prompt_tokens, 12);
  EXPECT_EQ(response.usage.completion_tokens, 34);
  EXPECT_EQ(response.usage.total(), 46);
  EXPECT_EQ(response.attempts, 1);
}

TEST_F(OpenAiClientTest, RequestCarriesBodyAndKey) {
  FakeServer server({ScriptedResponse::Json(OpenAiAnswer("ok"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ChatRequest request = SimpleRequest();
  request.seed = 99;
  ASSERT_TRUE(client->Complete(request).ok());

  std::vector<fake_http::ReceivedRequest> received = server.requests();
  ASSERT_EQ(received.size(), 1u);
  EXPECT_EQ(received[0].method, "POST");
  EXPECT_EQ(received[0].path, "/v1/chat/completions");
  EXPECT_EQ(received[0].Header("authorization"), std::string("Bearer ") + kKey);
  EXPECT_THAT(received[0].Header("content-type").value_or(""), HasSubstr("application/json"));

  const nlohmann::json body = nlohmann::json::parse(received[0].body);
  EXPECT_EQ(body["model"], "test-model");
  EXPECT_DOUBLE_EQ(body["temperature"].get<double>(), 0.25);
  EXPECT_EQ(body["max_tokens"], 321);
  EXPECT_EQ(body["seed"], 99);
  ASSERT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["messages"][0]["role"], "system");
  EXPECT_EQ(body["messages"][0]["content"], "You write reward functions.");
  EXPECT_EQ(body["messages"][1]["role"], "user");
  EXPECT_EQ(body["messages"][1]["content"], "Hover at 1 m.");
}

TEST_F(OpenAiClientTest, NoSeedFieldWhenUnset) {
  FakeServer server({ScriptedResponse::Json(OpenAiAnswer("ok"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Complete(SimpleRequest()).ok());
  EXPECT_FALSE(nlohmann::json::parse(server.requests().at(0).body).contains("seed"));
}

TEST_F(OpenAiClientTest, RetryAfterIsHonoured) {
  ScriptedResponse busy = ScriptedResponse::Json(R"({"error":{"message":"slow down"}})", 429);
  busy.headers.emplace_back("Retry-After", "0.2");
  FakeServer server({busy, ScriptedResponse::Json(OpenAiAnswer("after the wait"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  const auto start = std::chrono::steady_clock::now();
  ChatResult result = client->Complete(SimpleRequest());
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(result.ok()) << ErrorOf(result).message;
  EXPECT_EQ(result.value().content, "after the wait");
  EXPECT_EQ(result.value().attempts, 2);
  EXPECT_GE(elapsed, 0.2);
  EXPECT_EQ(server.request_count(), 2);
}

TEST_F(OpenAiClientTest, ServerErrorIsRetried) {
  FakeServer server({ScriptedResponse::Json(R"({"error":{"message":"boom"}})", 500),
                     ScriptedResponse::Json(OpenAiAnswer("second time lucky"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(result.ok()) << ErrorOf(result).message;
  EXPECT_EQ(result.value().content, "second time lucky");
  EXPECT_EQ(result.value().attempts, 2);
}

TEST_F(OpenAiClientTest, PersistentServerErrorGivesUpAfterMaxAttempts) {
  ScriptedResponse boom = ScriptedResponse::Json(R"({"error":{"message":"overloaded"}})", 503);
  FakeServer server({boom, boom, boom, boom});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kHttp);
  EXPECT_EQ(error.http_status, 503);
  EXPECT_EQ(error.attempts, 3);
  EXPECT_THAT(error.message, HasSubstr("overloaded"));
  EXPECT_EQ(server.request_count(), 3);
}

TEST_F(OpenAiClientTest, BadRequestIsNotRetried) {
  FakeServer server(
      {ScriptedResponse::Json(R"({"error":{"message":"max_tokens is too large","type":"invalid"}})",
                              400),
       ScriptedResponse::Json(OpenAiAnswer("never sent"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kHttp);
  EXPECT_EQ(error.http_status, 400);
  EXPECT_EQ(error.attempts, 1);
  EXPECT_THAT(error.message, HasSubstr("max_tokens is too large"));
  EXPECT_EQ(server.request_count(), 1);
}

TEST_F(OpenAiClientTest, HangPastTotalTimeoutIsTimeout) {
  ScriptedResponse hang = ScriptedResponse::Json(OpenAiAnswer("too late"));
  hang.delay = std::chrono::milliseconds(3000);
  FakeServer server({hang, hang, hang});
  LlmOptions options = FastOptions(server);
  options.transport.total_timeout_seconds = 0.2;
  options.retry.max_attempts = 2;
  auto client = MakeClient(options);
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kTimeout);
  EXPECT_EQ(error.attempts, 2);
  EXPECT_THAT(error.message, HasSubstr("timed out"));
  EXPECT_EQ(server.request_count(), 2);
}

TEST_F(OpenAiClientTest, CloseWithoutResponseIsRetriedAsNetworkError) {
  ScriptedResponse hang_up;
  hang_up.close_without_response = true;
  FakeServer server({hang_up, ScriptedResponse::Json(OpenAiAnswer("recovered"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(result.ok()) << ErrorOf(result).message;
  EXPECT_EQ(result.value().attempts, 2);
}

TEST_F(OpenAiClientTest, ConnectionRefusedIsNetworkErrorWithClearMessage) {
  LlmOptions options;
  options.model = "test-model";
  options.base_url = "http://127.0.0.1:" + std::to_string(FakeServer::UnusedPort()) + "/v1";
  options.api_key_env = kKeyEnv;
  options.transport.connect_timeout_seconds = 0.2;
  options.retry.max_attempts = 2;
  options.retry.initial_backoff_seconds = 0.01;
  auto client = MakeClient(options);
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kNetwork);
  EXPECT_EQ(error.attempts, 2);
  EXPECT_THAT(error.message, HasSubstr("cannot reach " + options.base_url));
  EXPECT_THAT(error.message, HasSubstr("is the server running?"));
}

TEST_F(OpenAiClientTest, TruncatedJsonIsProtocolError) {
  const std::string whole = OpenAiAnswer("cut short");
  FakeServer server({ScriptedResponse::Json(whole.substr(0, whole.size() / 2))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kProtocol);
  EXPECT_THAT(error.message, HasSubstr("not valid JSON"));
  EXPECT_EQ(server.request_count(), 1);  // a malformed answer is not retried
}

TEST_F(OpenAiClientTest, NoChoicesIsProtocolError) {
  FakeServer server({ScriptedResponse::Json(R"({"model":"m","choices":[],"usage":{}})")});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kProtocol);
  EXPECT_THAT(error.message, HasSubstr("no choices"));
}

TEST_F(OpenAiClientTest, NullContentIsProtocolError) {
  FakeServer server({ScriptedResponse::Json(
      R"({"choices":[{"message":{"role":"assistant","content":null},"finish_reason":"stop"}]})")});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  EXPECT_EQ(ErrorOf(client->Complete(SimpleRequest())).kind, ChatError::Kind::kProtocol);
}

TEST_F(OpenAiClientTest, FiveMegabyteAnswer) {
  std::string big(5 << 20, 'x');
  for (size_t i = 0; i < big.size(); i += 80) big[i] = '\n';
  FakeServer server({ScriptedResponse::Json(OpenAiAnswer(big))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ChatResult result = client->Complete(SimpleRequest());
  ASSERT_TRUE(result.ok()) << ErrorOf(result).message;
  EXPECT_EQ(result.value().content, big);
}

TEST_F(OpenAiClientTest, AnswerAboveSizeLimitIsRejectedClearly) {
  FakeServer server({ScriptedResponse::Json(OpenAiAnswer(std::string(200000, 'y')))});
  LlmOptions options = FastOptions(server);
  options.transport.max_response_bytes = 100000;
  auto client = MakeClient(options);
  ASSERT_TRUE(client);
  const ChatError error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(error.kind, ChatError::Kind::kProtocol);
  EXPECT_THAT(error.message, HasSubstr("larger than the 100000 byte limit"));
  EXPECT_EQ(server.request_count(), 1);
}

TEST_F(OpenAiClientTest, KeyNeverInErrorsOrDescribe) {
  // a server that echoes the key back, as some gateways do
  const std::string echo =
      std::string(R"({"error":{"message":"Incorrect API key provided: )") + kKey + R"("}})";
  FakeServer server({ScriptedResponse::Json(echo, 401), ScriptedResponse::Json(echo, 500),
                     ScriptedResponse::Json(echo, 500), ScriptedResponse::Json(echo, 500),
                     ScriptedResponse::Json(std::string(R"({"truncated": ")") + kKey)});
  LlmOptions options = FastOptions(server);
  options.retry.max_attempts = 3;
  auto client = MakeClient(options);
  ASSERT_TRUE(client);
  EXPECT_THAT(client->Describe(), Not(HasSubstr(kKey)));
  EXPECT_THAT(client->Describe(), HasSubstr(kKeyEnv));
  EXPECT_THAT(client->Describe(), HasSubstr("openai:test-model"));

  const ChatError unauthorised = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(unauthorised.http_status, 401);
  EXPECT_THAT(unauthorised.message, Not(HasSubstr(kKey)));
  EXPECT_THAT(unauthorised.message, HasSubstr("Incorrect API key provided: ***"));
  const ChatError server_error = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(server_error.http_status, 500);
  EXPECT_THAT(server_error.message, Not(HasSubstr(kKey)));
  const ChatError protocol = ErrorOf(client->Complete(SimpleRequest()));
  EXPECT_EQ(protocol.kind, ChatError::Kind::kProtocol);
  EXPECT_THAT(protocol.message, Not(HasSubstr(kKey)));
}

TEST_F(OpenAiClientTest, MissingKeyForRemoteEndpointIsConfigErrorNamingVariable) {
  unsetenv(kKeyEnv);
  LlmOptions options;
  options.model = "gpt-test";
  options.base_url = "https://llm.example/v1";
  options.api_key_env = kKeyEnv;
  auto created = OpenAiClient::Create(options);
  ASSERT_TRUE(!created.ok());
  const ChatError& error = created.error();
  EXPECT_EQ(error.kind, ChatError::Kind::kConfig);
  EXPECT_THAT(error.message, HasSubstr(kKeyEnv));
}

TEST_F(OpenAiClientTest, LoopbackServerNeedsNoKey) {
  unsetenv(kKeyEnv);
  FakeServer server({ScriptedResponse::Json(OpenAiAnswer("keyless"))});
  auto client = MakeClient(FastOptions(server));
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Complete(SimpleRequest()).ok());
  EXPECT_FALSE(server.requests().at(0).Header("authorization").has_value());
}

TEST(OpenAiResponseTest, MissingUsageCountsAsZero) {
  auto parsed = ParseOpenAiResponse(R"({"choices":[{"message":{"content":"hi"}}]})");
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(parsed.value().content, "hi");
  EXPECT_EQ(parsed.value().usage.total(), 0);
}

}  // namespace
}  // namespace rewardc::llm::openai_test
