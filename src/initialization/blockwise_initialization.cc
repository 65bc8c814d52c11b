#include "psfm/initialization/blockwise_initialization.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "growth.h"
#include "initialization_internal.h"
#include "psfm/core/check.h"
#include "psfm/core/row_major.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/projective_alignment.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/linalg/low_rank.h"
#include "psfm/linalg/svd.h"

namespace psfm {

namespace ii = initialization_internal;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxExhaustiveFrames = 20;
// σ5/σ4 above this in some block gets an `affine_model` warning.
constexpr double kAffineModelWarning = 0.3;

struct Rectangle {
  std::vector<FrameIndex> frames;
  std::vector<TrackIndex> tracks;
  std::int64_t area() const {
    return static_cast<std::int64_t>(frames.size()) * static_cast<std::int64_t>(tracks.size());
  }
};

int PopCount(std::uint32_t v) {
  int c = 0;
  for (; v; v &= v - 1) ++c;
  return c;
}

// The largest complete rectangle over every subset of the block's frames
// (k <= kMaxExhaustiveFrames of them): with g(S) the number of tracks seen in
// every frame of S (a superset sum over the 2^k subsets, O(k 2^k)), the
// largest |S| g(S); ties go to more frames, then to the first subset.
Rectangle ExhaustiveRectangle(const Tracks& tracks, const std::vector<TrackIndex>& block,
                              const BlockwiseInitializationOptions& options) {
  std::vector<FrameIndex> frames;
  for (TrackIndex t : block) {
    for (std::int32_t k : tracks.track_observations(t)) frames.push_back(tracks.observation(k).frame);
  }
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  const int k = static_cast<int>(frames.size());
  Rectangle best;
  if (k < options.min_frames_per_block) return best;
  PSFM_CHECK(k <= kMaxExhaustiveFrames);
  std::vector<int> bit(tracks.num_frames(), -1);
  for (int i = 0; i < k; ++i) bit[frames[i]] = i;
  std::vector<std::uint32_t> masks(block.size(), 0);
  std::vector<int> g(std::size_t{1} << k, 0);
  for (std::size_t i = 0; i < block.size(); ++i) {
    for (std::int32_t o : tracks.track_observations(block[i])) {
      masks[i] |= std::uint32_t{1} << bit[tracks.observation(o).frame];
    }
    ++g[masks[i]];
  }
  for (int b = 0; b < k; ++b) {
    for (std::uint32_t S = 0; S < (std::uint32_t{1} << k); ++S) {
      if (!(S & (std::uint32_t{1} << b))) g[S] += g[S | (std::uint32_t{1} << b)];
    }
  }
  std::int64_t best_area = 0;
  int best_frames = 0;
  std::uint32_t best_set = 0;
  for (std::uint32_t S = 1; S < (std::uint32_t{1} << k); ++S) {
    const int frames_in = PopCount(S);
    if (frames_in < options.min_frames_per_block || g[S] < options.min_tracks_per_block) continue;
    const std::int64_t area = static_cast<std::int64_t>(frames_in) * g[S];
    if (area > best_area || (area == best_area && frames_in > best_frames)) {
      best_area = area;
      best_frames = frames_in;
      best_set = S;
    }
  }
  if (best_area == 0) return best;
  for (int i = 0; i < k; ++i) {
    if (best_set & (std::uint32_t{1} << i)) best.frames.push_back(frames[i]);
  }
  for (std::size_t i = 0; i < block.size(); ++i) {
    if ((masks[i] & best_set) == best_set) best.tracks.push_back(block[i]);
  }
  return best;
}

// The largest complete rectangle over contiguous ranges of frames [a, b]: a
// track counts for [a, b] when one of its runs of consecutive frames covers
// it. For each start a, the ends e of the runs covering a, sorted
// decreasingly, give the candidates b = e_k with k tracks: O(W R log R) for a
// block spanning W frames with R runs. The range is then extended by any frame
// outside it that sees every track of the rectangle.
Rectangle IntervalRectangle(const Tracks& tracks, const std::vector<TrackIndex>& block,
                            const BlockwiseInitializationOptions& options) {
  Rectangle best;
  std::vector<std::pair<FrameIndex, FrameIndex>> runs;
  FrameIndex lo = tracks.num_frames(), hi = -1;
  for (TrackIndex t : block) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    std::size_t i = 0;
    while (i < obs.size()) {
      std::size_t j = i;
      while (j + 1 < obs.size() &&
             tracks.observation(obs[j + 1]).frame == tracks.observation(obs[j]).frame + 1) {
        ++j;
      }
      runs.emplace_back(tracks.observation(obs[i]).frame, tracks.observation(obs[j]).frame);
      lo = std::min(lo, runs.back().first);
      hi = std::max(hi, runs.back().second);
      i = j + 1;
    }
  }
  if (hi - lo + 1 < options.min_frames_per_block) return best;
  std::int64_t best_area = 0;
  FrameIndex best_a = 0, best_b = -1;
  std::vector<FrameIndex> ends;
  for (FrameIndex a = lo; a <= hi; ++a) {
    ends.clear();
    for (const auto& [s, e] : runs) {
      if (s <= a && a <= e) ends.push_back(e);
    }
    std::sort(ends.begin(), ends.end(), std::greater<FrameIndex>());
    for (std::size_t k = 1; k <= ends.size(); ++k) {
      const FrameIndex b = ends[k - 1];
      const int frames = b - a + 1;
      if (frames < options.min_frames_per_block) break;  // b only falls with k
      if (static_cast<int>(k) < options.min_tracks_per_block) continue;
      const std::int64_t area = static_cast<std::int64_t>(frames) * static_cast<std::int64_t>(k);
      if (area > best_area || (area == best_area && b - a > best_b - best_a)) {
        best_area = area;
        best_a = a;
        best_b = b;
      }
    }
  }
  if (best_area == 0) return best;
  const FrameIndex a = best_a, b = best_b;
  for (TrackIndex t : block) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    int covered = 0;
    for (std::int32_t k : obs) {
      const FrameIndex f = tracks.observation(k).frame;
      covered += f >= a && f <= b ? 1 : 0;
    }
    if (covered == b - a + 1) best.tracks.push_back(t);
  }
  std::vector<int> seen(tracks.num_frames(), 0);
  for (TrackIndex t : best.tracks) {
    for (std::int32_t k : tracks.track_observations(t)) ++seen[tracks.observation(k).frame];
  }
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    if ((f >= a && f <= b) || seen[f] == static_cast<int>(best.tracks.size())) {
      best.frames.push_back(f);
    }
  }
  return best;
}

