#include "psfm/core/format.h"

#include <cstdio>

namespace psfm {

std::string SignificantDigits(double v, int digits) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, v);
  return buffer;
}

}  // namespace psfm
