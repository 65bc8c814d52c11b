// A reconstruction against Euclidean ground truth (docs/ground_truth.md): the
// reconstruction is mapped into the truth's frame by a transformation fitted to
// the cameras, then its camera centres (and points, when the truth has them)
// are compared with the true ones, relative to the size of the true scene.
//
//   camera_centre_error_rel = sqrt(mean_i |c_i' - c_i|²) / sqrt(mean_i |c_i - c̄|²)
//   point_error_rel         = mean_j |X_j' - X_j|     / sqrt(mean_j |X_j - X̄|²)
//
// c_i, X_j true, c_i', X_j' aligned; c̄, X̄ the centroids of the true centres
// and of the true points (every finite true point, measured or not).
//
// Two alignments:
//  - projective (a projective reconstruction): a 4x4 H fitted linearly to the
//    camera matrices, M_i H^-1 ~ T_i (AlignCamerasProjective on conditioned
//    cameras), not refined;
//  - similarity (a metric reconstruction): s R c + t fitted to the camera
//    centres by Umeyama's closed form, which is the exact least-squares
//    minimizer of Σ |s R c_i + t - c_i^true|²; nothing left to refine.
// In both, `transform` maps a point of the reconstruction's frame to the
// truth's: X_truth ~ transform * [X; 1] (projective: * P).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

enum class GroundTruthAlignment { kProjective, kSimilarity };
// "projective", "similarity": the names report.json uses.
const char* ToString(GroundTruthAlignment alignment);
PSFM_ENUM_NAMES(GroundTruthAlignment, {GroundTruthAlignment::kProjective, "projective"},
                {GroundTruthAlignment::kSimilarity, "similarity"});

struct GroundTruthEvaluation {
  GroundTruthAlignment alignment = GroundTruthAlignment::kProjective;
  // Reconstruction frame -> truth frame; unit Frobenius norm when projective,
  // [s R, t; 0 0 0 1] when a similarity.
  Mat4 transform = Mat4::Constant(std::numeric_limits<double>::quiet_NaN());
  double scale = std::numeric_limits<double>::quiet_NaN();  // s (similarity only)
  // Similarity only: the true points lie behind the true cameras taken with
  // det(left 3x3) > 0, so the truth's frame is left-handed (Oxford's house)
  // and the alignment a reflection (det = −1) rather than a rotation.
  bool truth_mirrored = false;
  // Similarity with true points: the point errors are measured after the
  // similarity fitted to the points themselves (the shape's error up to a
  // similarity); `transform` stays the one fitted to the centres. Projective:
  // unused (NaN), the points go through `transform`.
  Mat4 point_transform = Mat4::Constant(std::numeric_limits<double>::quiet_NaN());

  int cameras_compared = 0;
  // RMS distance of the aligned centres from the true ones (truth's units),
  // and divided by the RMS distance of the true centres from their centroid.
  // Infinite when an aligned centre lands at infinity.
  double camera_centre_error_rms = std::numeric_limits<double>::quiet_NaN();
  double camera_centre_error_rel = std::numeric_limits<double>::quiet_NaN();

  // Only with true points. Points are measured where both sides are finite;
  // `points_missing` counts true points whose track has no reconstructed
  // point. Infinite when an aligned point lands at infinity.
  bool has_points = false;
  std::int64_t points_compared = 0;
  std::int64_t points_missing = 0;
  double point_error_mean = std::numeric_limits<double>::quiet_NaN();  // truth's units
  double point_error_max = std::numeric_limits<double>::quiet_NaN();
  double point_error_rel = std::numeric_limits<double>::quiet_NaN();

  std::string BriefReport() const;
};

// A projective reconstruction (one camera per frame, one point column per
// track, NaN columns = no point) against true cameras (one per frame, in
// pixels of the tracks) and optionally true points (3 x tracks, NaN columns =
// unknown; see GroundTruthPointsForTracks). InvalidInput on counts that
// differ, fewer than 3 cameras, non-finite cameras; Failed when the alignment
// is degenerate or the true centres are all the same.
Result<GroundTruthEvaluation> EvaluateProjective(const Cameras& cameras, const Points4& points,
                                                 const Cameras& truth_cameras,
                                                 const Points3* truth_points = nullptr);

// A metric reconstruction given by its camera centres (one per frame) and 3D
// points (3 x tracks, NaN columns = no point); errors as above. The fit is a
// rotation unless the true points show a left-handed truth
// (TruthFrameIsMirrored), then a reflection; without true points the truth is
// taken as right-handed. The centres are compared after the similarity fitted
// to them, the points after the one fitted to the points. InvalidInput
// as above; Failed when the centres (either side) are collinear or coincide,
// which leaves the similarity undetermined.
// A truth in a left-handed frame is reached by a reflection: that is read from
// truth_points, or without them from `tracks` (the reconstruction's, one frame
// per true camera) triangulated with the true cameras; with neither, a
// rotation is assumed.
Result<GroundTruthEvaluation> EvaluateSimilarity(const std::vector<Vec3>& camera_centres,
                                                 const Points3& points,
                                                 const Cameras& truth_cameras,
                                                 const Points3* truth_points = nullptr,
                                                 const Tracks* tracks = nullptr);

// Whether most true points lie behind the true cameras, each taken with the
// sign that makes its left 3x3 determinant positive: a left-handed truth.
bool TruthFrameIsMirrored(const Cameras& truth_cameras, const Points3& truth_points);
// The same with the points triangulated (linearly) from the tracks with the
// true cameras, for a truth that comes without points.
bool TruthFrameIsMirrored(const Cameras& truth_cameras, const Tracks& tracks);

// The true points in the order of `tracks`: column t is point number
// tracks.track_label(t) of the file (io/points_format.h reads it) (label = the track's position in the input
// for the matrix, Oxford and Blender formats). `input_tracks` is the number of
// tracks the input had before validation (ValidationSummary::input_tracks);
// the file must have exactly that many points (InvalidInput naming `source`
// otherwise), and every label must be a point number of the file.
Result<Points3> GroundTruthPointsForTracks(const Points3& points_by_label, const Tracks& tracks,
                                           std::int64_t input_tracks, const std::string& source);

}  // namespace psfm