// A block's own reconstruction: cameras of its rectangle's frames (in the
// normalized coordinates of the whole frame) and points, the rectangle's
// tracks first.
struct BlockModel {
  Cameras cameras;
  std::vector<TrackIndex> tracks;
  AlignedVector<Vec4> points;
  int rectangle_points = 0;
};

// Rank-4 Tomasi–Kanade on a complete rectangle of the normalized tracks, each
// frame re-conditioned on the rectangle's own points; the cameras come back in
// the normalized coordinates of the whole frame.
void FactorizeRectangle(const Tracks& normalized, const Rectangle& rectangle, BlockModel* model,
                        double* singular_value_ratio) {
  const int k = static_cast<int>(rectangle.frames.size());
  const int n = static_cast<int>(rectangle.tracks.size());
  MatX W(3 * k, n);
  std::vector<Mat3> inverse(k);
  std::vector<Vec2> image(n);
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < n; ++j) {
      const Observation* o = normalized.Find(rectangle.frames[i], rectangle.tracks[j]);
      PSFM_CHECK(o != nullptr);
      image[j] = Vec2(o->x, o->y);
    }
    const Mat3 T = HartleyTransform2D(image);
    for (int j = 0; j < n; ++j) {
      W.block<3, 1>(3 * i, j) = T * image[j].homogeneous();
    }
    inverse[i] = Mat3::Identity();
    inverse[i](0, 0) = inverse[i](1, 1) = 1.0 / T(0, 0);
    inverse[i].block<2, 1>(0, 2) = -T.block<2, 1>(0, 2) / T(0, 0);
  }
  VecX sigma;
  const TruncatedSvd svd = BestRankApproximation(W, 4, &sigma);
  const MatX left = svd.Left(), right = svd.Right();
  model->cameras.resize(k);
  for (int i = 0; i < k; ++i) {
    model->cameras[i] = NormalizedCamera(inverse[i] * left.block<3, 4>(3 * i, 0));
  }
  model->tracks = rectangle.tracks;
  model->points.resize(n);
  for (int j = 0; j < n; ++j) model->points[j] = right.col(j).normalized();
  model->rectangle_points = n;
  *singular_value_ratio = sigma.size() > 4 && sigma(3) > 0.0 ? sigma(4) / sigma(3) : kNaN;
}

