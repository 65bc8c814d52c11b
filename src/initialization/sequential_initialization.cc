#include "psfm/initialization/sequential_initialization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "initialization_internal.h"
#include "psfm/core/check.h"
#include "psfm/core/parallel.h"
#include "psfm/core/stopwatch.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/triangulation.h"

namespace psfm {

namespace ii = initialization_internal;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Registration uses the shared tracks seen at least kWellSeen times on both
// sides of the seam, unless fewer than kMinWellSeen are.
constexpr int kWellSeen = 4;
constexpr int kMinWellSeen = 30;
// Below this many frames the incremental initialization's sweeps cost little
// (the shared real sets, up to 55 frames, keep their route).
constexpr int kMinVideoFrames = 100;


// A reconstruction of the frames [begin, end): one camera a frame (pixels)
// and one point per track seen at least twice in them (`tracks`, global
// indices, ascending; a NaN column when not placed).
struct Block {
  FrameIndex begin = 0, end = 0;
  Cameras cameras;
  std::vector<TrackIndex> tracks;
  Points4 points;
  // Σ ||r||² (px²) over the views of the placed tracks, and their count
  // (leaves only: they choose between two attempts).
  double squared_error = 0.0;
  std::int64_t views = 0;
  double MeanSquaredError() const { return views > 0 ? squared_error / static_cast<double>(views) : 0.0; }
};

// Block::squared_error and views for `sub`, the block's tracks.
void MeasureBlock(const Tracks& sub, Block* block) {
  block->squared_error = 0.0;
  block->views = 0;
  for (const Observation& o : sub.observations()) {
    const Vec4 X = block->points.col(o.track);
    if (!X.allFinite()) continue;
    const Vec3 x = block->cameras[static_cast<std::size_t>(o.frame)] * X;
    const double u = x.x() / x.z() - o.x, v = x.y() / x.z() - o.y;
    const double e = u * u + v * v;
    if (!std::isfinite(e)) continue;
    block->squared_error += e;
    ++block->views;
  }
}

// The tracks restricted to frames [begin, end): frames renumbered from 0,
// only the tracks seen there at least twice, renumbered in ascending order
// (*global gets their indices in `tracks`). O(observations there · log).
Tracks SubSequence(const Tracks& tracks, FrameIndex begin, FrameIndex end,
                   std::vector<TrackIndex>* global) {
  const Span<Observation> all = tracks.observations();
  const std::int64_t first = tracks.frame_observations(begin).data() - all.data();
  const std::int64_t last = end < tracks.num_frames()
                                ? tracks.frame_observations(end).data() - all.data()
                                : tracks.num_observations();
  std::vector<TrackIndex> seen;
  seen.reserve(static_cast<std::size_t>(last - first));
  for (std::int64_t k = first; k < last; ++k) seen.push_back(all[k].track);
  std::sort(seen.begin(), seen.end());
  global->clear();
  for (std::size_t i = 0; i < seen.size();) {
    std::size_t j = i;
    while (j < seen.size() && seen[j] == seen[i]) ++j;
    if (j - i >= 2) global->push_back(seen[i]);
    i = j;
  }
  std::vector<Observation> observations;
  observations.reserve(static_cast<std::size_t>(last - first));
  for (std::int64_t k = first; k < last; ++k) {
    const auto it = std::lower_bound(global->begin(), global->end(), all[k].track);
    if (it == global->end() || *it != all[k].track) continue;
    Observation o = all[k];
    o.frame -= begin;
    o.track = static_cast<TrackIndex>(it - global->begin());
    observations.push_back(o);
  }
  Tracks sub(end - begin, static_cast<int>(global->size()), std::move(observations));
  std::vector<FrameInfo> infos(tracks.frame_infos().begin() + begin,
                               tracks.frame_infos().begin() + end);
  sub.set_frame_infos(std::move(infos));
  return sub;
}

BundleAdjustmentOptions BlockAdjustment(int iterations, int segment_frames, int point_iterations) {
  BundleAdjustmentOptions b;
  b.coarse_segment_frames = segment_frames;
  b.embedded_point_iterations = point_iterations;
  b.max_iterations = iterations;
  b.record_normalized_cost = false;
  b.linear_solver = BundleLinearSolver::kIterativeSchur;
  // A block is a step on the way: a relative decrease of 1e-6 is converged
  // enough, the final adjustment polishes.
  b.function_tolerance = 1e-6;
  return b;
}

// Σ ||r||² over the views of `sub`'s track t in frames of `cameras`, and the
// count; infinite when a projection is not finite.
double TrackSquaredError(const Tracks& sub, TrackIndex t, const Cameras& cameras, const Vec4& X) {
  double sum = 0.0;
  for (std::int32_t k : sub.track_observations(t)) {
    const Observation& o = sub.observation(k);
    const Vec3 x = cameras[o.frame] * X;
    const double u = x.x() / x.z() - o.x, v = x.y() / x.z() - o.y;
    const double e = u * u + v * v;
    if (!std::isfinite(e)) return std::numeric_limits<double>::infinity();
    sum += e;
  }
  return sum;
}

// Linear triangulation of `sub`'s track t from its views, in each frame's
// Hartley-conditioned coordinates (rows scaled to unit norm): false when
// degenerate.
bool TriangulateTrackLinear(const Tracks& sub, const HartleyNormalization& normalization,
                            const Cameras& normalized_cameras, TrackIndex t, Vec4* X) {
  std::vector<const Mat34*> views;
  std::vector<Vec2> image;
  for (std::int32_t k : sub.track_observations(t)) {
    const Observation& o = sub.observation(k);
    views.push_back(&normalized_cameras[o.frame]);
    image.push_back(normalization.NormalizePoint(o.frame, Vec2(o.x, o.y)));
  }
  double conditioning = 0.0;
  return TriangulateLinear(views, image, X, &conditioning);
}

// What a step of the sequence's tree made: a block, adjusted in ba_s seconds.
struct BlockResult {
  bool ok = false;
  std::string message;
  Block block;
  double ba_s = 0.0;
  int ba_iterations = 0;
};

struct SegmentResult : BlockResult {
  double init_s = 0.0;
  bool retried = false;  // reconstructed again with SequentialInitializationOptions::segment_retry
  std::vector<Warning> warnings;
};

SegmentResult ReconstructSegment(const SequentialInitializationOptions& options,
                                 const Tracks& tracks, FrameIndex begin, FrameIndex end) {
  SegmentResult r;
  r.block.begin = begin;
  r.block.end = end;
  const Tracks sub = SubSequence(tracks, begin, end, &r.block.tracks);
  // One attempt: an initialization, then bundle adjustment.
  enum class Attempt { kFailed, kUnconverged, kConverged };
  auto attempt = [&](const IncrementalInitializationOptions& init, Block* block,
                     std::vector<Warning>* warnings, std::string* message) {
    auto t0 = SteadyNow();
    const IncrementalInitializationSummary s =
        RunIncrementalInitialization(init, sub, &block->cameras, &block->points);
    r.init_s += SecondsSince(t0);
    if (!s.IsSolutionUsable()) {
      *message = s.message;
      return Attempt::kFailed;
    }
    t0 = SteadyNow();
    const BundleAdjustmentSummary b = RunBundleAdjustment(
        BlockAdjustment(options.segment_iterations, 0, options.point_iterations), sub,
        &block->cameras, &block->points);
    r.ba_s += SecondsSince(t0);
    r.ba_iterations += b.iterations;
    for (const Warning& w : s.warnings) {
      if (w.code == "low_parallax") warnings->push_back(w);
    }
    return b.termination == Termination::kConverged ? Attempt::kConverged : Attempt::kUnconverged;
  };
  const Attempt first = attempt(options.segment, &r.block, &r.warnings, &r.message);
  r.ok = first != Attempt::kFailed;
  if (first == Attempt::kConverged) return r;
  // Not converged, or failed: the cheap start was poor (its frames added by
  // resection alone, each from points the frames before placed). The full
  // incremental initialization, sweeps and refinement included, costs 5 to 8
  // times as much; it is kept when it fits better.
  r.retried = true;
  Block retry = r.block;
  std::vector<Warning> warnings;
  std::string message;
  const Attempt second = attempt(options.segment_retry, &retry, &warnings, &message);
  if (first != Attempt::kFailed) MeasureBlock(sub, &r.block);
  if (second != Attempt::kFailed) MeasureBlock(sub, &retry);
  if (second != Attempt::kFailed &&
      (first == Attempt::kFailed || retry.MeanSquaredError() < r.block.MeanSquaredError())) {
    r.block = std::move(retry);
    r.warnings = std::move(warnings);
    r.ok = true;
  }
  if (!r.ok) r.message += "; the full incremental initialization: " + message;
  return r;
}

// G (4 × 4) bringing `later`'s projective frame into `earlier`'s: the points
// of the tracks both place, G X_later, project onto earlier's images of them,
// x ~ P_earlier G X_later: two equations per observation, linear in G's 16
// entries (each row scaled to unit norm), image points and cameras in the
// frames' Hartley-conditioned coordinates and the points conditioned in P³.
// *shared gets the number of tracks used.
Result<Mat4> RegisterBlocks(const Tracks& tracks, const HartleyNormalization& normalization,
                            const Block& earlier, const Block& later, int* shared) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs, weak;  // (column in earlier, in later)
  for (std::size_t i = 0, j = 0; i < earlier.tracks.size() && j < later.tracks.size();) {
    if (earlier.tracks[i] < later.tracks[j]) {
      ++i;
    } else if (later.tracks[j] < earlier.tracks[i]) {
      ++j;
    } else {
      if (earlier.points.col(static_cast<Eigen::Index>(i)).allFinite() &&
          later.points.col(static_cast<Eigen::Index>(j)).allFinite()) {
        // Views on either side of the seam: a point the later block sees
        // twice only, from a short baseline, is placed poorly in depth and
        // would bend G; such tracks are used only when too few others remain.
        int in_earlier = 0, in_later = 0;
        for (std::int32_t k : tracks.track_observations(earlier.tracks[i])) {
          const FrameIndex f = tracks.observation(k).frame;
          in_earlier += f >= earlier.begin && f < earlier.end;
          in_later += f >= later.begin && f < later.end;
        }
        (std::min(in_earlier, in_later) >= kWellSeen ? pairs : weak).emplace_back(i, j);
      }
      ++i;
      ++j;
    }
  }
  if (static_cast<int>(pairs.size()) < kMinWellSeen) pairs.insert(pairs.end(), weak.begin(), weak.end());
  *shared = static_cast<int>(pairs.size());
  if (pairs.size() < 5) return Status::Failed("too few shared tracks");
  std::vector<Vec4> from;
  from.reserve(pairs.size());
  for (const auto& [i, j] : pairs) from.push_back(later.points.col(static_cast<Eigen::Index>(j)));
  double spread = 0.0;
  const Mat4 T = ProjectiveConditioning3D(from, &spread);
  if (!(spread > 1e-9)) return Status::Failed("the shared points are (nearly) coplanar");
  Cameras normalized(earlier.cameras.size());
  for (std::size_t f = 0; f < earlier.cameras.size(); ++f) {
    normalized[f] = normalization.NormalizeCamera(earlier.begin + static_cast<FrameIndex>(f),
                                                  earlier.cameras[f]);
    normalized[f] /= normalized[f].norm();
  }
  Eigen::Matrix<double, 16, 16> normal = Eigen::Matrix<double, 16, 16>::Zero();
  Eigen::Matrix<double, 16, 1> row;
  for (std::size_t n = 0; n < pairs.size(); ++n) {
    Vec4 X = T * (from[n] / from[n].norm());
    X /= X.norm();
    const TrackIndex t = earlier.tracks[pairs[n].first];
    for (std::int32_t k : tracks.track_observations(t)) {
      const Observation& o = tracks.observation(k);
      if (o.frame < earlier.begin || o.frame >= earlier.end) continue;
      const Mat34& P = normalized[static_cast<std::size_t>(o.frame - earlier.begin)];
      const Vec2 x = normalization.NormalizePoint(o.frame, Vec2(o.x, o.y));
      for (int c = 0; c < 2; ++c) {
        const Vec4 a = (x[c] * P.row(2) - P.row(c)).transpose();
        // aᵀ G X = Σ_rc a_r G_rc X_c: G column-major, entry (r, c) at 4 c + r.
        for (int cc = 0; cc < 4; ++cc) row.segment<4>(4 * cc) = a * X[cc];
        const double norm = row.norm();
        if (!(norm > 0.0) || !std::isfinite(norm)) continue;
        row /= norm;
        normal.selfadjointView<Eigen::Lower>().rankUpdate(row);
      }
    }
  }
  normal = normal.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 16, 16>> eigen(normal);
  if (eigen.info() != Eigen::Success) return Status::Failed("the registration system did not solve");
  const Eigen::Matrix<double, 16, 1> g = eigen.eigenvectors().col(0);
  // A second smallest eigenvalue near the smallest: G is not determined.
  if (!(eigen.eigenvalues()(1) > 1e-10 * eigen.eigenvalues()(15))) {
    return Status::Failed("the shared tracks do not determine the transform");
  }
  Mat4 Gc;
  for (int c = 0; c < 4; ++c) Gc.col(c) = g.segment<4>(4 * c);
  Mat4 G = Gc * T;
  G /= G.norm();
  if (!G.allFinite() || std::abs(G.determinant()) < 1e-14) {
    return Status::Failed("the transform is singular");
  }
  return G;
}

