#pragma once
// Setup-time results (error tier 2 of docs/conventions.md): a value or an Error naming what was
// wrong.

#include <string>
#include <utility>
#include <variant>

#include "softshape/core/assert.hpp"

namespace softshape {

/// A setup-time failure: `message` names the file/field/value and what was expected.
struct Error {
  std::string message;
};

/// Thrown by constructors and by Expected::value() on an error (setup tier only, never in hot
/// paths).
class SetupError : public std::runtime_error {
 public:
  explicit SetupError(const std::string& what) : std::runtime_error(what) {}
};

/// Minimal std::expected stand-in (C++23 is not available with GCC 12).
template <class T>
class Expected {
 public:
  Expected(T value) : storage_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Expected(Error error) : storage_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool hasValue() const { return std::holds_alternative<T>(storage_); }
  explicit operator bool() const { return hasValue(); }

  /// The value; throws SetupError with the message when this holds an error.
  T& value() & {
    if (!hasValue()) throw SetupError(error().message);
    return std::get<T>(storage_);
  }
  const T& value() const& {
    if (!hasValue()) throw SetupError(error().message);
    return std::get<T>(storage_);
  }
  T&& value() && {
    if (!hasValue()) throw SetupError(error().message);
    return std::move(std::get<T>(storage_));
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  [[nodiscard]] const Error& error() const {
    SOFTSHAPE_DEMAND(!hasValue());
    return std::get<Error>(storage_);
  }

 private:
  std::variant<T, Error> storage_;
};

/// Expected<void> equivalent.
class Status {
 public:
  Status() = default;
  Status(Error error)
      : error_(std::move(error.message)), ok_(false) {}  // NOLINT(google-explicit-constructor)
  static Status ok() { return {}; }
  [[nodiscard]] bool isOk() const { return ok_; }
  explicit operator bool() const { return ok_; }
  [[nodiscard]] const std::string& message() const { return error_; }

 private:
  std::string error_;
  bool ok_{true};
};

}  // namespace softshape
