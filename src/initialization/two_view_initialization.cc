#include "psfm/initialization/two_view_initialization.h"

#include <limits>
#include <map>
#include <sstream>

#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"
#include "psfm/geometry/fundamental.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/optimal_triangulation.h"
#include "psfm/geometry/resection.h"
#include "psfm/geometry/triangulation.h"

namespace psfm {

bool TwoViewInitializationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "TwoViewInitializationOptions: ");
  if (first_frame < -1 || second_frame < -1) return fail("frames must be >= 0 (or -1: choose)");
  if (first_frame >= 0 && first_frame == second_frame) return fail("the two frames must differ");
  return true;
}

std::string TwoViewInitializationSummary::BriefReport() const {
  std::ostringstream out;
  out << "two-view initialization: " << ToString(termination) << ", frames " << first_frame << " and "
      << second_frame << " (" << pair_shared_tracks << " shared tracks), " << triangulated_tracks
      << " tracks triangulated";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

TwoViewInitializationSummary RunTwoViewInitialization(const TwoViewInitializationOptions& options,
                                                      const Tracks& tracks, Cameras* cameras,
                                                      Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  TwoViewInitializationSummary summary;
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  PSFM_CHECK_MSG(options.first_frame < F && options.second_frame < F,
                 "frames " << options.first_frame << ", " << options.second_frame << " of " << F);
  auto finish = [&](const std::string& message) {
    summary.message = message;
    summary.time_s =
        SecondsSince(start);
    return summary;
  };
  if (F < 2) return finish("needs at least 2 frames, the input has " + std::to_string(F));

  // Shared tracks of every pair (or of the requested one), counted per track.
  std::map<std::pair<FrameIndex, FrameIndex>, int> shared;
  for (TrackIndex t = 0; t < N; ++t) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    for (std::size_t u = 0; u < obs.size(); ++u) {
      for (std::size_t v = u + 1; v < obs.size(); ++v) {
        ++shared[{tracks.observation(obs[u]).frame, tracks.observation(obs[v]).frame}];
      }
    }
  }
  FrameIndex a = options.first_frame, b = options.second_frame;
  if (a < 0 || b < 0) {
    int most = -1;
    for (const auto& [pair, count] : shared) {
      const bool fits = (a < 0 || pair.first == a || pair.second == a) &&
                        (b < 0 || pair.first == b || pair.second == b);
      if (fits && count > most) {
        most = count;
        a = pair.first;
        b = pair.second;
      }
    }
    if (most < 0) return finish("no two frames share a track");
  }
  summary.first_frame = a;
  summary.second_frame = b;

  std::vector<Vec2> xa, xb;
  std::vector<TrackIndex> pair_tracks;
  for (TrackIndex t = 0; t < N; ++t) {
    Vec2 pa = Vec2::Constant(std::numeric_limits<double>::quiet_NaN()), pb = pa;
    for (std::int32_t k : tracks.track_observations(t)) {
      const Observation& o = tracks.observation(k);
      if (o.frame == a) pa = Vec2(o.x, o.y);
      if (o.frame == b) pb = Vec2(o.x, o.y);
    }
    if (pa.allFinite() && pb.allFinite()) {
      xa.push_back(pa);
      xb.push_back(pb);
      pair_tracks.push_back(t);
    }
  }
  summary.pair_shared_tracks = static_cast<int>(pair_tracks.size());
  Result<Mat3> fundamental = EstimateFundamental8Point(xa, xb);
  if (!fundamental.ok()) {
    return finish("frames " + std::to_string(tracks.frame_info(a).label) + " and " +
                  std::to_string(tracks.frame_info(b).label) + ": " + fundamental.status().message());
  }
  summary.F = *fundamental;

  // Canonic cameras of the pair's normalized F (well conditioned), in pixels.
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  const Mat3 Fn = normalization.inverse_transform(b).transpose() * summary.F *
                  normalization.inverse_transform(a);
  Mat34 Pa, Pb;
  CanonicCameras(Fn / Fn.norm(), &Pa, &Pb);
  cameras->assign(F, Mat34::Constant(std::numeric_limits<double>::quiet_NaN()));
  (*cameras)[a] = normalization.DenormalizeCamera(a, Pa);
  (*cameras)[b] = normalization.DenormalizeCamera(b, Pb);
  *points = Points4::Constant(4, N, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t k = 0; k < pair_tracks.size(); ++k) {
    const Result<Vec4> P =
        options.optimal_triangulation
            ? TriangulateOptimalTwoView(summary.F, (*cameras)[a], (*cameras)[b], xa[k], xb[k])
            : TriangulateLinear({(*cameras)[a], (*cameras)[b]}, {xa[k], xb[k]});
    if (P.ok()) points->col(pair_tracks[k]) = *P;
  }

  // Further frames by linear resection from the pair's points.
  for (FrameIndex f = 0; f < F; ++f) {
    if (f == a || f == b) continue;
    std::vector<Vec2> x;
    std::vector<Vec4> X;
    for (const Observation& o : tracks.frame_observations(f)) {
      const Vec4 P = points->col(o.track);
      if (P.allFinite()) {
        x.emplace_back(o.x, o.y);
        X.push_back(P);
      }
    }
    const Result<Mat34> M = ResectLinear(x, X);
    if (!M.ok()) {
      return finish("frame " + std::to_string(tracks.frame_info(f).label) +
                    " cannot be registered from the pair's points: " + M.status().message());
    }
    (*cameras)[f] = *M;
  }
  // Every other track from all its views.
  const Points4 all = TriangulateTracks(tracks, *cameras);
  for (TrackIndex t = 0; t < N; ++t) {
    if (!points->col(t).allFinite()) points->col(t) = all.col(t);
    summary.triangulated_tracks += points->col(t).allFinite();
  }
  summary.termination = Termination::kClosedForm;
  return finish("");
}

}  // namespace psfm