struct MergeResult : BlockResult {
  double merge_s = 0.0;
};

MergeResult MergeBlocks(const SequentialInitializationOptions& options, const Tracks& tracks,
                        const HartleyNormalization& normalization, const Block& a, const Block& b,
                        int iterations, int segment_frames) {
  MergeResult r;
  const auto t0 = SteadyNow();
  int shared = 0;
  const Result<Mat4> G = RegisterBlocks(tracks, normalization, a, b, &shared);
  auto frames = [&](const Block& x) {
    return std::to_string(tracks.frame_info(x.begin).label) + "-" +
           std::to_string(tracks.frame_info(x.end - 1).label);
  };
  if (shared < options.min_shared_tracks || !G.ok()) {
    std::ostringstream m;
    m << "frames " << frames(a) << " and " << frames(b) << " share " << shared
      << " placed tracks";
    if (shared < options.min_shared_tracks) {
      m << ", fewer than the " << options.min_shared_tracks
        << " a registration needs (SequentialInitializationOptions::min_shared_tracks): the "
           "sequence is (nearly) disconnected there; reconstruct the parts on their own";
    } else {
      m << ", but " << G.status().message();
    }
    r.message = m.str();
    return r;
  }
  const Mat4 G_inverse = G->inverse();
  Block& m = r.block;
  m.begin = a.begin;
  m.end = b.end;
  m.cameras = a.cameras;
  for (const Mat34& P : b.cameras) m.cameras.push_back(P * G_inverse);
  const Tracks sub = SubSequence(tracks, m.begin, m.end, &m.tracks);
  Cameras normalized(m.cameras.size());
  for (std::size_t f = 0; f < m.cameras.size(); ++f) {
    normalized[f] = normalization.NormalizeCamera(m.begin + static_cast<FrameIndex>(f), m.cameras[f]);
  }
  m.points.resize(4, static_cast<Eigen::Index>(m.tracks.size()));
  std::size_t ia = 0, ib = 0;
  for (std::size_t t = 0; t < m.tracks.size(); ++t) {
    const TrackIndex g = m.tracks[t];
    while (ia < a.tracks.size() && a.tracks[ia] < g) ++ia;
    while (ib < b.tracks.size() && b.tracks[ib] < g) ++ib;
    // The candidates: each block's point, and one triangulated from every
    // merged view; the one reprojecting best over the merged views wins.
    Vec4 candidates[3];
    int n = 0;
    if (ia < a.tracks.size() && a.tracks[ia] == g) {
      candidates[n] = a.points.col(static_cast<Eigen::Index>(ia));
      if (candidates[n].allFinite()) ++n;
    }
    if (ib < b.tracks.size() && b.tracks[ib] == g) {
      candidates[n] = *G * b.points.col(static_cast<Eigen::Index>(ib));
      if (candidates[n].allFinite()) ++n;
    }
    if (n < 2 && TriangulateTrackLinear(sub, normalization, normalized, static_cast<TrackIndex>(t),
                                        &candidates[n])) {
      ++n;
    }
    Vec4 best = Vec4::Constant(kNaN);
    double best_error = std::numeric_limits<double>::infinity();
    for (int k = 0; k < n; ++k) {
      const double e = TrackSquaredError(sub, static_cast<TrackIndex>(t), m.cameras, candidates[k]);
      if (e < best_error) {
        best_error = e;
        best = candidates[k] / candidates[k].norm();
      }
    }
    m.points.col(static_cast<Eigen::Index>(t)) = best;
  }
  r.merge_s = SecondsSince(t0);
  if (iterations > 0) {
    const auto t1 = SteadyNow();
    const BundleAdjustmentSummary s =
        RunBundleAdjustment(BlockAdjustment(iterations, segment_frames, options.point_iterations),
                            sub, &m.cameras, &m.points);
    r.ba_s = SecondsSince(t1);
    r.ba_iterations = s.iterations;
  }
  r.ok = true;
  return r;
}

