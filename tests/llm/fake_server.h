// A scripted HTTP/1.1 server on the loopback interface, for tests of code
// that talks to an LLM endpoint (llm/, design/).
//
// Consumes: a script (one ScriptedResponse per incoming request, in order)
// or a handler function. Produces: those responses on 127.0.0.1 at an
// ephemeral port, and a record of every request received (method, path,
// headers, body) for assertions.
//
// Behaviour worth knowing:
//   - One request per connection: every response carries
//     `Connection: close` and the server closes the socket after it.
//   - Each connection is served on its own thread, so a delayed response
//     does not hold up the next request (a client that timed out and
//     retried gets its retry answered on time).
//   - Request bodies are read by Content-Length (no chunked uploads);
//     `Expect: 100-continue` is answered.
//   - Bounded: after `max_requests` requests or `lifetime`, whichever comes
//     first, the server stops accepting and further connects are refused.
//     The destructor stops it, cutting short any pending delays.
//   - A request beyond the end of a script gets `when_exhausted` (by
//     default 410 with an explanatory OpenAI-style error body; 410 is not
//     retried by llm/ clients, so the test fails fast and visibly).
//
// Example:
//   FakeServer server({ScriptedResponse::Json(OpenAiAnswer("hi"))});
//   options.base_url = server.url() + "/v1";
//   ... client.Complete(...) ...
//   EXPECT_EQ(server.requests()[0].path, "/v1/chat/completions");
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

namespace rewardc::fake_http {

using Headers = std::vector<std::pair<std::string, std::string>>;

// What the server does with one request.
struct ScriptedResponse {
  int status = 200;
  Headers headers;  // added to Content-Length and Connection: close
  std::string body;
  std::chrono::milliseconds delay{0};   // wait this long before answering
  bool close_without_response = false;  // read the request, then hang up

  // A response with a JSON body and `Content-Type: application/json`.
  static ScriptedResponse Json(std::string body, int status = 200);
};

// One request as the server received it.
struct ReceivedRequest {
  std::string method;  // "POST"
  std::string path;    // "/v1/chat/completions" (query string included)
  Headers headers;     // names as sent
  std::string body;
  // The first header with this name (case-insensitive), if any.
  std::optional<std::string> Header(std::string_view name) const;
};

struct FakeServerOptions {
  int max_requests = 64;                      // then the server stops accepting
  std::chrono::milliseconds lifetime{30000};  // then the server stops by itself
  ScriptedResponse when_exhausted = ScriptedResponse::Json(
      R"({"error":{"message":"fake server: no scripted response left"}})", 410);
};

// Decides the response to request number `index` (0-based, arrival order).
using Handler = std::function<ScriptedResponse(const ReceivedRequest& request, int index)>;

class FakeServer {
 public:
  // Answers request i with script[i], then with options.when_exhausted.
  explicit FakeServer(std::vector<ScriptedResponse> script, FakeServerOptions options = {});
  // Answers each request with handler(request, index); called on the
  // connection's thread, possibly concurrently with other calls.
  explicit FakeServer(Handler handler, FakeServerOptions options = {});
  ~FakeServer();

  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;

  // False when the listening socket could not be set up; error() says why.
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

  int port() const { return port_; }
  // "http://127.0.0.1:PORT" (append "/v1" for an OpenAI-style base URL).
  std::string url() const;

  // The requests received so far, in arrival order (a copy, thread-safe).
  std::vector<ReceivedRequest> requests() const;
  int request_count() const;

  // Stops accepting, wakes delayed responses and joins every thread.
  // Idempotent; the destructor calls it.
  void Stop();

  // A loopback port with nothing listening on it (bound, then released), for
  // connection-refused tests.
  static int UnusedPort();

 private:
  void Start();
  void AcceptLoop();
  void Serve(int fd);
  // Sleeps up to `delay`; false when the server stopped meanwhile.
  bool Wait(std::chrono::milliseconds delay);

  Handler handler_;
  FakeServerOptions options_;
  std::string error_;
  bool ok_ = false;
  int listen_fd_ = -1;
  int port_ = 0;
  std::chrono::steady_clock::time_point deadline_;

  std::atomic<bool> stopping_{false};
  mutable std::mutex mutex_;  // guards requests_, workers_, stopped_
  std::condition_variable wake_;
  std::vector<ReceivedRequest> requests_;
  std::vector<std::thread> workers_;
  bool stopped_ = false;
  std::thread acceptor_;
};

// An OpenAI Chat Completions answer body with one choice.
std::string OpenAiAnswer(std::string_view content, int64_t prompt_tokens = 11,
                         int64_t completion_tokens = 7, std::string_view model = "fake-model",
                         std::string_view finish_reason = "stop");

// An Anthropic Messages answer body with one text block.
std::string AnthropicAnswer(std::string_view content, int64_t input_tokens = 11,
                            int64_t output_tokens = 7, std::string_view model = "fake-model",
                            std::string_view stop_reason = "end_turn");

}  // namespace rewardc::fake_http
