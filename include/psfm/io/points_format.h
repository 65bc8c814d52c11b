// 3D points, one per track: the ground truth of `--ground-truth-points`.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm::io {

// The POINTS file of `--ground-truth-points` (the Oxford p3d files): one
// "X Y Z" content line per track of the input, in its order; '#' lines and
// blank lines are skipped. InvalidInput naming file:line on a malformed line or
// a non-finite value, or on an empty file; IoError when it cannot be read.
Result<Points3> ParseGroundTruthPoints(std::string_view text, const std::string& source);
Result<Points3> ReadGroundTruthPoints(const std::string& path);

}  // namespace psfm::io
