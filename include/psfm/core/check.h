// Tier one of the three tiers of failure (docs/conventions.md): misuse of the
// API is a programming error and throws, naming the file and line of the check.
// Bad data goes through Status/Result; numerical trouble goes into summaries.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

#include "psfm/core/stopwatch.h"

namespace psfm {

// Thrown when a caller breaks a documented precondition of the API.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace internal {
[[noreturn]] inline void ThrowUsageError(const char* file, int line, const char* condition,
                                         const std::string& message) {
  std::ostringstream out;
  out << file << ":" << line << ": check failed: " << condition;
  if (!message.empty()) out << ": " << message;
  throw UsageError(out.str());
}
}  // namespace internal

}  // namespace psfm

// PSFM_CHECK(cond) and PSFM_CHECK_MSG(cond, a << b ...): the message is streamed
// to std::ostream and evaluated only on failure.
#define PSFM_CHECK_MSG(condition, message)                                          \
  do {                                                                              \
    if (!(condition)) {                                                             \
      std::ostringstream psfm_check_message_;                                       \
      psfm_check_message_ << message;                                               \
      ::psfm::internal::ThrowUsageError(__FILE__, __LINE__, #condition,             \
                                        psfm_check_message_.str());                 \
    }                                                                               \
  } while (false)

#define PSFM_CHECK(condition) PSFM_CHECK_MSG(condition, "")

namespace psfm {

// The refusal of an Options::Check: "<options><separator><message>" into
// *why (when given), and false.
inline bool RefuseOptions(std::string* why, const char* prefix, const std::string& message) {
  if (why) *why = prefix + message;
  return false;
}

// RefuseOptions with its prefix bound, an Options::Check's refusal:
//   const auto fail = OptionsRefusal(why, "BilinearOptions: ");
//   if (max_iterations < 0) return fail("max_iterations must be >= 0");
inline auto OptionsRefusal(std::string* why, const char* prefix) {
  return [why, prefix](const std::string& message) { return RefuseOptions(why, prefix, message); };
}

// Options valid on entry (Options::Check), else a usage error naming the
// caller (pass __func__) and the refusal.
template <typename Options>
void CheckOptions(const char* caller, const Options& options) {
  std::string why;
  PSFM_CHECK_MSG(options.Check(&why), caller << ": " << why);
}

// What every stage checks on entry, a usage error (tier one) naming the
// stage (pass __func__) when it fails: its options are valid (Options::Check)
// and each output pointer is set. Returns the stage's start, the time its
// summary's time_s is counted from.
template <typename Options, typename... Outputs>
SteadyTime StartStage(const char* stage, const Options& options, const Outputs*... outputs) {
  CheckOptions(stage, options);
  PSFM_CHECK_MSG(((outputs != nullptr) && ...), stage << ": an output pointer is null");
  return SteadyNow();
}

}  // namespace psfm
