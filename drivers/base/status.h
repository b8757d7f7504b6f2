// Status and Result<T>: the error currency of every driver and control path.
//
// No exceptions on those paths (architecture.md, Policies). A Status carries a positive errno-style
// code and a human message with context; Result<T> is a value or a Status. Both are cheap to move
// and allocate only on the error path.
//
// Thread-safety: plain values; any thread.
#pragma once

#include <cerrno>
#include <string>
#include <utility>
#include <variant>

namespace omninav {

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(int code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  // From a negative-errno return or errno itself; `context` says what was being done.
  static Status FromErrno(int err, const std::string& context);
  static Status Invalid(std::string message) { return {EINVAL, std::move(message)}; }

  bool ok() const { return code_ == 0; }
  explicit operator bool() const { return ok(); }
  int code() const { return code_; }
  const std::string& message() const { return message_; }
  // "message (errno name)" for logs.
  std::string ToString() const;

 private:
  int code_ = 0;
  std::string message_;
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}       // NOLINT: implicit by design
  Result(Status error) : v_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }
  // Precondition: ok().
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T* operator->() { return &std::get<T>(v_); }
  const T* operator->() const { return &std::get<T>(v_); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  // Precondition: !ok().
  const Status& status() const { return std::get<Status>(v_); }
  Status take_status() { return ok() ? Status::Ok() : std::get<Status>(std::move(v_)); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace omninav
