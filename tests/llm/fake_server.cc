#include "tests/llm/fake_server.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <nlohmann/json.hpp>

namespace rewardc::fake_http {
namespace {

// How often blocked loops look at the stop flag.
constexpr int kPollMillis = 20;
// A request head larger than this is not something our clients send.
constexpr size_t kMaxHeadBytes = 1 << 20;
// Nor is a body larger than this.
constexpr size_t kMaxBodyBytes = size_t{64} << 20;
// A client that sends nothing for this long is abandoned.
constexpr auto kIdleLimit = std::chrono::seconds(10);

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  return text;
}

std::optional<std::string> FindHeader(const Headers& headers, std::string_view name) {
  const std::string wanted = Lower(name);
  for (const auto& [key, value] : headers) {
    if (Lower(key) == wanted) return value;
  }
  return std::nullopt;
}

std::string_view ReasonPhrase(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 404:
      return "Not Found";
    case 410:
      return "Gone";
    case 429:
      return "Too Many Requests";
    case 500:
      return "Internal Server Error";
    case 502:
      return "Bad Gateway";
    case 503:
      return "Service Unavailable";
    case 504:
      return "Gateway Timeout";
    default:
      return "Status";
  }
}

bool SendAll(int fd, std::string_view data) {
  while (!data.empty()) {
    ssize_t sent = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL);
    if (sent < 0 && errno == EINTR) continue;
    if (sent <= 0) return false;  // the client went away (e.g. timed out)
    data.remove_prefix(static_cast<size_t>(sent));
  }
  return true;
}

}  // namespace

ScriptedResponse ScriptedResponse::Json(std::string body, int status) {
  ScriptedResponse response;
  response.status = status;
  response.headers = {{"Content-Type", "application/json"}};
  response.body = std::move(body);
  return response;
}

std::optional<std::string> ReceivedRequest::Header(std::string_view name) const {
  return FindHeader(headers, name);
}

FakeServer::FakeServer(std::vector<ScriptedResponse> script, FakeServerOptions options)
    : options_(std::move(options)) {
  handler_ = [script = std::move(script), exhausted = options_.when_exhausted](
                 const ReceivedRequest&, int index) {
    return index < static_cast<int>(script.size()) ? script[index] : exhausted;
  };
  Start();
}

FakeServer::FakeServer(Handler handler, FakeServerOptions options)
    : handler_(std::move(handler)), options_(std::move(options)) {
  Start();
}

FakeServer::~FakeServer() { Stop(); }

void FakeServer::Start() {
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) {
    error_ = fmt::format("socket: {}", std::strerror(errno));
    return;
  }
  int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;  // the kernel picks a free port
  socklen_t length = sizeof address;
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(listen_fd_, 64) != 0 ||
      ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    error_ = fmt::format("bind/listen on 127.0.0.1: {}", std::strerror(errno));
    ::close(listen_fd_);
    listen_fd_ = -1;
    return;
  }
  port_ = ntohs(address.sin_port);
  deadline_ = std::chrono::steady_clock::now() + options_.lifetime;
  ok_ = true;
  acceptor_ = std::thread([this] { AcceptLoop(); });
}

std::string FakeServer::url() const { return fmt::format("http://127.0.0.1:{}", port_); }

std::vector<ReceivedRequest> FakeServer::requests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return requests_;
}

int FakeServer::request_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(requests_.size());
}

void FakeServer::Stop() {
  stopping_ = true;
  wake_.notify_all();
  if (acceptor_.joinable()) acceptor_.join();
  std::vector<std::thread> workers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    workers.swap(workers_);
  }
  for (std::thread& worker : workers) worker.join();
}

int FakeServer::UnusedPort() {
  int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return 0;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);  // never listened on, so connects to it are refused
  return port;
}

void FakeServer::AcceptLoop() {
  int accepted = 0;
  while (!stopping_ && accepted < options_.max_requests &&
         std::chrono::steady_clock::now() < deadline_) {
    pollfd ready{listen_fd_, POLLIN, 0};
    if (::poll(&ready, 1, kPollMillis) <= 0) continue;
    int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    ++accepted;
    std::lock_guard<std::mutex> lock(mutex_);
    workers_.emplace_back([this, fd] { Serve(fd); });
  }
  ::close(listen_fd_);  // from here on, connects are refused
  listen_fd_ = -1;
}

bool FakeServer::Wait(std::chrono::milliseconds delay) {
  std::unique_lock<std::mutex> lock(mutex_);
  return !wake_.wait_for(lock, delay, [this] { return stopping_.load(); });
}

