#include "llm/http.h"

#include <curl/curl.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

namespace rewardc::llm {
namespace {

// Longest server text quoted in an error message; error bodies can be whole
// HTML pages, and one line of context is what the user needs.
constexpr size_t kMaxQuotedChars = 300;

std::string Lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view Trim(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) {
    text.remove_prefix(1);
  }
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) {
    text.remove_suffix(1);
  }
  return text;
}

// libcurl wants one global initialisation before any handle exists.
void EnsureCurlInitialised() {
  static const CURLcode code = curl_global_init(CURL_GLOBAL_DEFAULT);
  (void)code;
}

// What the write and header callbacks fill in during one exchange.
struct Exchange {
  std::string body;
  std::vector<HttpHeader> headers;
  int64_t max_bytes = 0;
  bool too_large = false;
};

size_t OnBody(char* data, size_t size, size_t count, void* user) {
  auto* exchange = static_cast<Exchange*>(user);
  const size_t bytes = size * count;
  if (static_cast<int64_t>(exchange->body.size() + bytes) > exchange->max_bytes) {
    exchange->too_large = true;
    return 0;  // makes libcurl stop with CURLE_WRITE_ERROR
  }
  exchange->body.append(data, bytes);
  return bytes;
}

size_t OnHeader(char* data, size_t size, size_t count, void* user) {
  auto* exchange = static_cast<Exchange*>(user);
  const size_t bytes = size * count;
  std::string_view line(data, bytes);
  if (line.starts_with("HTTP/")) {
    exchange->headers.clear();  // a new response (after 100 Continue or a redirect)
  } else if (size_t colon = line.find(':'); colon != std::string_view::npos) {
    exchange->headers.push_back(
        {std::string(Trim(line.substr(0, colon))), std::string(Trim(line.substr(colon + 1)))});
  }
  return bytes;
}

struct CurlDeleter {
  void operator()(CURL* handle) const { curl_easy_cleanup(handle); }
};
struct SlistDeleter {
  void operator()(curl_slist* list) const { curl_slist_free_all(list); }
};

// One attempt's outcome, with whether another attempt could help.
struct Attempt {
  base::Expected<HttpResponse, ChatError> result = HttpResponse{};
  bool retryable = false;
};

base::Unexpected<ChatError> MakeError(ChatError::Kind kind, std::string message) {
  ChatError error;
  error.kind = kind;
  error.message = std::move(message);
  return base::Unexpected(std::move(error));
}

Attempt Classify(CURLcode code, const char* detail, const std::string& url,
                 const Exchange& exchange, const TransportOptions& transport) {
  const std::string what = detail[0] != '\0' ? detail : curl_easy_strerror(code);
  switch (code) {
    case CURLE_OPERATION_TIMEDOUT:
      return {
          MakeError(ChatError::Kind::kTimeout,
                    fmt::format("request to {} timed out ({}; limits: connect {} s, total {} s)",
                                url, what, transport.connect_timeout_seconds,
                                transport.total_timeout_seconds)),
          true};
    case CURLE_WRITE_ERROR:
    case CURLE_FILESIZE_EXCEEDED:
      if (exchange.too_large || code == CURLE_FILESIZE_EXCEEDED) {
        return {MakeError(ChatError::Kind::kProtocol,
                          fmt::format("response from {} is larger than the {} byte limit "
                                      "(max_response_bytes)",
                                      url, transport.max_response_bytes)),
                false};
      }
      break;
    case CURLE_URL_MALFORMAT:
    case CURLE_UNSUPPORTED_PROTOCOL:
      return {MakeError(ChatError::Kind::kConfig, fmt::format("bad URL {}: {}", url, what)), false};
    case CURLE_COULDNT_CONNECT:
      return {MakeError(ChatError::Kind::kNetwork,
                        fmt::format("cannot reach {}: {} (is the server running?)", url, what)),
              true};
    case CURLE_COULDNT_RESOLVE_HOST:
    case CURLE_COULDNT_RESOLVE_PROXY:
    case CURLE_SEND_ERROR:
    case CURLE_RECV_ERROR:
    case CURLE_GOT_NOTHING:
    case CURLE_PARTIAL_FILE:
    case CURLE_SSL_CONNECT_ERROR:
      return {
          MakeError(ChatError::Kind::kNetwork, fmt::format("request to {} failed: {}", url, what)),
          true};
    default: break;
  }
  // Anything else (certificate problems, out of memory, ...) will not get
  // better by asking again.
  return {MakeError(ChatError::Kind::kNetwork, fmt::format("request to {} failed: {}", url, what)),
          false};
}