// Replaces the block's affine reconstruction by `iterations` of the
// convergent projective factorization (Mahamud Table III) on the rectangle,
// started from unit depths; kept only when its reprojection error is lower.
void RefineRectangle(const Tracks& normalized, const Rectangle& rectangle, int iterations,
                     BlockModel* model) {
  const int k = static_cast<int>(rectangle.frames.size());
  const int n = static_cast<int>(rectangle.tracks.size());
  std::vector<Observation> obs;
  obs.reserve(static_cast<std::size_t>(k) * n);
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < n; ++j) {
      const Observation* o = normalized.Find(rectangle.frames[i], rectangle.tracks[j]);
      obs.push_back({o->x, o->y, i, j});
    }
  }
  const Tracks sub(k, n, std::move(obs));
  ProjectiveFactorizationOptions options;
  options.max_iterations = iterations;
  options.record_reprojection_errors = false;
  Cameras cameras;
  Points4 points;
  const ProjectiveFactorizationSummary s =
      RunConvergentFactorization(options, sub, &cameras, &points);
  if (!s.IsSolutionUsable() || !points.allFinite()) return;
  for (const Mat34& M : cameras) {
    if (!M.allFinite()) return;
  }
  Points4 before(4, n);
  for (int j = 0; j < n; ++j) before.col(j) = model->points[j];
  const ErrorStats old_stats = ReprojectionStats(sub, model->cameras, before);
  const ErrorStats new_stats = ReprojectionStats(sub, cameras, points);
  if (!(new_stats.valid() && (!old_stats.valid() || new_stats.rms_px < old_stats.rms_px))) return;
  for (int i = 0; i < k; ++i) model->cameras[i] = NormalizedCamera(cameras[i]);
  for (int j = 0; j < n; ++j) model->points[j] = points.col(j).normalized();
}

// The registration G of a block by the reprojection of the placed points in
// its cameras: x_ij ~ M_i G X_j for the block's cameras M_i and the global
// points X_j it shares, linear in G (the rows x M_i3 - M_i1, y M_i3 - M_i2
// scaled to unit norm, the points conditioned in P^3): a resection of the
// block's cameras as one rigid set. The block's points then map by G^{-1}.
Result<Mat4> RegisterByReprojection(const Tracks& normalized, const std::vector<FrameIndex>& frames,
                                    const Cameras& block_cameras,
                                    const std::vector<TrackIndex>& common,
                                    const Points4& global_points) {
  std::vector<Vec4> X;
  for (TrackIndex t : common) X.push_back(global_points.col(t));
  double spread = 0.0;
  const Mat4 T = ProjectiveConditioning3D(X, &spread);
  if (spread < 1e-9) return Status::Failed("the common points are coplanar");
  std::vector<Eigen::Matrix<double, 1, 16>> rows;
  for (std::size_t c = 0; c < common.size(); ++c) {
    const Vec4 P = (T * X[c]).normalized();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const Observation* o = normalized.Find(frames[i], common[c]);
      if (!o) continue;
      const Mat34& M = block_cameras[i];
      const Eigen::RowVector4d a[2] = {o->x * M.row(2) - M.row(0), o->y * M.row(2) - M.row(1)};
      for (int k = 0; k < 2; ++k) {
        const double norm = a[k].norm();
        if (!(norm > 0.0)) continue;
        Eigen::Matrix<double, 1, 16> row;
        for (int r = 0; r < 4; ++r) row.segment<4>(4 * r) = (a[k](r) / norm) * P.transpose();
        rows.push_back(row);
      }
    }
  }
  if (rows.size() < 15) return Status::Failed("too few observations of the common points");
  Eigen::Matrix<double, Eigen::Dynamic, 16> A(static_cast<Eigen::Index>(rows.size()), 16);
  for (std::size_t r = 0; r < rows.size(); ++r) A.row(static_cast<Eigen::Index>(r)) = rows[r];
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (!(sigma(14) > 1e-9 * sigma(0))) {
    return Status::Failed("the common points do not determine the registration");
  }
  const Eigen::Matrix<double, 16, 1> g = svd.V.col(15);
  Mat4 G = FromRowMajor<4, 4>(g);
  G = G * T;
  G /= G.norm();
  if (!G.allFinite()) return Status::Failed("non-finite registration");
  return G;
}

