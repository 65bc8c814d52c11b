#include "psfm/factorization/epipolar_depths.h"

#include <cmath>

#include "psfm/geometry/fundamental.h"

namespace psfm {

Result<MatX> EpipolarDepths(const Tracks& tracks) {
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  PSFM_CHECK_MSG(tracks.complete(), "EpipolarDepths needs complete tracks");
  MatX depths = MatX::Ones(F, N);
  auto point = [&](FrameIndex f, TrackIndex j) {
    const Observation& o = tracks.frame_observations(f)[static_cast<std::size_t>(j)];
    return Vec3(o.x, o.y, 1.0);
  };
  for (FrameIndex i = 1; i < F; ++i) {
    std::vector<Vec2> previous(N), current(N);
    for (TrackIndex j = 0; j < N; ++j) {
      previous[j] = point(i - 1, j).head<2>();
      current[j] = point(i, j).head<2>();
    }
    Result<Mat3> fundamental = EstimateFundamental8Point(previous, current);
    if (!fundamental.ok()) {
      return Status::Failed("epipolar depths: frames " + std::to_string(i - 1) + " and " +
                            std::to_string(i) + ": " + fundamental.status().message());
    }
    const Mat3& Fm = *fundamental;
    const Vec3 e = EpipoleInSecondView(Fm);
    for (TrackIndex j = 0; j < N; ++j) {
      const Vec3 q = point(i, j);
      const Vec3 exq = e.cross(q);
      const double denominator = exq.squaredNorm();
      // A point on the epipole carries no depth information: keep the previous
      // depth rather than divide by zero.
      depths(i, j) = denominator > 1e-24 ? depths(i - 1, j) * exq.dot(Fm * point(i - 1, j)) / denominator
                                         : depths(i - 1, j);
    }
    // Each F's sign is arbitrary: make the row's depths positive in the main.
    if (depths.row(i).sum() < 0) depths.row(i) *= -1.0;
    // And its scale: keep rows comparable so nothing under- or overflows along the chain.
    const double rms = depths.row(i).norm() / std::sqrt(static_cast<double>(N));
    if (rms > 0 && std::isfinite(rms)) depths.row(i) /= rms;
  }
  return depths;
}

}  // namespace psfm
