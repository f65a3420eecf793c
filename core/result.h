#pragma once
/// Result<T>: a value or a human-readable error (docs/design.md §1 "Errors and checks"). The
/// message names the file, the line or dataset, what was expected and what was found.

#include <string>
#include <utility>
#include <variant>

#include "core/check.h"

namespace xiray {

/// The error half of a Result.
struct Error {
  std::string message;
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}
  Result(Error error) : v_(std::move(error)) {}

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & {
    XIRAY_CHECK(ok());
    return std::get<0>(v_);
  }
  const T& value() const& {
    XIRAY_CHECK(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    XIRAY_CHECK(ok());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  const std::string& error() const {
    XIRAY_CHECK(!ok());
    return std::get<1>(v_).message;
  }

 private:
  std::variant<T, Error> v_;
};

/// Result of an operation with no value.
struct Ok {};
using Status = Result<Ok>;

}  // namespace xiray
