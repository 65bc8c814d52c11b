#include "psfm/factorization/affine_factorization.h"

#include <limits>
#include <sstream>

#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/linalg/low_rank.h"

namespace psfm {

bool AffineFactorizationOptions::Check(std::string* why) const {
  if (min_complete_tracks < 4) {
    if (why) *why = "AffineFactorizationOptions::min_complete_tracks must be >= 4";
    return false;
  }
  return true;
}

std::string AffineFactorizationSummary::BriefReport() const {
  std::ostringstream out;
  out << "affine factorization: " << ToString(termination) << ", " << complete_tracks
      << " complete tracks factorized, " << triangulated_tracks << " triangulated";
  if (failed_tracks) out << ", " << failed_tracks << " failed";
  out << ResultTail();
  return out.str();
}

AffineFactorizationSummary RunAffineFactorization(const AffineFactorizationOptions& options,
                                                  const Tracks& tracks, Cameras* cameras,
                                                  Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  AffineFactorizationSummary summary;
  const int F = tracks.num_frames();
  const std::vector<TrackIndex> complete = tracks.CompleteTracks();
  summary.complete_tracks = static_cast<int>(complete.size());

  if (F < 2) {
    summary.message = "needs at least 2 frames, the input has " + std::to_string(F);
    return summary;
  }
  if (summary.complete_tracks < options.min_complete_tracks) {
    std::ostringstream m;
    m << "affine factorization needs tracks seen in every frame: " << summary.complete_tracks
      << " of " << tracks.num_tracks() << " tracks are complete (" << 100.0 * tracks.missing_fraction()
      << " % of the data is missing), fewer than " << options.min_complete_tracks
      << "; use a method for missing data (--method auto or bilinear)";
    summary.message = m.str();
    return summary;
  }

  // Data matrix of the complete tracks in normalized coordinates, unit depths:
  // rows (x, y, 1) per frame.
  const Tracks subset = tracks.SelectTracks(complete);
  const HartleyNormalization normalization = HartleyNormalization::Compute(subset);
  const Tracks normalized = normalization.Apply(subset);
  MatX W(3 * F, subset.num_tracks());
  for (const Observation& o : normalized.observations()) {
    W.block<3, 1>(3 * o.frame, o.track) = Vec3(o.x, o.y, 1.0);
  }
  const TruncatedSvd svd = BestRankApproximation(W, 4, &summary.singular_values);
  const MatX left = svd.Left(), right = svd.Right();

  cameras->resize(F);
  for (FrameIndex f = 0; f < F; ++f) {
    (*cameras)[f] = normalization.DenormalizeCamera(f, left.block<3, 4>(3 * f, 0));
  }
  *points = Points4::Constant(4, tracks.num_tracks(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < complete.size(); ++i) {
    points->col(complete[i]) = right.col(static_cast<Eigen::Index>(i));
  }

  if (summary.complete_tracks < tracks.num_tracks()) {
    std::vector<TrackIndex> incomplete;
    std::vector<char> is_complete(tracks.num_tracks(), 0);
    for (TrackIndex t : complete) is_complete[t] = 1;
    for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
      if (!is_complete[t]) incomplete.push_back(t);
    }
    std::ostringstream m;
    m << incomplete.size() << " of " << tracks.num_tracks()
      << " tracks are not seen in every frame; the affine factorization used the "
      << summary.complete_tracks << " complete ones";
    if (options.triangulate_incomplete) {
      std::vector<TrackIndex> failed;
      const Points4 rest = TriangulateTracks(tracks.SelectTracks(incomplete), *cameras, &failed);
      std::vector<char> did_fail(incomplete.size(), 0);
      for (TrackIndex t : failed) did_fail[t] = 1;
      for (std::size_t i = 0; i < incomplete.size(); ++i) {
        points->col(incomplete[i]) = rest.col(static_cast<Eigen::Index>(i));
      }
      summary.failed_tracks = static_cast<int>(failed.size());
      summary.triangulated_tracks = static_cast<int>(incomplete.size() - failed.size());
      m << " and triangulated the rest";
      if (!failed.empty()) m << " (" << failed.size() << " could not be triangulated)";
    } else {
      summary.failed_tracks = static_cast<int>(incomplete.size());
    }
    m << "; a missing-data method (--method auto or bilinear) uses every track";
    summary.warnings.push_back({"missing_data", m.str()});
  }

  IterationRecord record;
  const ErrorStats stats = ReprojectionStats(tracks, *cameras, *points);
  record.cost = (W - left * right).squaredNorm();
  record.SetErrors(stats);
  summary.time_s = SecondsSince(start);
  record.time_s = summary.time_s;
  summary.history.push_back(record);
  summary.termination = Termination::kClosedForm;
  return summary;
}

}  // namespace psfm
