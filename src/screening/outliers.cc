#include "psfm/screening/outliers.h"

#include <algorithm>
#include <cmath>

#include "psfm/core/check.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/triangulation.h"

namespace psfm {

bool OutlierOptions::Check(std::string* why) const {
  auto fail = [&](const char* what) {
    if (why) *why = what;
    return false;
  };
  if (!(threshold_px >= 0.0) || !std::isfinite(threshold_px)) {
    return fail("outliers.threshold_px must be >= 0 (0 = automatic)");
  }
  if (!(sigma_multiple > 0.0) || !std::isfinite(sigma_multiple)) {
    return fail("outliers.sigma_multiple must be > 0");
  }
  if (!(min_threshold_px >= 0.0) || !std::isfinite(min_threshold_px)) {
    return fail("outliers.min_threshold_px must be >= 0");
  }
  if (max_rounds < 1) return fail("outliers.max_rounds must be >= 1");
  if (min_frame_observations < 0) return fail("outliers.min_frame_observations must be >= 0");
  if (max_listed < 0) return fail("outliers.max_listed must be >= 0");
  return true;
}

OutlierDetection DetectOutliers(const OutlierOptions& options, const Tracks& tracks,
                                const Cameras& cameras, const Points4& points) {
  CheckOptions(__func__, options);
  const std::vector<double> errors = ReprojectionErrors(tracks, cameras, points);
  OutlierDetection detection;
  if (options.threshold_px > 0.0) {
    detection.threshold_px = options.threshold_px;
  } else {
    // Non-finite errors are outliers whatever the threshold.
    detection.sigma_px = RobustNoiseSigma(errors);
    detection.threshold_px =
        std::max(options.min_threshold_px, options.sigma_multiple * detection.sigma_px);
  }
  std::vector<char> has_point(static_cast<std::size_t>(tracks.num_tracks()));
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) has_point[t] = points.col(t).allFinite();
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    const std::int64_t begin = tracks.frame_observations(f).data() - tracks.observations().data();
    const std::int64_t end = begin + tracks.frame_size(f);
    std::vector<std::int64_t> flagged;
    for (std::int64_t k = begin; k < end; ++k) {
      if (has_point[tracks.observation(k).track] && !(errors[k] <= detection.threshold_px)) {
        flagged.push_back(k);
      }
    }
    if (flagged.empty()) continue;
    if (tracks.frame_size(f) - static_cast<int>(flagged.size()) < options.min_frame_observations) {
      detection.frames_kept.push_back(f);
      continue;
    }
    detection.observations.insert(detection.observations.end(), flagged.begin(), flagged.end());
    for (std::int64_t k : flagged) detection.errors_px.push_back(errors[static_cast<std::size_t>(k)]);
  }
  return detection;
}

namespace {

// Observations of track t (indices into tracks.observations()) within
// threshold_px of point X.
std::vector<std::int32_t> AgreeingObservations(const Tracks& tracks, TrackIndex t,
                                               const Cameras& cameras, const Vec4& X,
                                               double threshold_px) {
  std::vector<std::int32_t> agreeing;
  for (std::int32_t k : tracks.track_observations(t)) {
    const Observation& o = tracks.observation(k);
    if (ReprojectionResidual(o, cameras[o.frame], X).norm() <= threshold_px) agreeing.push_back(k);
  }
  return agreeing;
}

Result<Vec4> TriangulateFrom(const Tracks& tracks, const Cameras& cameras,
                             const std::vector<std::int32_t>& indices) {
  std::vector<Mat34> P;
  std::vector<Vec2> x;
  for (std::int32_t k : indices) {
    const Observation& o = tracks.observation(k);
    P.push_back(cameras[o.frame]);
    x.emplace_back(o.x, o.y);
  }
  return TriangulateLinear(P, x);
}

}  // namespace

int RetriangulateDisputedTracks(const Tracks& tracks, const Cameras& cameras,
                                const OutlierDetection& detection, Points4* points) {
  PSFM_CHECK(points != nullptr && points->cols() == tracks.num_tracks());
  std::vector<int> flagged(static_cast<std::size_t>(tracks.num_tracks()), 0);
  for (std::int64_t k : detection.observations) ++flagged[tracks.observation(k).track];
  // Long tracks: a fixed budget of pairs, spread over the track.
  constexpr int kMaxPairs = 300;
  int replaced = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const auto indices = tracks.track_observations(t);
    const int n = static_cast<int>(indices.size());
    if (n < 3 || 2 * flagged[t] <= n) continue;
    const int pairs = n * (n - 1) / 2;
    const int stride = std::max(1, pairs / kMaxPairs);
    std::vector<std::int32_t> best;
    int pair = 0;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b, ++pair) {
        if (pair % stride != 0) continue;
        const Result<Vec4> X = TriangulateFrom(tracks, cameras, {indices[a], indices[b]});
        if (!X.ok()) continue;
        std::vector<std::int32_t> agreeing =
            AgreeingObservations(tracks, t, cameras, *X, detection.threshold_px);
        if (agreeing.size() > best.size()) best = std::move(agreeing);
      }
    }
    if (static_cast<int>(best.size()) < 2 || static_cast<int>(best.size()) <= n - flagged[t]) {
      continue;
    }
    const Result<Vec4> X = TriangulateFrom(tracks, cameras, best);
    if (!X.ok()) continue;
    // The linear fit of the majority may disagree with some of it; keep it
    // only if it still does better than the old point.
    if (static_cast<int>(AgreeingObservations(tracks, t, cameras, *X, detection.threshold_px)
                             .size()) <= n - flagged[t]) {
      continue;
    }
    points->col(t) = *X;
    ++replaced;
  }
  return replaced;
}

Tracks RemoveObservations(const Tracks& tracks, std::vector<std::int64_t>* indices) {
  PSFM_CHECK(indices != nullptr);
  std::vector<char> removed(static_cast<std::size_t>(tracks.num_observations()), 0);
  for (std::int64_t k : *indices) {
    PSFM_CHECK(k >= 0 && k < tracks.num_observations());
    removed[static_cast<std::size_t>(k)] = 1;
  }
  // A track seen once carries nothing: its last observation goes too.
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    int kept = 0;
    for (std::int32_t k : tracks.track_observations(t)) kept += removed[k] ? 0 : 1;
    if (kept == 1) {
      for (std::int32_t k : tracks.track_observations(t)) removed[k] = 1;
    }
  }
  indices->clear();
  for (std::size_t k = 0; k < removed.size(); ++k) {
    if (removed[k]) indices->push_back(static_cast<std::int64_t>(k));
  }
  std::vector<Observation> observations;
  observations.reserve(tracks.observations().size());
  for (std::size_t k = 0; k < removed.size(); ++k) {
    if (!removed[k]) observations.push_back(tracks.observation(static_cast<std::int64_t>(k)));
  }
  Tracks out(tracks.num_frames(), tracks.num_tracks(), std::move(observations));
  out.set_frame_infos(tracks.frame_infos());
  out.set_track_labels(tracks.track_labels());
  return out;
}

}  // namespace psfm