// Adds to the block's points every other track seen in >= 2 of its frames,
// triangulated in its cameras: points for registration beyond the rectangle
// (whose tracks need not include the ones the next block's rectangle keeps).
void ExtendBlock(const Tracks& normalized, const Rectangle& rectangle, BlockModel* model) {
  const int N = normalized.num_tracks();
  std::vector<int> position(normalized.num_frames(), -1);
  for (std::size_t i = 0; i < rectangle.frames.size(); ++i) {
    position[rectangle.frames[i]] = static_cast<int>(i);
  }
  std::vector<char> in_rectangle(N, 0);
  for (TrackIndex t : rectangle.tracks) in_rectangle[t] = 1;
  std::vector<int> count(N, 0);
  std::vector<TrackIndex> candidates;
  for (FrameIndex f : rectangle.frames) {
    for (const Observation& o : normalized.frame_observations(f)) {
      if (in_rectangle[o.track]) continue;
      if (count[o.track]++ == 1) candidates.push_back(o.track);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<const Mat34*> views;
  std::vector<Vec2> image_points;
  for (TrackIndex t : candidates) {
    views.clear();
    image_points.clear();
    for (std::int32_t k : normalized.track_observations(t)) {
      const Observation& o = normalized.observation(k);
      if (position[o.frame] < 0) continue;
      views.push_back(&model->cameras[position[o.frame]]);
      image_points.emplace_back(o.x, o.y);
    }
    Vec4 X;
    if (TriangulateLinear(views, image_points, &X, nullptr)) {
      model->tracks.push_back(t);
      model->points.push_back(X);
    }
  }
}

// Step 1: the tracks seen at least twice, early and short-lived first.
std::vector<TrackIndex> SortTracksBySpan(const Tracks& tracks) {
  std::vector<TrackIndex> sorted;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (tracks.track_length(t) >= 2) sorted.push_back(t);
  }
  auto first_frame = [&](TrackIndex t) {
    return tracks.observation(tracks.track_observations(t).front()).frame;
  };
  auto last_frame = [&](TrackIndex t) {
    return tracks.observation(tracks.track_observations(t).back()).frame;
  };
  std::stable_sort(sorted.begin(), sorted.end(), [&](TrackIndex x, TrackIndex y) {
    const FrameIndex fx = first_frame(x), fy = first_frame(y);
    if (fx != fy) return fx < fy;
    return last_frame(x) < last_frame(y);
  });
  return sorted;
}

// Steps 2–4: blocks of options.block_size sorted tracks overlapping by
// options.overlap, each reconstructed on its largest complete rectangle
// (rank-4 Tomasi–Kanade, optionally refined, extended to the block's other
// tracks). usable[b]: the block's model is finite.
void ReconstructBlocks(const BlockwiseInitializationOptions& options, const Tracks& tracks,
                       const Tracks& normalized, const std::vector<TrackIndex>& sorted,
                       BlockwiseInitializationSummary* summary, std::vector<BlockModel>* models,
                       std::vector<char>* usable) {
  const int M = static_cast<int>(sorted.size());
  std::vector<int> starts;
  if (M <= options.block_size) {
    starts.push_back(0);
  } else {
    const int stride = options.block_size - options.overlap;
    for (int s = 0; s + options.block_size < M; s += stride) starts.push_back(s);
    starts.push_back(M - options.block_size);
  }
  const int B = static_cast<int>(starts.size());
  summary->blocks.resize(B);
  models->assign(B, BlockModel());
  usable->assign(B, 0);
  const bool exhaustive = tracks.num_frames() <= options.max_exhaustive_frames;
  for (int b = 0; b < B; ++b) {
    BlockwiseBlock& block = summary->blocks[b];
    BlockModel& model = (*models)[b];
    block.first_sorted = starts[b];
    const int end = std::min(M, starts[b] + options.block_size);
    block.num_tracks = end - starts[b];
    const std::vector<TrackIndex> members(sorted.begin() + starts[b], sorted.begin() + end);
    // Step 3: the largest complete rectangle.
    Rectangle rectangle = exhaustive ? ExhaustiveRectangle(tracks, members, options)
                                     : IntervalRectangle(tracks, members, options);
    if (rectangle.tracks.empty()) {
      block.note = "no complete rectangle of " + std::to_string(options.min_frames_per_block) +
                   " frames x " + std::to_string(options.min_tracks_per_block) + " tracks";
      continue;
    }
    std::sort(rectangle.tracks.begin(), rectangle.tracks.end());
    block.rectangle_frames = rectangle.frames;
    block.rectangle_tracks = rectangle.tracks;
    // Step 4: rank-4 Tomasi–Kanade.
    FactorizeRectangle(normalized, rectangle, &model, &block.singular_value_ratio);
    char& ok = (*usable)[b];
    ok = 1;
    for (const Mat34& Mb : model.cameras) ok = ok && Mb.allFinite();
    for (const Vec4& X : model.points) ok = ok && X.allFinite();
    if (!ok) {
      block.note = "the factorization of its rectangle is not finite";
      continue;
    }
    if (options.block_projective_iterations > 0) {
      RefineRectangle(normalized, rectangle, options.block_projective_iterations, &model);
    }
    ExtendBlock(normalized, rectangle, &model);
  }
}

// Step 5: the blocks' models registered into one frame, from the largest
// rectangle outwards, each next block the one sharing the most placed tracks.
class BlockRegistrar {
 public:
  BlockRegistrar(const BlockwiseInitializationOptions& options, const Tracks& normalized,
                 const std::vector<double>& scales, const std::vector<BlockModel>& models,
                 std::vector<char>* usable, BlockwiseInitializationSummary* summary)
      : options_(options),
        normalized_(normalized),
        scales_(scales),
        models_(models),
        usable_(*usable),
        summary_(*summary),
        cameras_(normalized.num_frames(), Mat34::Constant(kNaN)),
        points_(Points4::Constant(4, normalized.num_tracks(), kNaN)) {}

  // False when no block is usable.
  bool PlaceReference() {
    int reference = -1;
    for (int b = 0; b < num_blocks(); ++b) {
      if (!usable_[b]) continue;
      if (reference < 0 || Area(b) > Area(reference)) reference = b;
    }
    if (reference < 0) return false;
    summary_.reference_block = reference;
    summary_.blocks[reference].registration_error_px = 0.0;
    Place(reference, Mat4::Identity(), Mat4::Identity());
    return true;
  }

  void RegisterTheOthers() {
    while (true) {
      int next = -1, next_shared = 0;
      for (int b = 0; b < num_blocks(); ++b) {
        if (!usable_[b] || summary_.blocks[b].registered) continue;
        const int shared = SharedTracks(b);
        if (shared > next_shared) {
          next = b;
          next_shared = shared;
        }
      }
      if (next < 0 || next_shared < options_.min_registration_tracks) break;
      Register(next);
    }
  }

  // The placed tracks among block b's.
  int SharedTracks(int b) const {
    int shared = 0;
    for (TrackIndex t : models_[b].tracks) shared += points_.col(t).allFinite() ? 1 : 0;
    return shared;
  }

  Cameras& cameras() { return cameras_; }
  Points4& points() { return points_; }

 private:
  int num_blocks() const { return static_cast<int>(models_.size()); }
  std::int64_t Area(int b) const {
    return static_cast<std::int64_t>(summary_.blocks[b].rectangle_frames.size()) *
           static_cast<std::int64_t>(summary_.blocks[b].rectangle_tracks.size());
  }

  // Block b's cameras and points into the global frame, where not yet placed.
  void Place(int b, const Mat4& H, const Mat4& H_inverse) {
    const BlockwiseBlock& block = summary_.blocks[b];
    const BlockModel& model = models_[b];
    for (std::size_t i = 0; i < block.rectangle_frames.size(); ++i) {
      Mat34& M = cameras_[block.rectangle_frames[i]];
      if (!M.allFinite()) M = NormalizedCamera(model.cameras[i] * H_inverse);
    }
    for (int j = 0; j < model.rectangle_points; ++j) {
      auto X = points_.col(model.tracks[j]);
      if (!X.allFinite()) X = (H * model.points[j]).normalized();
    }
    summary_.blocks[b].registered = true;
    ++summary_.registered_blocks;
  }

  // The median (over the common tracks, positions in the model's tracks) of
  // each track's mean reprojection error in the block's frames, with the
  // registered cameras; *track_error: each track's.
  double MedianError(int b, const std::vector<int>& common, const Mat4& H_inverse,
                     std::vector<double>* track_error) const {
    const BlockwiseBlock& block = summary_.blocks[b];
    const BlockModel& model = models_[b];
    track_error->assign(common.size(), 0.0);
    for (std::size_t c = 0; c < common.size(); ++c) {
      const TrackIndex t = model.tracks[common[c]];
      const Vec4 X = points_.col(t);
      double sum = 0.0;
      int views = 0;
      for (std::size_t i = 0; i < block.rectangle_frames.size(); ++i) {
        const FrameIndex f = block.rectangle_frames[i];
        const Observation* o = normalized_.Find(f, t);
        if (!o) continue;
        const Mat34 M = model.cameras[i] * H_inverse;
        const Vec2 r = Project(M, X) - Vec2(o->x, o->y);
        sum += r.allFinite() ? r.norm() / scales_[f] : std::numeric_limits<double>::infinity();
        ++views;
      }
      (*track_error)[c] = sum / static_cast<double>(std::max(views, 1));
    }
    std::vector<double> sorted_errors = *track_error;
    std::nth_element(sorted_errors.begin(), sorted_errors.begin() + sorted_errors.size() / 2,
                     sorted_errors.end());
    return sorted_errors[sorted_errors.size() / 2];
  }

  // H maps the block's frame to the global one (X_global ~ H X_block), so its
  // cameras become M H^-1; from the common tracks.
  Status Estimate(int b, const std::vector<int>& common, Mat4* H, Mat4* H_inverse) const {
    const BlockModel& model = models_[b];
    if (options_.registration == BlockRegistration::kReprojection) {
      std::vector<TrackIndex> common_tracks;
      for (int j : common) common_tracks.push_back(model.tracks[j]);
      const Result<Mat4> g = RegisterByReprojection(normalized_, summary_.blocks[b].rectangle_frames,
                                                    model.cameras, common_tracks, points_);
      if (!g.ok()) return g.status();
      const Eigen::FullPivLU<Mat4> lu(*g);
      if (!lu.isInvertible()) return Status::Failed("the registration is singular");
      *H_inverse = *g;
      *H = lu.inverse();
      return Status::Ok();
    }
    std::vector<Vec4> from, to;
    for (int j : common) {
      from.push_back(model.points[j]);
      to.push_back(points_.col(model.tracks[j]));
    }
    const Result<Mat4> h = EstimateHomography3D(from, to);
    if (!h.ok()) return h.status();
    const Eigen::FullPivLU<Mat4> lu(*h);
    if (!lu.isInvertible()) return Status::Failed("the registration is singular");
    *H = *h;
    *H_inverse = lu.inverse();
    return Status::Ok();
  }

  // Registers block b on its common tracks, with one trimming step: common
  // tracks far worse than the median (outliers, or the unit-depth model
  // failing on them) are left out and H re-estimated. A block that fails is
  // no longer usable.
  void Register(int b) {
    BlockwiseBlock& block = summary_.blocks[b];
    const BlockModel& model = models_[b];
    std::vector<int> common;  // positions in the model's tracks
    for (std::size_t j = 0; j < model.tracks.size(); ++j) {
      if (points_.col(model.tracks[j]).allFinite()) common.push_back(static_cast<int>(j));
    }
    std::vector<double> track_error;
    Mat4 H, H_inverse;
    const Status status = Estimate(b, common, &H, &H_inverse);
    double median = std::numeric_limits<double>::infinity();
    if (status.ok()) {
      median = MedianError(b, common, H_inverse, &track_error);
      std::vector<int> kept;
      for (std::size_t c = 0; c < common.size(); ++c) {
        if (track_error[c] <= 3.0 * median + 1e-12) kept.push_back(common[c]);
      }
      if (kept.size() < common.size() &&
          static_cast<int>(kept.size()) >= options_.min_registration_tracks) {
        Mat4 H2, H2_inverse;
        if (Estimate(b, kept, &H2, &H2_inverse).ok()) {
          common = kept;
          H = H2;
          H_inverse = H2_inverse;
          median = MedianError(b, common, H_inverse, &track_error);
        }
      }
    }
    if (!status.ok() || !std::isfinite(median)) {
      usable_[b] = 0;
      block.note = "registration failed: " +
                   (status.ok() ? std::string("non-finite reprojection") : status.message());
      return;
    }
    block.registration_tracks = static_cast<int>(common.size());
    block.registration_error_px = median;
    Place(b, H, H_inverse);
  }

  const BlockwiseInitializationOptions& options_;
  const Tracks& normalized_;
  const std::vector<double>& scales_;
  const std::vector<BlockModel>& models_;
  std::vector<char>& usable_;
  BlockwiseInitializationSummary& summary_;
  Cameras cameras_;
  Points4 points_;
};

// The warnings on the registered blocks: the unit-depth model's worst fit,
// and the blocks left out (with why); *unused: those blocks.
void WarnAboutBlocks(const BlockwiseInitializationOptions& options,
                     const BlockRegistrar& registrar, BlockwiseInitializationSummary* summary,
                     std::vector<int>* unused) {
  const int B = static_cast<int>(summary->blocks.size());
  for (int b = 0; b < B; ++b) {
    BlockwiseBlock& block = summary->blocks[b];
    if (block.registered) continue;
    unused->push_back(b);
    if (block.note.empty()) {
      block.note = "shares " + std::to_string(registrar.SharedTracks(b)) +
                   " tracks with the registered blocks, fewer than " +
                   std::to_string(options.min_registration_tracks);
    }
  }
  // How far the registered rectangles are from the rank-4 unit-depth model.
  int worst = -1;
  for (int b = 0; b < B; ++b) {
    if (!summary->blocks[b].registered) continue;
    if (worst < 0 ||
        summary->blocks[b].singular_value_ratio > summary->blocks[worst].singular_value_ratio) {
      worst = b;
    }
  }
  if (worst >= 0 && options.block_projective_iterations == 0 &&
      summary->blocks[worst].singular_value_ratio > kAffineModelWarning) {
    std::ostringstream m;
    m.precision(3);
    m << "the unit-depth (affine) model fits the blocks poorly: sigma5/sigma4 of the normalized "
         "data matrix reaches "
      << summary->blocks[worst].singular_value_ratio << " in block " << worst
      << " (strong perspective); BlockwiseInitializationOptions::block_projective_iterations "
         "or the incremental initialization start closer";
    summary->warnings.push_back({"affine_model", m.str()});
  }
  if (!unused->empty()) {
    std::ostringstream m;
    m << unused->size() << " of " << B << " blocks were not used (";
    for (std::size_t i = 0; i < unused->size() && i < 5; ++i) {
      m << (i ? "; " : "") << "block " << (*unused)[i] << ": " << summary->blocks[(*unused)[i]].note;
    }
    if (unused->size() > 5) m << "; …";
    m << "); their frames and tracks are left to resection and triangulation";
    summary->warnings.push_back({"unused_blocks", m.str()});
  }
}

}  // namespace

