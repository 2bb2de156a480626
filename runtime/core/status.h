// Error reporting without exceptions: every fallible call returns a Status whose
// message names the input, the place in it and the reason ("plant.ply: vertex 12,
// property 'x': value is NaN"). The runtime never throws across its API.
#pragma once

#include <string>
#include <utility>

namespace exg {

enum class StatusCode {
  ok = 0,
  invalid_argument,  // a parameter or API call is wrong
  io_error,          // the file could not be opened, read or written
  malformed,         // the bytes are not a valid file of the claimed format
  unsupported,       // valid but a feature this build does not handle
  version_mismatch,  // a bundle or API of another format version
  corrupt,           // checksum mismatch: the bytes were damaged
  out_of_memory,
  internal,
};

class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status ok_status() { return Status(); }

  bool ok() const { return code_ == StatusCode::ok; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::ok;
  std::string message_;
};

// Status for an error with a "<source>: <message>" text.
inline Status make_error(StatusCode code, const std::string& source, const std::string& message) {
  return Status(code, source.empty() ? message : source + ": " + message);
}

}  // namespace exg

#define EXG_RETURN_IF_ERROR(expr)          \
  do {                                     \
    ::exg::Status exg_status_ = (expr);    \
    if (!exg_status_.ok()) return exg_status_; \
  } while (0)
