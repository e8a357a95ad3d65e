// HTTP transport shared by the LLM providers: one JSON POST over libcurl,
// and the retry loop around it.
//
// Consumes: a URL, request headers and a body, plus time-out, size and retry
// settings. Produces: the server's response (status, headers, body) or a
// ChatError that says what went wrong (network, time-out, HTTP status,
// oversized body, bad URL). Knows nothing of any provider's JSON; the
// provider files (llm/openai.cc, llm/anthropic.cc) build and read bodies.
#pragma once

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/rng.h"
#include "llm/chat.h"

namespace rewardc::llm {

// Largest response body we accept by default. An LLM answer of a few
// megabytes is plausible (long code with comments); a body past 8 MiB is
// almost surely a misconfigured endpoint, and buffering it whole would waste
// memory for nothing.
inline constexpr int64_t kDefaultMaxResponseBytes = int64_t{8} << 20;

// Time-outs and limits of one HTTP exchange.
struct TransportOptions {
  double connect_timeout_seconds = 10;                    // TCP (and TLS) set-up
  double total_timeout_seconds = 120;                     // whole exchange, answer included
  int64_t max_response_bytes = kDefaultMaxResponseBytes;  // larger bodies fail
};

// When and how long to wait before trying again. Retries happen on 429, on
// 5xx, on time-outs and on network errors; never on other 4xx, on protocol
// errors or on configuration errors.
struct RetryPolicy {
  int max_attempts = 5;                 // requests per call, the first included
  double initial_backoff_seconds = 1;   // wait after the first failure
  double backoff_multiplier = 2;        // growth per further failure
  double max_backoff_seconds = 30;      // cap on the computed wait
  double max_retry_after_seconds = 60;  // cap on a server's Retry-After
  uint64_t jitter_seed = 0;             // seeds the jitter generator
};

struct HttpHeader {
  std::string name;
  std::string value;
};

struct HttpRequest {
  std::string url;                  // absolute, http:// or https://
  std::vector<HttpHeader> headers;  // sent as given (may hold secrets)
  std::string body;                 // sent as application/json
};

struct HttpResponse {
  int status = 0;
  std::vector<HttpHeader> headers;  // of the final response
  std::string body;
  // The value of the first header with this name (case-insensitive).
  std::optional<std::string> Header(std::string_view name) const;
};

// The result of PostWithRetries: the last response or error, with counts.
struct PostOutcome {
  // A 2xx response, or the error that ended the attempts. A final non-2xx
  // answer becomes a kHttp error whose message carries the server's text.
  base::Expected<HttpResponse, ChatError> result = HttpResponse{};
  int attempts = 0;
  double seconds = 0;  // wall time of all attempts and waits
};

// A seeded source of jitter, safe to share between threads.
class Jitter {
 public:
  explicit Jitter(uint64_t seed) : rng_(seed) {}
  // A uniform draw in [0, 1).
  double Next();

 private:
  std::mutex mutex_;
  base::Rng rng_;
};

// Sends one POST. A non-2xx status is a response, not an error; errors are
// transport failures: kNetwork, kTimeout, kProtocol (body above the size
// limit) or kConfig (malformed or unsupported URL).
base::Expected<HttpResponse, ChatError> PostOnce(const HttpRequest& request,
                                                 const TransportOptions& transport);

// Sends the POST until it succeeds, fails for good, or runs out of attempts.
// Waits between attempts: the server's Retry-After (seconds, capped by
// max_retry_after_seconds) when given, else an exponential backoff with
// "equal jitter" (half the backoff fixed, half drawn from `jitter`).
PostOutcome PostWithRetries(const HttpRequest& request, const TransportOptions& transport,
                            const RetryPolicy& retry, Jitter& jitter);

// One chat call: `http` sent with retries, the body read by `parse`. Errors
// carry the attempt count, and neither they nor anything else carry the key.
ChatResult SendChat(const HttpRequest& http, const TransportOptions& transport,
                    const RetryPolicy& retry, Jitter& jitter, const std::string& api_key,
                    base::Expected<ChatResponse, ChatError> (*parse)(std::string_view body));

// True for 429 and 5xx, the statuses worth another try.
bool IsRetryableStatus(int status);

// The wait before attempt `failed_attempts + 1`, from the policy and a draw
// in [0, 1); exposed for tests.
double BackoffSeconds(const RetryPolicy& retry, int failed_attempts, double draw);

// True when the URL's host is localhost or a loopback address
// (127.0.0.0/8, ::1), where local servers often run without an API key.
bool IsLoopbackUrl(std::string_view url);

// `text` with every occurrence of `secret` replaced by "***" (no-op when the
// secret is empty). Providers pass every error message through it.
std::string Redact(std::string text, std::string_view secret);

// The `error.message` of an OpenAI- or Anthropic-style error body, else the
// body itself; flattened to one line and shortened for an error message.
std::string ServerErrorText(std::string_view body);

// The version of the libcurl this process runs with, e.g. "libcurl 7.88.1 (OpenSSL/3.0.15)".
std::string CurlVersion();

}  // namespace rewardc::llm
