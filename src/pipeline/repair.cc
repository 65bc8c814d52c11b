#include "psfm/pipeline/repair.h"

#include <sstream>

#include "psfm/core/check.h"
#include "psfm/geometry/resection.h"
#include "psfm/geometry/triangulation.h"

namespace psfm {

namespace {

bool Finite(const Mat34& M) { return M.allFinite() && !M.isZero(0.0); }

}  // namespace

std::string RepairSummary::Describe(const Tracks& tracks) const {
  auto frames = [&](const std::vector<FrameIndex>& list) {
    std::ostringstream out;
    for (std::size_t k = 0; k < list.size() && k < 10; ++k) {
      out << (k ? ", " : "") << tracks.frame_info(list[k]).label;
    }
    if (list.size() > 10) out << " and " << list.size() - 10 << " more";
    return out.str();
  };
  std::ostringstream out;
  bool first = true;
  auto part = [&](int n, const std::string& what) {
    if (n == 0) return;
    out << (first ? "" : ", ") << n << " " << what;
    first = false;
  };
  part(cameras_resected, "non-finite camera(s) resected again (frames " + frames(frames_resected) + ")");
  part(points_triangulated, "non-finite point(s) triangulated again");
  part(cameras_left, "camera(s) left non-finite (frames " + frames(frames_left) +
                         ": too few finite points in view)");
  part(points_left, "point(s) left non-finite (fewer than 2 finite views, or degenerate)");
  return out.str();
}

RepairSummary RepairNonFinite(const Tracks& tracks, Cameras* cameras, Points4* points) {
  PSFM_CHECK(cameras != nullptr && points != nullptr);
  PSFM_CHECK(static_cast<int>(cameras->size()) == tracks.num_frames() &&
             points->cols() == tracks.num_tracks());
  RepairSummary summary;
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  std::vector<char> bad_camera(F, 0), bad_point(N, 0);
  bool any = false;
  for (FrameIndex f = 0; f < F; ++f) any |= (bad_camera[f] = !Finite((*cameras)[f])) != 0;
  for (TrackIndex t = 0; t < N; ++t) {
    const Vec4 X = points->col(t);
    any |= (bad_point[t] = tracks.track_length(t) >= 2 && (!X.allFinite() || X.isZero(0.0))) != 0;
  }
  if (!any) return summary;
  std::vector<char> was_bad_camera = bad_camera, was_bad_point = bad_point;
  std::vector<Mat34> views;
  std::vector<Vec2> image;
  std::vector<Vec4> known;
  for (int round = 0; round < 2; ++round) {
    for (TrackIndex t = 0; t < N; ++t) {
      if (!bad_point[t]) continue;
      views.clear();
      image.clear();
      for (std::int32_t k : tracks.track_observations(t)) {
        const Observation& o = tracks.observation(k);
        if (bad_camera[o.frame]) continue;
        views.push_back((*cameras)[o.frame]);
        image.emplace_back(o.x, o.y);
      }
      if (views.size() < 2) continue;
      const Result<Vec4> X = TriangulateLinear(views, image);
      if (!X.ok()) continue;
      points->col(t) = *X;
      bad_point[t] = 0;
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (!bad_camera[f]) continue;
      image.clear();
      known.clear();
      for (const Observation& o : tracks.frame_observations(f)) {
        const Vec4 X = points->col(o.track);
        if (!X.allFinite() || X.isZero(0.0)) continue;
        image.emplace_back(o.x, o.y);
        known.push_back(X);
      }
      if (known.size() < 6) continue;
      const Result<Mat34> M = ResectLinear(image, known);
      if (!M.ok()) continue;
      (*cameras)[f] = *M;
      bad_camera[f] = 0;
    }
  }
  for (FrameIndex f = 0; f < F; ++f) {
    if (!was_bad_camera[f]) continue;
    if (bad_camera[f]) {
      ++summary.cameras_left;
      summary.frames_left.push_back(f);
    } else {
      ++summary.cameras_resected;
      summary.frames_resected.push_back(f);
    }
  }
  for (TrackIndex t = 0; t < N; ++t) {
    if (!was_bad_point[t]) continue;
    if (bad_point[t]) {
      ++summary.points_left;
    } else {
      ++summary.points_triangulated;
    }
  }
  return summary;
}

}  // namespace psfm
