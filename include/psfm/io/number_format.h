// Decimal output that reads back to the same double (shortest round-trip form).
#pragma once

#include <string>

namespace psfm::io {

// Appends the shortest decimal that parses back to `value`; "nan", "inf", "-inf"
// for the non-finite.
void AppendDouble(std::string* out, double value);
std::string FormatDouble(double value);

}  // namespace psfm::io
