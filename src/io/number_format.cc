#include "psfm/io/number_format.h"

#include <charconv>
#include <cmath>

namespace psfm::io {

void AppendDouble(std::string* out, double value) {
  if (std::isnan(value)) {
    *out += "nan";
    return;
  }
  if (std::isinf(value)) {
    *out += value > 0 ? "inf" : "-inf";
    return;
  }
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out->append(buffer, result.ptr);
}

std::string FormatDouble(double value) {
  std::string out;
  AppendDouble(&out, value);
  return out;
}

}  // namespace psfm::io
