// Private helpers shared by the missing-data initializers (block-wise,
// incremental, sequential): input checks and their diagnostics,
// deterministic sampling, records. The resection–intersection growth is in
// growth.h. Everything here works on Hartley-normalized tracks; thresholds
// are given in pixels and converted per frame with the normalization's scale.
#pragma once

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/stopwatch.h"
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

// The start the initializations share: the outputs emptied and the input
// checked (CheckInitializationInput, its weak frames into *weak_frames);
// false, with the summary's message and time, when it is refused.
bool StartInitialization(const Tracks& tracks, int min_tracks, const std::string& method,
                         SteadyTime start, Cameras* cameras, Points4* points,
                         std::vector<FrameIndex>* weak_frames, SolverSummary* summary);

// The end they share once cameras and points are in pixels: false, with the
// message and time, when the failed tracks leave no start (CheckPlacedTracks);
// else a failed_tracks warning for the others, kClosedForm, the time and the
// one record.
bool FinishInitialization(const Tracks& tracks, const std::vector<TrackIndex>& failed,
                          const std::string& method, SteadyTime start, const Cameras& cameras,
                          const Points4& points, SolverSummary* summary);

// Per-frame scale of the normalization (normalized = scale · pixels + shift):
// an error e in normalized coordinates is e / scale pixels.
std::vector<double> PixelScales(const HartleyNormalization& normalization);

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
