#include "psfm/core/status.h"

namespace psfm {

const char* ToString(Status::Code code) { return EnumToName(code); }

std::string Status::ToString() const {
  if (ok()) return "ok";
  return std::string(psfm::ToString(code_)) + ": " + message_;
}

std::string LocatedMessage(const std::string& path, long long line, const std::string& what) {
  std::string out = path;
  if (line > 0) out += ":" + std::to_string(line);
  return out + ": " + what;
}

}  // namespace psfm
