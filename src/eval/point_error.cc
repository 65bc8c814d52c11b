#include "psfm/eval/point_error.h"

#include <algorithm>
#include <cmath>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/projective_alignment.h"

namespace psfm {

Result<PointErrorStats> PointErrorAfterProjectiveAlignment(const Points4& reconstructed,
                                                           const Points3& truth) {
  PSFM_CHECK_MSG(reconstructed.cols() == truth.cols(),
                 reconstructed.cols() << " reconstructed points for " << truth.cols()
                                      << " true points");
  const Result<Mat4> H = AlignPointsProjective(reconstructed, truth);
  if (!H.ok()) return H.status();
  PointErrorStats stats;
  stats.alignment = *H;
  double sum = 0.0, sum_squared = 0.0, max = 0.0;
  for (Eigen::Index j = 0; j < truth.cols(); ++j) {
    if (!truth.col(j).allFinite()) continue;
    const Vec4 P = reconstructed.col(j);
    if (!P.allFinite()) {
      ++stats.missing;
      continue;
    }
    const Vec3 X = Dehomogenize(*H * P);
    double d = (X - truth.col(j)).norm();
    if (!std::isfinite(d)) d = std::numeric_limits<double>::infinity();
    ++stats.count;
    sum += d;
    sum_squared += d * d;
    max = std::max(max, d);
  }
  if (stats.count > 0) {
    const double n = static_cast<double>(stats.count);
    stats.mean = sum / n;
    stats.max = max;
    stats.rms = std::sqrt(sum_squared / n);
  }
  return stats;
}

}  // namespace psfm