Attempt AttemptOnce(const HttpRequest& request, const TransportOptions& transport) {
  EnsureCurlInitialised();
  std::unique_ptr<CURL, CurlDeleter> handle(curl_easy_init());
  if (!handle) {
    return {MakeError(ChatError::Kind::kNetwork, "cannot create a libcurl handle"), false};
  }
  CURL* curl = handle.get();

  std::unique_ptr<curl_slist, SlistDeleter> header_list;
  auto add_header = [&](const std::string& line) {
    curl_slist* grown = curl_slist_append(header_list.get(), line.c_str());
    if (grown != nullptr) {
      (void)header_list.release();
      header_list.reset(grown);
    }
  };
  add_header("Content-Type: application/json");
  add_header("Accept: application/json");
  add_header("Expect:");  // no 100-continue round trip for large bodies
  for (const HttpHeader& header : request.headers) add_header(header.name + ": " + header.value);

  Exchange exchange;
  exchange.max_bytes = transport.max_response_bytes;
  char detail[CURL_ERROR_SIZE] = {0};

  curl_easy_setopt(curl, CURLOPT_URL, request.url.c_str());
  curl_easy_setopt(curl, CURLOPT_POST, 1L);
  curl_easy_setopt(curl, CURLOPT_POSTFIELDS, request.body.data());
  curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(request.body.size()));
  curl_easy_setopt(curl, CURLOPT_HTTPHEADER, header_list.get());
  curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, OnBody);
  curl_easy_setopt(curl, CURLOPT_WRITEDATA, &exchange);
  curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, OnHeader);
  curl_easy_setopt(curl, CURLOPT_HEADERDATA, &exchange);
  curl_easy_setopt(curl, CURLOPT_ERRORBUFFER, detail);
  curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);  // time-outs without SIGALRM, thread-safe
  curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS,
                   static_cast<long>(std::ceil(transport.connect_timeout_seconds * 1000)));
  curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS,
                   static_cast<long>(std::ceil(transport.total_timeout_seconds * 1000)));
  curl_easy_setopt(curl, CURLOPT_MAXFILESIZE_LARGE,
                   static_cast<curl_off_t>(transport.max_response_bytes));
  curl_easy_setopt(curl, CURLOPT_PROTOCOLS_STR, "http,https");
  curl_easy_setopt(curl, CURLOPT_ACCEPT_ENCODING, "");  // whatever libcurl can decode
  // A proxy from the environment must not capture a local server.
  if (IsLoopbackUrl(request.url)) curl_easy_setopt(curl, CURLOPT_PROXY, "");

  const CURLcode code = curl_easy_perform(curl);
  if (code != CURLE_OK) return Classify(code, detail, request.url, exchange, transport);

  long status = 0;
  curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &status);
  HttpResponse response;
  response.status = static_cast<int>(status);
  response.headers = std::move(exchange.headers);
  response.body = std::move(exchange.body);
  return {std::move(response), false};
}

