// Numbers in messages and pictures, formatted one way everywhere ("%.*g").
#pragma once

#include <string>

namespace psfm {

// v with `digits` significant digits: 0.000123, 1.23e+09, 4.5.
std::string SignificantDigits(double v, int digits = 3);

}  // namespace psfm