int MedianTrackLength(const Tracks& tracks) {
  std::vector<int> lengths;
  lengths.reserve(static_cast<std::size_t>(tracks.num_tracks()));
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (tracks.track_length(t) >= 2) lengths.push_back(tracks.track_length(t));
  }
  if (lengths.empty()) return 0;
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  return lengths[lengths.size() / 2];
}

}  // namespace

SequentialInitializationOptions::SequentialInitializationOptions() {
  // Within a segment the pairs sharing the most tracks are neighbours, and a
  // segment is short: a few candidates suffice, and bundle adjustment follows
  // instead of sweeps.
  segment.max_pair_candidates = 4;
  segment.spread_pair_candidates = 4;
  segment.growth.sweep_interval = 0;
  segment.growth.geometric_refinement = false;
  segment.growth.retriangulate_seen = false;
}

bool SequentialInitializationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "SequentialInitializationOptions::");
  if (segment_frames != 0 && segment_frames < 3) return fail("segment_frames must be 0 or >= 3");
  if (min_segment_frames < 3) return fail("min_segment_frames must be >= 3");
  if (max_segment_frames < min_segment_frames) {
    return fail("max_segment_frames must be >= min_segment_frames");
  }
  if (max_enlarged_segment_frames < max_segment_frames) {
    return fail("max_enlarged_segment_frames must be >= max_segment_frames");
  }
  if (segment_iterations < 0 || merge_iterations < 0 || final_iterations < 0 ||
      point_iterations < 0) {
    return fail("segment_iterations, merge_iterations, final_iterations and point_iterations "
                "must be >= 0");
  }
  if (min_shared_tracks < 5) return fail("min_shared_tracks must be >= 5 (15 degrees of freedom)");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  return segment.Check(why) && segment_retry.Check(why);
}

