// The transport helpers: backoff, loopback detection, redaction, error text,
// and the fake server's own bookkeeping.
#include "llm/http.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/llm/fake_server.h"

namespace rewardc::llm::http_test {
namespace {

using ::testing::HasSubstr;

TEST(BackoffTest, GrowsAndIsCapped) {
  RetryPolicy retry;
  retry.initial_backoff_seconds = 1;
  retry.backoff_multiplier = 2;
  retry.max_backoff_seconds = 5;
  // equal jitter: a draw of 0 gives half the backoff, a draw near 1 all of it
  EXPECT_DOUBLE_EQ(BackoffSeconds(retry, 1, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(BackoffSeconds(retry, 1, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(BackoffSeconds(retry, 2, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(BackoffSeconds(retry, 3, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(BackoffSeconds(retry, 4, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(BackoffSeconds(retry, 10, 0.0), 2.5);
}

TEST(JitterTest, SameSeedSameDraws) {
  Jitter a(42);
  Jitter b(42);
  for (int i = 0; i < 5; ++i) {
    const double draw = a.Next();
    EXPECT_EQ(draw, b.Next());
    EXPECT_GE(draw, 0.0);
    EXPECT_LT(draw, 1.0);
  }
}

TEST(RetryableTest, OnlyTooManyRequestsAndServerErrors) {
  EXPECT_TRUE(IsRetryableStatus(429));
  EXPECT_TRUE(IsRetryableStatus(500));
  EXPECT_TRUE(IsRetryableStatus(503));
  EXPECT_FALSE(IsRetryableStatus(400));
  EXPECT_FALSE(IsRetryableStatus(401));
  EXPECT_FALSE(IsRetryableStatus(404));
}

TEST(LoopbackTest, Hosts) {
  EXPECT_TRUE(IsLoopbackUrl("http://localhost:11434/v1"));
  EXPECT_TRUE(IsLoopbackUrl("http://127.0.0.1:8000/v1"));
  EXPECT_TRUE(IsLoopbackUrl("http://[::1]:8080"));
  EXPECT_TRUE(IsLoopbackUrl("http://LOCALHOST/v1"));
  EXPECT_FALSE(IsLoopbackUrl("https://llm.example/v1"));
  EXPECT_FALSE(IsLoopbackUrl("https://localhost.example/v1"));
  EXPECT_FALSE(IsLoopbackUrl("http://10.0.0.5:8000/v1"));
  EXPECT_FALSE(IsLoopbackUrl("localhost:8000"));
}

TEST(RedactTest, ReplacesEveryOccurrence) {
  EXPECT_EQ(Redact("key sk-1 and sk-1 again", "sk-1"), "key *** and *** again");
  EXPECT_EQ(Redact("nothing", ""), "nothing");
}

TEST(ServerErrorTextTest, PrefersErrorMessageAndFlattens) {
  EXPECT_EQ(ServerErrorText(R"({"error":{"message":"quota\nexceeded"}})"), "quota exceeded");
  EXPECT_EQ(ServerErrorText(R"({"error":"model not loaded"})"), "model not loaded");
  EXPECT_EQ(ServerErrorText("<html>oops</html>"), "<html>oops</html>");
  EXPECT_EQ(ServerErrorText(""), "(empty body)");
  EXPECT_THAT(ServerErrorText(std::string(1000, 'z')), HasSubstr("..."));
}

TEST(PostOnceTest, BadUrlIsConfigError) {
  auto result = PostOnce({"notaurl://x", {}, "{}"}, TransportOptions{});
  ASSERT_TRUE(!result.ok());
  EXPECT_EQ(result.error().kind, ChatError::Kind::kConfig);
}

TEST(FakeServerTest, ExhaustedScriptAnswers410AndServerIsBounded) {
  fake_http::FakeServerOptions options;
  options.max_requests = 2;
  fake_http::FakeServer server({fake_http::ScriptedResponse::Json("{}")}, options);
  ASSERT_TRUE(server.ok()) << server.error();
  const HttpRequest request{server.url() + "/x", {{"X-Test", "1"}}, R"({"a":1})"};
  auto first = PostOnce(request, TransportOptions{});
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first.value().status, 200);
  auto second = PostOnce(request, TransportOptions{});
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second.value().status, 410);
  EXPECT_THAT(second.value().body, HasSubstr("no scripted response left"));

  const auto received = server.requests();
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[0].path, "/x");
  EXPECT_EQ(received[0].Header("x-test"), "1");
  EXPECT_EQ(received[0].body, R"({"a":1})");

  // past max_requests the server stops listening
  TransportOptions quick;
  quick.connect_timeout_seconds = 0.2;
  quick.total_timeout_seconds = 0.5;
  for (int i = 0; i < 50 && server.request_count() == 2; ++i) {
    auto third = PostOnce(request, quick);
    if (!third.ok()) {
      EXPECT_EQ(third.error().kind, ChatError::Kind::kNetwork);
      break;
    }
  }
  EXPECT_EQ(server.request_count(), 2);
}

TEST(FakeServerTest, HandlerSeesRequests) {
  fake_http::FakeServer server([](const fake_http::ReceivedRequest& request, int index) {
    return fake_http::ScriptedResponse::Json(std::to_string(index) + ":" + request.body);
  });
  ASSERT_TRUE(server.ok());
  auto result = PostOnce({server.url(), {}, "hello"}, TransportOptions{});
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result.value().body, "0:hello");
  EXPECT_EQ(result.value().Header("content-type"), "application/json");
}

}  // namespace
}  // namespace rewardc::llm::http_test
