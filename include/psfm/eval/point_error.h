// 3D error of a projective reconstruction against Euclidean ground truth, after
// the best projective alignment of one onto the other.
#pragma once

#include <cstdint>
#include <limits>

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm {

struct PointErrorStats {
  std::int64_t count = 0;    // points measured: finite on both sides
  std::int64_t missing = 0;  // truth known but the reconstruction not finite (not measured)
  // Euclidean distances in the truth's units; infinite if an aligned point
  // lands at infinity.
  double mean = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  double rms = std::numeric_limits<double>::quiet_NaN();
  // H with dehomogenize(H reconstructed_j) ≈ truth_j (AlignPointsProjective).
  Mat4 alignment = Mat4::Constant(std::numeric_limits<double>::quiet_NaN());
};

// Columns whose truth has a non-finite entry are skipped (and not counted);
// reconstructed columns that are not finite, where the truth is, are counted
// in `missing`. Failed when the alignment fails (fewer than 5 points, degenerate).
Result<PointErrorStats> PointErrorAfterProjectiveAlignment(const Points4& reconstructed,
                                                           const Points3& truth);

}  // namespace psfm