bool BlockwiseInitializationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "BlockwiseInitializationOptions::");
  if (min_tracks_per_block < 8) {
    return fail("min_tracks_per_block must be >= 8 (a rank-4 factorization with a margin)");
  }
  if (block_size < min_tracks_per_block) {
    return fail("block_size must be >= min_tracks_per_block");
  }
  if (overlap < 0 || overlap >= block_size) return fail("overlap must be in [0, block_size)");
  if (min_frames_per_block < 2) return fail("min_frames_per_block must be >= 2");
  if (min_registration_tracks < 5) {
    return fail("min_registration_tracks must be >= 5 (a 4x4 homography has 15 degrees of "
                "freedom, 3 equations a point)");
  }
  if (block_projective_iterations < 0) return fail("block_projective_iterations must be >= 0");
  if (final_sweeps < 0) return fail("final_sweeps must be >= 0");
  if (max_exhaustive_frames < 0 || max_exhaustive_frames > kMaxExhaustiveFrames) {
    return fail("max_exhaustive_frames must be in [0, 20]");
  }
  return true;
}

std::string BlockwiseInitializationSummary::BriefReport() const {
  std::ostringstream out;
  out << "block-wise initialization: " << ToString(termination) << ", " << registered_blocks
      << " of " << blocks.size() << " blocks registered, " << factorized_frames
      << " frames factorized + " << resected_frames << " resected";
  if (!unregistered_frames.empty()) out << ", " << unregistered_frames.size() << " unreached";
  out << ", " << triangulated_tracks << " tracks placed";
  if (failed_tracks) out << ", " << failed_tracks << " failed";
  out << ResultTail();
  return out.str();
}