// Retry-After as a number of seconds; the HTTP-date form is not used by the
// LLM servers we know, and falls back to the computed backoff.
std::optional<double> RetryAfterSeconds(const HttpResponse& response) {
  std::optional<std::string> value = response.Header("retry-after");
  if (!value) return std::nullopt;
  try {
    size_t used = 0;
    double seconds = std::stod(*value, &used);
    if (used != value->size() || !std::isfinite(seconds) || seconds < 0) return std::nullopt;
    return seconds;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

std::optional<std::string> HttpResponse::Header(std::string_view name) const {
  const std::string wanted = Lower(name);
  for (const HttpHeader& header : headers) {
    if (Lower(header.name) == wanted) return header.value;
  }
  return std::nullopt;
}

double Jitter::Next() {
  std::lock_guard<std::mutex> lock(mutex_);
  return rng_.Uniform();
}

base::Expected<HttpResponse, ChatError> PostOnce(const HttpRequest& request,
                                                 const TransportOptions& transport) {
  return AttemptOnce(request, transport).result;
}

bool IsRetryableStatus(int status) { return status == 429 || (status >= 500 && status <= 599); }

double BackoffSeconds(const RetryPolicy& retry, int failed_attempts, double draw) {
  const double exponent = std::max(0, failed_attempts - 1);
  const double backoff =
      std::min(retry.max_backoff_seconds,
               retry.initial_backoff_seconds * std::pow(retry.backoff_multiplier, exponent));
  return backoff / 2 + backoff / 2 * draw;
}

PostOutcome PostWithRetries(const HttpRequest& request, const TransportOptions& transport,
                            const RetryPolicy& retry, Jitter& jitter) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  const int max_attempts = std::max(1, retry.max_attempts);
  PostOutcome outcome;
  for (int attempt = 1;; ++attempt) {
    Attempt result = AttemptOnce(request, transport);
    outcome.attempts = attempt;
    std::optional<double> retry_after;

    if (result.result.ok()) {
      HttpResponse* response = &result.result.value();
      if (response->status >= 200 && response->status <= 299) {
        outcome.result = std::move(*response);
        break;
      }
      result.retryable = IsRetryableStatus(response->status);
      retry_after = RetryAfterSeconds(*response);
      ChatError error = MakeError(ChatError::Kind::kHttp,
                                  fmt::format("HTTP {} from {}: {}", response->status, request.url,
                                              ServerErrorText(response->body)))
                            .error;
      error.http_status = response->status;
      result.result = base::Unexpected(std::move(error));
    }

    ChatError& error = result.result.error();
    if (!result.retryable || attempt >= max_attempts) {
      if (attempt > 1) error.message += fmt::format(" (gave up after {} attempts)", attempt);
      error.attempts = attempt;
      outcome.result = base::Unexpected(std::move(error));
      break;
    }
    const double wait = retry_after ? std::min(*retry_after, retry.max_retry_after_seconds)
                                    : BackoffSeconds(retry, attempt, jitter.Next());
    std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, wait)));
  }
  outcome.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return outcome;
}

bool IsLoopbackUrl(std::string_view url) {
  const size_t scheme_end = url.find("://");
  if (scheme_end == std::string_view::npos) return false;
  std::string_view rest = url.substr(scheme_end + 3);
  rest = rest.substr(0, rest.find_first_of("/?#"));
  if (size_t at = rest.rfind('@'); at != std::string_view::npos) rest = rest.substr(at + 1);
  std::string_view host;
  if (rest.starts_with('[')) {
    host = rest.substr(1, rest.find(']') - 1);
  } else {
    host = rest.substr(0, rest.find(':'));
  }
  const std::string lower = Lower(host);
  return lower == "localhost" || lower.ends_with(".localhost") || lower.starts_with("127.") ||
         lower == "::1";
}

std::string Redact(std::string text, std::string_view secret) {
  if (secret.empty()) return text;
  for (size_t at = text.find(secret); at != std::string::npos; at = text.find(secret, at + 3)) {
    text.replace(at, secret.size(), "***");
  }
  return text;
}

std::string ServerErrorText(std::string_view body) {
  std::string text(Trim(body));
  const nlohmann::json parsed = nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_object() && parsed.contains("error")) {
    const nlohmann::json& error = parsed["error"];
    if (error.is_object() && error.contains("message") && error["message"].is_string()) {
      text = error["message"].get<std::string>();
    } else if (error.is_string()) {
      text = error.get<std::string>();  // llama.cpp and some proxies
    }
  }
  for (char& c : text) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  if (text.size() > kMaxQuotedChars) text = text.substr(0, kMaxQuotedChars) + "...";
  if (text.empty()) text = "(empty body)";
  return text;
}

ChatResult SendChat(const HttpRequest& http, const TransportOptions& transport,
                    const RetryPolicy& retry, Jitter& jitter, const std::string& api_key,
                    base::Expected<ChatResponse, ChatError> (*parse)(std::string_view body)) {
  PostOutcome outcome = PostWithRetries(http, transport, retry, jitter);
  if (!outcome.result) {
    ChatError& error = outcome.result.error();
    error.message = Redact(std::move(error.message), api_key);
    error.attempts = outcome.attempts;
    return base::Unexpected(std::move(error));
  }
  base::Expected<ChatResponse, ChatError> parsed = parse(outcome.result->body);
  if (!parsed) {
    ChatError& error = parsed.error();
    error.message = Redact(fmt::format("{} from {}", error.message, http.url), api_key);
    error.attempts = outcome.attempts;
    return base::Unexpected(std::move(error));
  }
  ChatResponse response = std::move(parsed).value();
  response.attempts = outcome.attempts;
  response.seconds = outcome.seconds;
  return response;
}

std::string CurlVersion() {
  const curl_version_info_data* info = curl_version_info(CURLVERSION_NOW);
  std::string text = std::string("libcurl ") + info->version;
  if (info->ssl_version != nullptr) text += std::string(" (") + info->ssl_version + ")";
  return text;
}

}  // namespace rewardc::llm
