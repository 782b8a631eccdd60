#pragma once
// Errors as values at the simulator's boundary: every call that takes data from outside
// (a scene, a tracked position, a spawn request) returns a Status or a Result instead of
// asserting, so the server can log the reason and keep running.

#include <string>
#include <utility>
#include <variant>

namespace throng::sim {

enum class ErrorCode {
  Ok = 0,
  InvalidArgument,  // NaN, infinite, out-of-range value
  NotFound,         // unknown or stale agent id, unknown goal name
  OutOfBounds,      // a position outside the scene bounds
  Capacity,         // a fixed-size table is full
  InvalidScene,     // a scene that cannot be simulated
};

struct Status {
  ErrorCode code = ErrorCode::Ok;
  std::string message;

  [[nodiscard]] bool ok() const { return code == ErrorCode::Ok; }
  explicit operator bool() const { return ok(); }

  static Status success() { return {}; }
  static Status error(ErrorCode c, std::string m) { return {c, std::move(m)}; }
};

// A value or an error; a small stand-in for C++23 std::expected.
template <typename T>
class Result {
public:
  Result(T value) : v_(std::move(value)) {}       // NOLINT(google-explicit-constructor)
  Result(Status error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }
  T& value() { return std::get<T>(v_); }
  const T& value() const { return std::get<T>(v_); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  [[nodiscard]] const Status& error() const { return std::get<Status>(v_); }

private:
  std::variant<T, Status> v_;
};

}  // namespace throng::sim