BlockwiseInitializationSummary RunBlockwiseInitialization(
    const BlockwiseInitializationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  auto elapsed = [&]() { return SecondsSince(start); };
  BlockwiseInitializationSummary summary;
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  const std::string method = "block-wise initialization";
  if (!ii::StartInitialization(tracks, options.min_tracks_per_block, method, start, cameras,
                               points, &summary.unregistered_frames, &summary)) {
    return summary;
  }
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  const Tracks normalized = normalization.Apply(tracks);
  const std::vector<double> scales = ii::PixelScales(normalization);

  const std::vector<TrackIndex> sorted = SortTracksBySpan(tracks);
  std::vector<BlockModel> models;
  std::vector<char> usable;
  ReconstructBlocks(options, tracks, normalized, sorted, &summary, &models, &usable);
  const int B = static_cast<int>(models.size());

  BlockRegistrar registrar(options, normalized, scales, models, &usable, &summary);
  if (!registrar.PlaceReference()) {
    summary.message = method + ": none of the " + std::to_string(B) + " blocks of " +
                      std::to_string(options.block_size) +
                      " tracks has a complete rectangle of at least " +
                      std::to_string(options.min_frames_per_block) + " frames x " +
                      std::to_string(options.min_tracks_per_block) +
                      " tracks (the tracks are too short or too scattered); use larger blocks, "
                      "fewer frames per block, or the incremental initialization";
    summary.time_s = elapsed();
    return summary;
  }
  registrar.RegisterTheOthers();
  std::vector<int> unused;
  WarnAboutBlocks(options, registrar, &summary, &unused);
  Cameras& global_cameras = registrar.cameras();
  Points4& global_points = registrar.points();
  for (FrameIndex f = 0; f < F; ++f) summary.factorized_frames += global_cameras[f].allFinite();
  for (TrackIndex t = 0; t < N; ++t) summary.factorized_tracks += global_points.col(t).allFinite();

  // Step 6: resection and triangulation of what the blocks do not cover.
  // The blocks are registered already: plain least squares, no checks, no
  // sweeps.
  ii::GrowthRun growth;
  growth.options.robust_resection = false;
  growth.options.resection_threshold_px = 4.0;
  growth.options.min_triangulation_conditioning = 0.0;
  growth.options.max_triangulation_error_px = std::numeric_limits<double>::infinity();
  growth.options.geometric_refinement = options.geometric_refinement;
  growth.options.retriangulate_seen = false;
  growth.options.sweep_interval = 0;
  const ii::GrowthReport grown =
      ii::Grow(normalized, normalization, growth, &global_cameras, &global_points);
  summary.resected_frames = static_cast<int>(grown.added_frames.size());
  const std::vector<char> registered = ii::RegisteredFrames(global_cameras);
  summary.unregistered_frames.clear();
  for (FrameIndex f = 0; f < F; ++f) {
    if (!registered[f]) summary.unregistered_frames.push_back(f);
  }
  std::vector<TrackIndex> failed;
  if (summary.unregistered_frames.empty() && options.final_sweeps > 0) {
    ii::FinalPassReport final_pass;
    for (int k = 0; k < options.final_sweeps; ++k) {
      final_pass = ii::ResectAndTriangulateAll(normalized, normalization, growth,
                                               &global_cameras, &global_points);
    }
    failed = final_pass.failed_tracks;
    if (!final_pass.kept_cameras.empty()) {
      summary.warnings.push_back(
          {"resection_failed", "the final re-resection failed for " +
                                   ii::DescribeFrames(tracks, final_pass.kept_cameras) +
                                   "; the camera from the blocks was kept"});
    }
  } else {
    for (TrackIndex t = 0; t < N; ++t) {
      if (!global_points.col(t).allFinite()) failed.push_back(t);
    }
  }
  summary.failed_tracks = static_cast<int>(failed.size());
  summary.failed_track_indices = failed;
  summary.triangulated_tracks = N - summary.failed_tracks;
  cameras->resize(F);
  for (FrameIndex f = 0; f < F; ++f) {
    (*cameras)[f] = registered[f] ? normalization.DenormalizeCamera(f, global_cameras[f])
                                  : Mat34::Constant(kNaN);
  }
  *points = std::move(global_points);

  if (!summary.unregistered_frames.empty()) {
    std::ostringstream m;
    m << method << ": " << summary.unregistered_frames.size() << " of " << F
      << " frames could not be reached (no registered block covers them): "
      << ii::DescribeUnreachedFrames(tracks, *points, summary.unregistered_frames,
                                     ii::kMinResectionPoints);
    if (!unused.empty()) m << "; " << unused.size() << " blocks could not be registered";
    summary.message = m.str();
    summary.time_s = elapsed();
    return summary;
  }
  ii::FinishInitialization(tracks, failed, method, start, *cameras, *points, &summary);
  return summary;
}

}  // namespace psfm
