// Tier two of failure: bad data. Functions that read or validate user input
// return Status or Result<T>; the message names the file and line (or the
// frame and track) of the problem. Nothing in the library exits or aborts.
#pragma once

#include <string>
#include <utility>
#include <variant>

#include "psfm/core/enum_names.h"
#include "psfm/core/check.h"

namespace psfm {

class Status {
 public:
  enum class Code {
    kOk = 0,
    kInvalidInput,   // malformed or inconsistent data (file:line in the message)
    kIoError,        // a file could not be opened, read or written
    kUnsupported,    // valid input this method cannot handle (says what can)
    kFailed,         // a computation could not produce a usable result
  };

  Status() = default;
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  static Status InvalidInput(std::string m) { return Status(Code::kInvalidInput, std::move(m)); }
  static Status IoError(std::string m) { return Status(Code::kIoError, std::move(m)); }
  static Status Unsupported(std::string m) { return Status(Code::kUnsupported, std::move(m)); }
  static Status Failed(std::string m) { return Status(Code::kFailed, std::move(m)); }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "invalid input: house.txt:12: expected 672 values, found 671"
  std::string ToString() const;

 private:
  Code code_ = Code::kOk;
  std::string message_;
};

const char* ToString(Status::Code code);
PSFM_ENUM_NAMES(Status::Code, {Status::Code::kOk, "ok"},
                {Status::Code::kInvalidInput, "invalid input"},
                {Status::Code::kIoError, "i/o error"}, {Status::Code::kUnsupported, "unsupported"},
                {Status::Code::kFailed, "failed"});

// "path:line: what" (line omitted when 0), the one shape of every input error.
std::string LocatedMessage(const std::string& path, long long line, const std::string& what);

// A value or the Status saying why there is none.
template <typename T>
class Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : state_(std::move(status)) {  // NOLINT
    PSFM_CHECK_MSG(!std::get<Status>(state_).ok(), "a Result needs a value or an error");
  }

  bool ok() const { return std::holds_alternative<T>(state_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(state_);
  }
  const T& value() const& { return checked(); }
  T& value() & { return const_cast<T&>(checked()); }
  T&& value() && { return std::move(const_cast<T&>(checked())); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  const T& checked() const {
    PSFM_CHECK_MSG(ok(), "value() of a failed Result: " << std::get<Status>(state_).ToString());
    return std::get<T>(state_);
  }
  std::variant<T, Status> state_;
};

}  // namespace psfm