int SequentialSegmentFrames(const SequentialInitializationOptions& options, const Tracks& tracks) {
  int L = options.segment_frames;
  if (L == 0) {
    L = std::clamp(MedianTrackLength(tracks), options.min_segment_frames, options.max_segment_frames);
  }
  return std::min(L, tracks.num_frames());
}

bool LooksLikeVideoSequence(const Tracks& tracks, std::string* why) {
  const int F = tracks.num_frames();
  std::vector<int> spans;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    if (obs.size() < 2) continue;
    spans.push_back(tracks.observation(obs[obs.size() - 1]).frame -
                    tracks.observation(obs[0]).frame + 1);
  }
  int median = F;
  if (!spans.empty()) {
    std::nth_element(spans.begin(), spans.begin() + spans.size() / 2, spans.end());
    median = spans[spans.size() / 2];
  }
  const SequentialInitializationOptions defaults;
  const int segment = std::clamp(MedianTrackLength(tracks), defaults.min_segment_frames,
                                 defaults.max_segment_frames);
  const bool yes = F >= std::max(kMinVideoFrames, 4 * segment) && 4 * median <= F;
  if (why) {
    std::ostringstream out;
    out << F << " frames, tracks spanning a median of " << median << " frames";
    *why = out.str();
  }
  return yes;
}

