#include "psfm/eval/reprojection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/geometry/resection.h"

namespace psfm {

Vec2 ReprojectionResidual(const Observation& observation, const Mat34& M, const Vec4& P) {
  const Vec2 r = Project(M, P) - Vec2(observation.x, observation.y);
  if (!r.allFinite()) return Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  return r;
}

std::vector<double> ReprojectionErrors(const Tracks& tracks, const Cameras& cameras,
                                       const Points4& points) {
  return ReprojectionErrors(tracks, cameras, points, {});
}

std::vector<double> ReprojectionErrors(const Tracks& tracks, const Cameras& cameras,
                                       const Points4& points,
                                       const std::vector<RadialDistortion>& lenses) {
  PSFM_CHECK_MSG(lenses.empty() || static_cast<int>(lenses.size()) == tracks.num_frames(),
                 lenses.size() << " lenses for " << tracks.num_frames() << " frames");
  PSFM_CHECK_MSG(static_cast<int>(cameras.size()) == tracks.num_frames(),
                 cameras.size() << " cameras for " << tracks.num_frames() << " frames");
  PSFM_CHECK_MSG(points.cols() == tracks.num_tracks(),
                 points.cols() << " points for " << tracks.num_tracks() << " tracks");
  std::vector<double> errors;
  errors.reserve(static_cast<std::size_t>(tracks.num_observations()));
  for (const Observation& o : tracks.observations()) {
    Vec2 r;
    if (lenses.empty()) {
      r = ReprojectionResidual(o, cameras[o.frame], points.col(o.track));
    } else {
      r = Distort(lenses[o.frame], Project(cameras[o.frame], Vec4(points.col(o.track)))) -
          Vec2(o.x, o.y);
    }
    const double e = r.norm();
    errors.push_back(std::isfinite(e) ? e : std::numeric_limits<double>::infinity());
  }
  return errors;
}

ErrorStats ReprojectionStats(const Tracks& tracks, const Cameras& cameras, const Points4& points) {
  return ComputeStats(ReprojectionErrors(tracks, cameras, points));
}

ErrorStats ReprojectionStats(const Tracks& tracks, const Cameras& cameras, const Points4& points,
                             const std::vector<RadialDistortion>& lenses) {
  return ComputeStats(ReprojectionErrors(tracks, cameras, points, lenses));
}

Result<ErrorStats> ResectedReprojectionStats(const Tracks& tracks, const Points4& points) {
  const Result<Cameras> cameras = ResectFrames(tracks, points);
  if (!cameras.ok()) return cameras.status();
  return ReprojectionStats(tracks, *cameras, points);
}

Result<ErrorStats> TestViewStats(const Tracks& test_tracks, const Points4& points) {
  const Result<Cameras> cameras = ResectFrames(test_tracks, points);
  if (!cameras.ok()) return Status::Failed("test views: " + cameras.status().message());
  return ReprojectionStats(test_tracks, *cameras, points);
}

}  // namespace psfm
