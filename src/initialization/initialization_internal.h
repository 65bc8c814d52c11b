// Private helpers shared by the missing-data initializers (block-wise and
// incremental): input checks, deterministic sampling, conditioned
// triangulation and resection with diagnostics, the resection–intersection
// growth that reaches the frames and tracks a first reconstruction does not
// cover, and the final re-resection / re-triangulation pass. Everything here
// works on Hartley-normalized tracks; thresholds are given in pixels and
// converted per frame with the normalization's scale.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/geometry/normalization.h"

namespace psfm::initialization_internal {

// A 3x4 camera has 11 degrees of freedom: 6 points give 12 equations.
inline constexpr int kMinResectionPoints = 6;

// Draws from std::mt19937_64 (whose output the standard fixes) through our own
// integer mapping, so that a seed gives the same samples with any library.
class Sampler {
 public:
  explicit Sampler(std::uint64_t seed) : engine_(seed) {}
  // k distinct integers of [0, n) (k <= n), in the order drawn.
  void Sample(int n, int k, std::vector<int>* out);

 private:
  int Below(int n);
  std::mt19937_64 engine_;
};

// A seed for one sub-problem (e.g. a frame pair), independent of the order in
// which sub-problems are visited.
std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0);

// Samples needed to draw one all-inlier sample of `sample_size` with the given
// confidence when a fraction `inlier_fraction` of the data are inliers;
// clamped to [0, cap].
int RansacIterations(double inlier_fraction, int sample_size, double confidence, int cap);

// For each frame, the frames it shares tracks with and how many, sorted by
// frame. O(Σ_t length(t)²) time, O(edges) memory.
std::vector<std::vector<std::pair<FrameIndex, int>>> SharedTrackCounts(const Tracks& tracks);

// "frame 3", "frames 3, 7 and 12", "frames 0, 1, …, 9 and 20 more" (labels
// added where they differ from the index).
std::string DescribeFrames(const Tracks& tracks, const std::vector<FrameIndex>& frames,
                           int max_listed = 10);
// A frame set as ranges: "0-14, 20, 22-25".
std::string DescribeFrameSet(const std::vector<FrameIndex>& frames);

// What every initializer needs of its input, checked before any work:
// >= 2 frames; >= min_tracks tracks seen in >= 2 frames; every frame with
// >= 6 tracks also seen in some other frame (else the frames go to
// *weak_frames and the status names them); the frames connected through
// shared tracks (else the status names the groups). `method` starts messages.
Status CheckInitializationInput(const Tracks& tracks, int min_tracks, const std::string& method,
                                std::vector<FrameIndex>* weak_frames);

// Why the frames `unreached` got no camera: "frames 15, 16 and 17 (seeing 3,
// 0 and 0 reconstructed points; 3 see fewer than the 6 a resection needs);
// they share 3 tracks with the reached frames: the sequence is (nearly)
// disconnected there; reconstruct the parts on their own". `points` holds the
// placed points (NaN columns for the others).
std::string DescribeUnreachedFrames(const Tracks& tracks, const Points4& points,
                                    const std::vector<FrameIndex>& unreached, int min_points);

// Failed when more than half of the tracks seen twice could not be
// triangulated: the cameras then do not determine the points (coincident
// centres, a degenerate configuration) and the result is no start.
Status CheckPlacedTracks(const Tracks& tracks, const std::vector<TrackIndex>& failed,
                         const std::string& method);

// Per-frame scale of the normalization (normalized = scale · pixels + shift):
// an error e in normalized coordinates is e / scale pixels.
std::vector<double> PixelScales(const HartleyNormalization& normalization);

// Linear triangulation as geometry/triangulation.h does it (rows scaled to
// unit norm, positive depth in most views), also returning the conditioning
// σ3/σ1 of the system: ~0 when the rays (nearly) coincide. False when the
// system is degenerate (σ3/σ1 <= 1e-9) or not finite.
bool TriangulateWithConditioning(const std::vector<const Mat34*>& cameras,
                                 const std::vector<Vec2>& image_points, Vec4* X,
                                 double* conditioning);

// The 4x4 homography H of P^3 with to_j ~ H from_j (homogeneous on both
// sides, points anywhere in P^3): both sets conditioned by
// ProjectiveConditioning3D and scaled to unit norm, then the DLT of the
// equations to_j ∧ H from_j = 0 (6 a point, rank 3). At least 5 points; Failed
// when the configuration does not determine H. H has unit Frobenius norm.
Result<Mat4> EstimateHomography3D(const std::vector<Vec4>& from, const std::vector<Vec4>& to);


using RefineCallback =
    std::function<void(Cameras* cameras, Points4* points, const std::vector<char>& registered)>;