std::string SequentialInitializationSummary::BriefReport() const {
  std::ostringstream out;
  out << "sequential initialization: " << ToString(termination) << ", " << segments
      << " segments of " << segment_frames << " frames, " << merges << " merges in " << levels
      << " levels";
  out << ResultTail();
  return out.str();
}

SequentialInitializationSummary RunSequentialInitialization(
    const SequentialInitializationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  SequentialInitializationSummary summary;
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  const std::string method = "sequential initialization";
  auto fail = [&](const std::string& message) {
    summary.message = method + ": " + message;
    summary.time_s = SecondsSince(start);
    cameras->clear();
    points->resize(4, 0);
    return summary;
  };
  std::vector<FrameIndex> weak;
  if (!ii::StartInitialization(tracks, 16, method, start, cameras, points, &weak, &summary)) {
    return summary;
  }
  const int L = SequentialSegmentFrames(options, tracks);
  summary.segment_frames = L;

  // --- leaves: consecutive segments of L frames (the last one takes the
  // remainder when it is shorter than half a segment).
  std::vector<std::pair<FrameIndex, FrameIndex>> ranges;
  for (FrameIndex b = 0; b < F;) {
    FrameIndex e = std::min(F, b + L);
    if (F - e < L / 2) e = F;
    ranges.emplace_back(b, e);
    b = e;
  }
  const int S = static_cast<int>(ranges.size());
  std::vector<SegmentResult> leaves(static_cast<std::size_t>(S));
  ThreadPool pool(options.num_threads);
  pool.ParallelFor(S, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t s = begin; s < end; ++s) {
      leaves[s] = ReconstructSegment(options, tracks, ranges[s].first, ranges[s].second);
    }
  });
  // A leaf that failed takes in the next one (sequentially: rare, and its
  // neighbours decide what it can take).
  std::vector<Block> blocks;
  std::vector<int> low_parallax;  // blocks whose leaf warned low_parallax
  const int max_frames = std::max(options.max_enlarged_segment_frames, 2 * L);
  auto account = [&](const SegmentResult& leaf) {
    summary.segment_init_s += leaf.init_s;
    summary.segment_ba_s += leaf.ba_s;
    summary.ba_iterations += leaf.ba_iterations;
    summary.retried_segments += leaf.retried;
  };
  for (int s = 0; s < S; ++s) {
    SegmentResult& leaf = leaves[s];
    account(leaf);
    while (!leaf.ok && s + 1 < S && ranges[s + 1].second - leaf.block.begin <= max_frames) {
      ++s;
      ++summary.enlarged_segments;
      leaf = ReconstructSegment(options, tracks, leaf.block.begin, ranges[s].second);
      account(leaf);
    }
    if (!leaf.ok && !blocks.empty() && leaf.block.end - blocks.back().begin <= max_frames) {
      // The last segment: reconstruct it with the block before it.
      ++summary.enlarged_segments;
      const FrameIndex b = blocks.back().begin;
      blocks.pop_back();
      leaf = ReconstructSegment(options, tracks, b, leaf.block.end);
      account(leaf);
    }
    if (!leaf.ok) {
      return fail("frames " + std::to_string(tracks.frame_info(leaf.block.begin).label) + "-" +
                  std::to_string(tracks.frame_info(leaf.block.end - 1).label) +
                  " could not be reconstructed on their own: " + leaf.message);
    }
    if (!leaf.warnings.empty()) low_parallax.push_back(static_cast<int>(blocks.size()));
    blocks.push_back(std::move(leaf.block));
  }
  if (!low_parallax.empty()) {
    std::ostringstream m;
    m << low_parallax.size() << " of " << blocks.size() << " segments (frames ";
    for (std::size_t k = 0; k < low_parallax.size() && k < 5; ++k) {
      const Block& b = blocks[static_cast<std::size_t>(low_parallax[k])];
      m << (k ? ", " : "") << tracks.frame_info(b.begin).label << "-"
        << tracks.frame_info(b.end - 1).label;
    }
    if (low_parallax.size() > 5) m << ", …";
    m << ") have no pair of frames whose shared tracks a homography does not explain: the "
         "baseline across a segment is small against the noise, so depths are weakly "
         "determined there; longer segments (--segment-frames, "
         "SequentialInitializationOptions::segment_frames) give them more parallax";
    summary.warnings.push_back({"small_baseline", m.str()});
  }
  summary.segments = static_cast<int>(blocks.size());
  if (summary.enlarged_segments > 0) {
    summary.warnings.push_back(
        {"enlarged_segments", std::to_string(summary.enlarged_segments) +
                                  " segments could not be reconstructed on their own and were "
                                  "joined to the next (too little parallax or too few tracks)"});
  }

  // --- merges, level by level
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  while (blocks.size() > 1) {
    ++summary.levels;
    const std::size_t pairs = blocks.size() / 2;
    const bool last_level = blocks.size() == 2;
    const int iterations = last_level ? options.final_iterations : options.merge_iterations;
    std::vector<MergeResult> merged(pairs);
    pool.ParallelFor(static_cast<std::int64_t>(pairs), [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t k = begin; k < end; ++k) {
        merged[k] = MergeBlocks(options, tracks, normalization, blocks[2 * k], blocks[2 * k + 1],
                                iterations, L);
      }
    });
    std::vector<Block> next;
    for (std::size_t k = 0; k < pairs; ++k) {
      if (!merged[k].ok) return fail(merged[k].message);
      summary.merge_s += merged[k].merge_s;
      summary.merge_ba_s += merged[k].ba_s;
      summary.ba_iterations += merged[k].ba_iterations;
      ++summary.merges;
      next.push_back(std::move(merged[k].block));
    }
    if (blocks.size() % 2 == 1) next.push_back(std::move(blocks.back()));
    blocks = std::move(next);
  }

  const Block& all = blocks.front();
  cameras->assign(all.cameras.begin(), all.cameras.end());
  *points = Points4::Constant(4, N, kNaN);
  for (std::size_t t = 0; t < all.tracks.size(); ++t) {
    points->col(all.tracks[t]) = all.points.col(static_cast<Eigen::Index>(t));
  }
  std::vector<TrackIndex> failed;
  for (TrackIndex t = 0; t < N; ++t) {
    if (tracks.track_length(t) >= 2 && !points->col(t).allFinite()) failed.push_back(t);
  }
  summary.failed_tracks = static_cast<int>(failed.size());
  if (!ii::FinishInitialization(tracks, failed, method, start, *cameras, *points, &summary)) {
    cameras->clear();
    points->resize(4, 0);
  }
  return summary;
}

}  // namespace psfm