void FakeServer::Serve(int fd) {
  // read until the head is complete, then the body by Content-Length
  std::string data;
  auto last_byte = std::chrono::steady_clock::now();
  auto read_more = [&]() -> bool {
    char chunk[65536];
    while (!stopping_) {
      if (std::chrono::steady_clock::now() - last_byte > kIdleLimit) return false;
      pollfd ready{fd, POLLIN, 0};
      if (::poll(&ready, 1, kPollMillis) <= 0) continue;
      ssize_t got = ::recv(fd, chunk, sizeof chunk, 0);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;
      data.append(chunk, static_cast<size_t>(got));
      last_byte = std::chrono::steady_clock::now();
      return true;
    }
    return false;
  };

  size_t head_end = std::string::npos;
  while ((head_end = data.find("\r\n\r\n")) == std::string::npos) {
    if (data.size() > kMaxHeadBytes || !read_more()) {
      ::close(fd);
      return;
    }
  }

  ReceivedRequest request;
  std::string_view head(data.data(), head_end);
  size_t line_end = head.find("\r\n");
  std::string_view request_line = head.substr(0, line_end);
  size_t space1 = request_line.find(' ');
  size_t space2 = request_line.find(' ', space1 + 1);
  request.method = std::string(request_line.substr(0, space1));
  request.path = std::string(request_line.substr(space1 + 1, space2 - space1 - 1));
  for (size_t at = line_end; at != std::string_view::npos && at < head.size();) {
    size_t start = at + 2;
    size_t next = head.find("\r\n", start);
    std::string_view line =
        head.substr(start, next == std::string_view::npos ? head.npos : next - start);
    if (size_t colon = line.find(':'); colon != std::string_view::npos) {
      request.headers.emplace_back(std::string(Trim(line.substr(0, colon))),
                                   std::string(Trim(line.substr(colon + 1))));
    }
    at = next;
  }

  size_t content_length = 0;
  if (std::optional<std::string> value = request.Header("content-length")) {
    size_t parsed = 0;
    std::from_chars(value->data(), value->data() + value->size(), parsed);
    content_length = std::min(kMaxBodyBytes, parsed);
  }
  if (std::optional<std::string> expect = request.Header("expect");
      expect && Lower(*expect) == "100-continue") {
    SendAll(fd, "HTTP/1.1 100 Continue\r\n\r\n");
  }
  const size_t body_start = head_end + 4;
  while (data.size() - body_start < content_length) {
    if (!read_more()) {
      ::close(fd);
      return;
    }
  }
  request.body = data.substr(body_start, content_length);

  int index = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    index = static_cast<int>(requests_.size());
    requests_.push_back(request);
  }
  const ScriptedResponse response = handler_(request, index);

  if (response.delay.count() > 0 && !Wait(response.delay)) {
    ::close(fd);
    return;
  }
  if (!response.close_without_response) {
    std::string out =
        fmt::format("HTTP/1.1 {} {}\r\nContent-Length: {}\r\nConnection: close\r\n",
                    response.status, ReasonPhrase(response.status), response.body.size());
    for (const auto& [name, value] : response.headers)
      out += fmt::format("{}: {}\r\n", name, value);
    out += "\r\n";
    out += response.body;
    if (SendAll(fd, out)) ::shutdown(fd, SHUT_WR);
  }
  ::close(fd);
}

std::string OpenAiAnswer(std::string_view content, int64_t prompt_tokens, int64_t completion_tokens,
                         std::string_view model, std::string_view finish_reason) {
  nlohmann::json answer = {{"id", "chatcmpl-fake"},
                           {"object", "chat.completion"},
                           {"model", model},
                           {"choices",
                            {{{"index", 0},
                              {"message", {{"role", "assistant"}, {"content", content}}},
                              {"finish_reason", finish_reason}}}},
                           {"usage",
                            {{"prompt_tokens", prompt_tokens},
                             {"completion_tokens", completion_tokens},
                             {"total_tokens", prompt_tokens + completion_tokens}}}};
  return answer.dump();
}

std::string AnthropicAnswer(std::string_view content, int64_t input_tokens, int64_t output_tokens,
                            std::string_view model, std::string_view stop_reason) {
  nlohmann::json answer = {
      {"id", "msg_fake"},
      {"type", "message"},
      {"role", "assistant"},
      {"model", model},
      {"content", {{{"type", "text"}, {"text", content}}}},
      {"stop_reason", stop_reason},
      {"usage", {{"input_tokens", input_tokens}, {"output_tokens", output_tokens}}}};
  return answer.dump();
}

}  // namespace rewardc::fake_http
