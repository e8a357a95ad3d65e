// The result of a fallible function: Status (success, or an error message)
// and Expected<T> (a value, or an error message).
//
// This is the project's one error convention. Functions that can fail for
// reasons outside the program (a file, the network, the user's input, a
// training that diverged) return one of these; both are [[nodiscard]], so a
// caller cannot drop an error by accident. Exceptions are caught where a
// library that throws is called (toml++, nlohmann::json, std::stoi) and do not
// cross a layer. Errors are messages for a person: they say what failed and
// why, naming the file or value ("cannot write `x/eval.json`: No space left
// on device"). A layer whose callers must tell kinds of errors apart (the LLM
// client: retry or not) carries the kind in its own error type, Expected<T, E>.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace rewardc::base {

class [[nodiscard]] Status {
 public:
  Status() = default;  // success
  static Status Ok() { return Status(); }
  static Status Error(std::string message) {
    Status s;
    s.message_ = std::move(message);
    return s;
  }
  bool ok() const { return !message_.has_value(); }
  explicit operator bool() const { return ok(); }
  // The error message; empty on success.
  const std::string& message() const {
    static const std::string kNone;
    return message_ ? *message_ : kNone;
  }

 private:
  std::optional<std::string> message_;
};

// The error half of an Expected, so that `return Unexpected("...")` reads as
// what it is.
template <class E = std::string>
struct Unexpected {
  E error;
  explicit Unexpected(E e) : error(std::move(e)) {}
};
Unexpected(const char*)->Unexpected<std::string>;

template <class T, class E = std::string>
class [[nodiscard]] Expected {
 public:
  Expected(T value)
      : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit on purpose
  Expected(Unexpected<E> error)
      : state_(std::in_place_index<1>, std::move(error.error)) {}  // NOLINT
  template <class U>
  Expected(Unexpected<U> error)
      : state_(std::in_place_index<1>, E(std::move(error.error))) {}  // NOLINT

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  // The value; only when ok().
  T& value() & { return std::get<0>(state_); }
  const T& value() const& { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  // The value, or fallback when there is none.
  template <class U>
  T value_or(U&& fallback) const& {
    return ok() ? value() : static_cast<T>(std::forward<U>(fallback));
  }

  // The error; only when !ok().
  const E& error() const& { return std::get<1>(state_); }
  E& error() & { return std::get<1>(state_); }
  // The error as a Status (for a caller that returns Status).
  Status status() const requires std::is_same_v<E, std::string> {
    return ok() ? Status::Ok() : Status::Error(error());
  }

 private:
  std::variant<T, E> state_;
};

}  // namespace rewardc::base
