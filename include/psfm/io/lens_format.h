// Lenses as text, `distortion.txt` beside cameras.txt (docs/formats.md):
//   # comments (whole lines, or the rest of a line after '#')
//   FRAME CX CY UNIT K1 K2        <- one line per frame, frames in order
// the radial distortion x_d = c + (x_u − c) (1 + k1 ρ² + k2 ρ⁴),
// ρ = |x_u − c| / unit (core/lens.h), c = (CX, CY) and UNIT in the pixels of
// the tracks, FRAME the frame's label in the input. Values in their shortest
// round-trip form.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "psfm/core/lens.h"
#include "psfm/core/status.h"

namespace psfm::io {

struct LensEntry {
  std::int64_t frame = 0;  // the frame's label
  RadialDistortion lens;
};

// The comment (any number of lines) goes first, each line behind "# ".
std::string FormatLenses(const std::vector<LensEntry>& lenses, const std::string& comment = "");
Status WriteLenses(const std::string& path, const std::vector<LensEntry>& lenses,
                   const std::string& comment = "");

// InvalidInput naming file:line on a line without exactly 6 values, a frame
// that is not an integer, a value that is not finite, a unit that is not > 0,
// or no lens at all.
Result<std::vector<LensEntry>> ParseLenses(std::string_view text, const std::string& source);
Result<std::vector<LensEntry>> ReadLenses(const std::string& path);

}  // namespace psfm::io
