#pragma once
// How throng-client ends: each kind of failure has its own exit code (docs/client.md), so a
// script can tell a bad command line from a missing display or an unreadable snapshot file.
// Stages throw AppError; main() catches it, prints the message and returns the code.

#include <stdexcept>
#include <string>

namespace throng::client_app {

enum class ExitCode : int {
  Ok = 0,
  Unexpected = 1,   // a bug: an exception nobody expected
  BadOptions = 2,   // the command line (CLI11's own errors too)
  Render = 3,       // no GL context (no EGL, no display), shader, framebuffer
  BadSnapshot = 4,  // --snapshot FILE unreadable or not a snapshot file
  Output = 5,       // --png, --video or --save-snapshot could not be written
  Refused = 6,      // the server refused this client for good (version, credentials)
};

class AppError : public std::runtime_error {
public:
  AppError(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  [[nodiscard]] ExitCode code() const { return code_; }

private:
  ExitCode code_;
};

}  // namespace throng::client_app