struct GrowthOptions {
  int min_resection_points = kMinResectionPoints;
  // RANSAC over 6-point samples (reprojection error <= resection_threshold_px
  // in pixels) then least squares on the inliers; otherwise least squares on
  // every point the frame sees.
  bool robust_resection = false;
  double resection_threshold_px = 4.0;
  int ransac_max_iterations = 1000;
  int ransac_min_iterations = 20;
  double ransac_confidence = 0.999;
  std::uint64_t seed = 0;
  // Polish every linear resection and triangulation by Levenberg–Marquardt on
  // its reprojection error in pixels (the camera, or the point, alone).
  bool geometric = false;
  // A track is placed during growth only when its triangulation has
  // conditioning σ3/σ1 >= this and every view reprojects within
  // max_triangulation_error_px (pixels).
  double min_triangulation_conditioning = 0.0;
  double max_triangulation_error_px = std::numeric_limits<double>::infinity();
  // Triangulations in sweeps and in the final pass drop, one at a time and
  // worst first, views that reproject farther than this (pixels) while more
  // than two remain.
  double outlier_threshold_px = std::numeric_limits<double>::infinity();
  // After a frame is added, triangulate again (same checks; the old point is
  // kept when they fail) the placed points it sees, from all their views.
  bool retriangulate_seen = false;
  // After every this many frames added, one resection–intersection sweep over
  // everything registered (ResectAndTriangulateAll, keeping old points that
  // fail); 0 = never.
  int sweep_interval = 0;
  // Called (cameras in pixels, NaN for frames without one; points, NaN for
  // tracks without one) after the first triangulation and after every frame
  // the growth adds.
  RefineCallback refine;
};

struct GrowthReport {
  std::vector<FrameIndex> added_frames;  // resected by the growth, in order
  int triangulated_tracks = 0;           // placed by the growth
  int rejected_triangulations = 0;       // attempts refused by the checks (retried later)
  int failed_resections = 0;             // attempts that failed (retried with more points)
  int sweeps = 0;
};

// Resection–intersection growth on normalized tracks. cameras (normalized
// coordinates; non-finite = frame not registered) and points (non-finite
// column = track not placed) are completed in place: first every unplaced
// track seen by >= 2 registered frames is triangulated; then, repeatedly, the
// unregistered frame seeing the most placed points (>= min_resection_points;
// ties: the lower index) is resected and the tracks it makes triangulable are
// triangulated, until no frame can be added.
GrowthReport Grow(const Tracks& normalized, const HartleyNormalization& normalization,
                  const GrowthOptions& options, Cameras* cameras, Points4* points);

// Resects frame f from the placed points it sees (robustly or not, as the
// options say; polished when options.geometric). With a finite `current`
// camera and robust resection, the inliers are first taken from it (no
// sampling) when they are at least half the points. *inliers gets the number
// of points kept.
Result<Mat34> ResectFrame(const Tracks& normalized, FrameIndex f, const Points4& points,
                          double pixel_scale, const GrowthOptions& options, Sampler* sampler,
                          int* inliers, const Mat34* current = nullptr);

// Triangulates track t from its registered views: linear, polished when
// options.geometric (also from `previous`, if finite, keeping the better),
// views beyond options.outlier_threshold_px dropped when drop_outliers. False
// when fewer than 2 views or degenerate.
bool TriangulateTrack(const Tracks& normalized, TrackIndex t, const Cameras& cameras,
                      const std::vector<char>& registered, const std::vector<double>& scales,
                      const GrowthOptions& options, bool drop_outliers, Vec4* X,
                      double* conditioning, double* max_error_px,
                      const Vec4* previous = nullptr);

// Levenberg–Marquardt on Σ |w_i (π(M_i X) − x_i)|² over X (unit norm kept),
// or over M for fixed points; a few iterations, only improvements kept.
void RefinePoint(const std::vector<const Mat34*>& cameras, const std::vector<Vec2>& image_points,
                 const std::vector<double>& weights, Vec4* X);
void RefineCamera(const std::vector<Vec4>& points, const std::vector<Vec2>& image_points,
                  double weight, Mat34* M);

struct FinalPassReport {
  int resection_outliers = 0;              // points left out of robust re-resections
  std::vector<FrameIndex> kept_cameras;    // re-resection failed: the camera was kept
  std::vector<TrackIndex> failed_tracks;   // could not be triangulated
};

// Re-resects every registered frame from every placed point it sees, then
// re-triangulates every track from all its registered views (no checks but
// degeneracy; outlier views dropped as the options say). Tracks that cannot
// be triangulated keep their point when keep_failed, else become NaN columns.
FinalPassReport ResectAndTriangulateAll(const Tracks& normalized,
                                        const HartleyNormalization& normalization,
                                        const GrowthOptions& options, Cameras* cameras,
                                        Points4* points, bool keep_failed = false);

// Triangulates every track from its registered views without checks; NaN
// columns (listed in *failed) for tracks with < 2 views or degenerate ones.
void TriangulateAll(const Tracks& normalized, const Cameras& cameras, Points4* points,
                    std::vector<TrackIndex>* failed);

// Cameras with a non-finite entry are unregistered.
std::vector<char> RegisteredFrames(const Cameras& cameras);

// The record of a closed-form result: errors in pixels against the original
// tracks (infinite when some track has no point: never over a subset); cost is
// Σ ||r||² in pixels².
IterationRecord MakeRecord(const Tracks& tracks, const Cameras& cameras, const Points4& points,
                           double time_s);

// Up to max_listed indices then "…": "3, 7, 12".
std::string ListIndices(const std::vector<std::int32_t>& indices, int max_listed = 10);

}  // namespace psfm::initialization_internal
