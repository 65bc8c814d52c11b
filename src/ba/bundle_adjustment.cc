#include "psfm/ba/bundle_adjustment.h"

#include <algorithm>
#include <functional>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>
#include <utility>

#include <ceres/ceres.h>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "psfm/ba/affine_camera_chart.h"
#include "psfm/ba/ceres_loss.h"
#include "psfm/ba/ortho_manifolds.h"
#include "psfm/ba/reprojection_cost.h"
#include "psfm/ba/smooth_two_view_manifold.h"
#include "psfm/core/check.h"
#include "psfm/core/parallel.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/radial_distortion.h"
#include "schur_levenberg_marquardt.h"

namespace psfm {

const char* ToString(Gauge gauge) { return EnumToName(gauge); }

bool ParseGauge(const std::string& name, Gauge* gauge) { return ParseEnumName(name, gauge); }

const char* ToString(BundleLinearSolver solver) { return EnumToName(solver); }

bool ParseBundleLinearSolver(const std::string& name, BundleLinearSolver* solver) {
  return ParseEnumName(name, solver);
}

BundleLinearSolver DefaultBundleLinearSolver() { return BundleLinearSolver::kAuto; }

BundleLinearSolver ChooseBundleLinearSolver(int frames, const std::vector<int>& track_lengths) {
  double pairs = 0.0, observations = 0.0;
  for (int k : track_lengths) {
    pairs += static_cast<double>(k) * k;
    observations += k;
  }
  if (pairs > 16.0 * observations) return BundleLinearSolver::kIterativeSchur;
  if (frames <= 300) return BundleLinearSolver::kDenseSchur;
  return IsAvailable(BundleLinearSolver::kSparseSchur) ? BundleLinearSolver::kSparseSchur
                                                       : BundleLinearSolver::kIterativeSchur;
}

bool IsAvailable(BundleLinearSolver solver) {
  return solver != BundleLinearSolver::kSparseSchur ||
         ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
}

const char* ToString(OrthoChart chart) { return EnumToName(chart); }

bool ParseOrthoChart(const std::string& name, OrthoChart* chart) {
  return ParseEnumName(name, chart);
}

const char* ToString(IterativePreconditioner preconditioner) { return EnumToName(preconditioner); }

bool ParseIterativePreconditioner(const std::string& name, IterativePreconditioner* preconditioner) {
  return ParseEnumName(name, preconditioner);
}

bool BundleAdjustmentOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    return RefuseOptions(why, "BundleAdjustmentOptions: ", m);
  };
  auto finite_nonnegative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (coarse_segment_frames < 0) return fail("coarse_segment_frames must be >= 0");
  if (embedded_point_iterations < 0) return fail("embedded_point_iterations must be >= 0");
  switch (gauge) {
    case Gauge::kOrtho:
    case Gauge::kFree:
    case Gauge::kNormalized:
    case Gauge::kParfree: break;
    default: return fail("unknown gauge");
  }
  switch (ortho_chart) {
    case OrthoChart::kAffine:
    case OrthoChart::kSmooth:
    case OrthoChart::kPaper: break;
    default: return fail("unknown ortho chart");
  }
  switch (linear_solver) {
    case BundleLinearSolver::kDenseSchur:
    case BundleLinearSolver::kSparseSchur:
    case BundleLinearSolver::kIterativeSchur:
    case BundleLinearSolver::kAuto: break;
    default: return fail("unknown linear solver");
  }
  switch (iterative_preconditioner) {
    case IterativePreconditioner::kJacobi:
    case IterativePreconditioner::kSchurJacobi:
    case IterativePreconditioner::kGaugeCoarse: break;
    default: return fail("unknown iterative preconditioner");
  }
  if (!IsAvailable(linear_solver)) {
    return fail(std::string(ToString(linear_solver)) +
                " needs a Ceres built with SuiteSparse; use dense_schur or iterative_schur");
  }
  switch (loss) {
    case RobustLoss::kNone:
    case RobustLoss::kHuber:
    case RobustLoss::kCauchy: break;
    default: return fail("unknown robust loss");
  }
  switch (distortion) {
    case DistortionModel::kNone:
    case DistortionModel::kShared:
    case DistortionModel::kPerFrame:
    case DistortionModel::kPerCamera: break;
    default: return fail("unknown distortion model");
  }
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(std::isfinite(loss_scale_px) && loss_scale_px > 0)) {
    return fail("loss_scale_px must be finite and > 0");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!finite_nonnegative(function_tolerance)) return fail("function_tolerance must be finite and >= 0");
  if (!finite_nonnegative(gradient_tolerance)) return fail("gradient_tolerance must be finite and >= 0");
  if (!finite_nonnegative(parameter_tolerance)) {
    return fail("parameter_tolerance must be finite and >= 0");
  }
  if (!(std::isfinite(initial_trust_region_radius) && initial_trust_region_radius >= 0 &&
        initial_trust_region_radius <= 1e10)) {
    return fail("initial_trust_region_radius must be in [0, 1e10] (0: by gauge)");
  }
  if (!(std::isfinite(normalization_weight) && normalization_weight > 0)) {
    return fail("normalization_weight must be finite and > 0");
  }
  const bool automatic = reference_frames[0] == -1 && reference_frames[1] == -1;
  const bool given = reference_frames[0] >= 0 && reference_frames[1] >= 0 &&
                     reference_frames[0] != reference_frames[1];
  if (!automatic && !given) {
    return fail("reference_frames must be {-1, -1} (automatic) or two distinct frames");
  }
  return true;
}

std::string BundleAdjustmentSummary::BriefReport() const {
  std::ostringstream out;
  out << "bundle adjustment (" << ToString(gauge) << ", " << num_adjusted_frames << " frames, "
      << num_adjusted_tracks << " tracks, " << num_parameters << " parameters): "
      << ToString(termination) << " after " << iterations << " iterations";
  if (termination != Termination::kFailed) {
    out << ", normalized cost " << initial_normalized_cost_px << " -> " << final_normalized_cost_px
        << " px";
  }
  const int left_out = tracks_nonfinite + tracks_single_view + tracks_at_infinity;
  if (left_out > 0) out << ", " << left_out << " tracks left out";
  out << ", " << time_s << " s";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

namespace {


using ba_internal::CameraBlocks;

Vec12 RowsOf(const Mat34& M) {
  Vec12 m;
  for (int r = 0; r < 3; ++r) m.segment<4>(4 * r) = M.row(r).transpose();
  return m;
}

Mat34 FromRows(const Vec12& m) {
  Mat34 M;
  for (int r = 0; r < 3; ++r) M.row(r) = m.segment<4>(4 * r).transpose();
  return M;
}

using Term = ba_internal::ReprojectionTerm;

// The hallucinated measurement of kNormalized: w (‖m‖² − 1), w in pixels.
class CameraNormResidual final : public ceres::SizedCostFunction<1, 12> {
 public:
  explicit CameraNormResidual(double weight) : weight_(weight) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* m = parameters[0];
    double squared = 0.0;
    for (int k = 0; k < 12; ++k) squared += m[k] * m[k];
    residuals[0] = weight_ * (squared - 1.0);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int k = 0; k < 12; ++k) jacobians[0][k] = 2.0 * weight_ * m[k];
    }
    return std::isfinite(residuals[0]);
  }

 private:
  double weight_;
};

// The state Ceres works on and the errors of it in pixels.
struct State {
  CameraBlocks m;                // normalized cameras, row-major
  Points4 P;                     // unit points (adjusted columns)
  std::vector<double> scale;     // per frame: normalized = scale · pixels + t
  std::vector<Term> terms;
  // With lenses: per frame the lens's centre and unit in normalized
  // coordinates, and which block of k (k1, k2) it uses; empty without.
  std::vector<Vec2> lens_centre;
  std::vector<double> lens_unit;
  std::vector<int> lens_block;
  std::vector<std::array<double, 2>> k;

  // The projection (x, y) of frame f distorted by its lens, in place.
  void Distort(FrameIndex f, double* x, double* y) const {
    if (lens_block.empty()) return;
    const double u[2] = {*x, *y};
    double d[2];
    DistortPoint(k[lens_block[f]].data(), lens_centre[f].data(), lens_unit[f], u, d);
    *x = d[0];
    *y = d[1];
  }

  // Normalized cost, mean and max over the adjusted observations, in pixels;
  // an observation projecting to infinity makes all three infinite (as
  // ReprojectionStats does).
  void Errors(IterationRecord* record) const {
    double sum = 0.0, sum_squared = 0.0, max = 0.0;
    bool invalid = false;
    for (const Term& t : terms) {
      const Vec12& c = m[t.frame];
      const double* p = P.col(t.track).data();
      const double u = c(0) * p[0] + c(1) * p[1] + c(2) * p[2] + c(3) * p[3];
      const double v = c(4) * p[0] + c(5) * p[1] + c(6) * p[2] + c(7) * p[3];
      const double w = c(8) * p[0] + c(9) * p[1] + c(10) * p[2] + c(11) * p[3];
      double x = u / w, y = v / w;
      Distort(t.frame, &x, &y);
      const double dx = (x - t.x) / scale[t.frame];
      const double dy = (y - t.y) / scale[t.frame];
      const double e2 = dx * dx + dy * dy;
      if (!std::isfinite(e2)) {
        invalid = true;
        continue;
      }
      sum += std::sqrt(e2);
      sum_squared += e2;
      max = std::max(max, std::sqrt(e2));
    }
    const double n = static_cast<double>(terms.size());
    if (invalid) {
      record->normalized_cost_px = record->mean_error_px = record->max_error_px =
          std::numeric_limits<double>::infinity();
    } else if (n > 0) {
      record->normalized_cost_px = std::sqrt(sum_squared / (2.0 * n));
      record->mean_error_px = sum / n;
      record->max_error_px = max;
    }
  }
};

class RecordingCallback final : public ceres::IterationCallback {
 public:
  // update_state: brings `state` up to date with Ceres' parameter blocks (the
  // cameras in affine charts), called before it is read.
  RecordingCallback(const BundleAdjustmentOptions& options, const State& state,
                    std::function<void()> update_state,
                    SteadyTime start,
                    std::vector<IterationRecord>* history)
      : options_(options),
        state_(state),
        update_state_(std::move(update_state)),
        start_(start),
        history_(history) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    // Record 0 is made before Solve: Ceres skips its callbacks for iteration 0
    // when the start already meets a tolerance.
    if (s.iteration == 0) return ceres::SOLVER_CONTINUE;
    IterationRecord r;
    r.iteration = s.iteration;
    r.cost = s.cost;
    if (options_.record_normalized_cost) {
      update_state_();
      state_.Errors(&r);
    }
    r.time_s = SecondsSince(start_);
    history_->push_back(r);
    if (options_.callback && options_.callback(r) == CallbackReturn::kStop) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

  bool stopped() const { return stopped_; }

 private:
  const BundleAdjustmentOptions& options_;
  const State& state_;
  std::function<void()> update_state_;
  SteadyTime start_;
  std::vector<IterationRecord>* history_;
  bool stopped_ = false;
};

// Frame pairs ranked by the number of adjusted tracks both see (ties to the
// lower frames), the lower frame first. Exact over all pairs when that costs
// at most kPairBudget increments; beyond (long tracks, many frames) only the
// pairs of the frame with the most adjusted observations are ranked, an O(p)
// approximation.
std::vector<std::array<FrameIndex, 2>> RankReferencePairs(
    const Tracks& tracks, const std::vector<char>& adjusted, const std::vector<int>& frame_terms) {
  constexpr std::int64_t kPairBudget = 20'000'000;
  constexpr int kMaxDenseFrames = 1500;
  const int F = tracks.num_frames();
  std::int64_t pair_work = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (!adjusted[t]) continue;
    const std::int64_t L = tracks.track_length(t);
    pair_work += L * (L - 1) / 2;
  }
  std::vector<std::pair<int, std::array<FrameIndex, 2>>> ranked;
  if (F <= kMaxDenseFrames && pair_work <= kPairBudget) {
    std::vector<int> shared(static_cast<std::size_t>(F) * F, 0);
    std::vector<FrameIndex> frames;
    for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
      if (!adjusted[t]) continue;
      frames.clear();
      for (std::int32_t k : tracks.track_observations(t)) frames.push_back(tracks.observation(k).frame);
      for (std::size_t a = 0; a < frames.size(); ++a) {
        for (std::size_t b = a + 1; b < frames.size(); ++b) {
          ++shared[static_cast<std::size_t>(frames[a]) * F + frames[b]];
        }
      }
    }
    for (FrameIndex a = 0; a < F; ++a) {
      for (FrameIndex b = a + 1; b < F; ++b) {
        const int n = shared[static_cast<std::size_t>(a) * F + b];
        if (n > 0) ranked.push_back({n, {a, b}});
      }
    }
  } else {
    const FrameIndex hub = static_cast<FrameIndex>(
        std::max_element(frame_terms.begin(), frame_terms.end()) - frame_terms.begin());
    std::vector<int> shared(F, 0);
    for (const Observation& o : tracks.frame_observations(hub)) {
      if (!adjusted[o.track]) continue;
      for (std::int32_t k : tracks.track_observations(o.track)) {
        const FrameIndex f = tracks.observation(k).frame;
        if (f != hub) ++shared[f];
      }
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (shared[f] > 0) ranked.push_back({shared[f], {std::min(hub, f), std::max(hub, f)}});
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::array<FrameIndex, 2>> pairs;
  pairs.reserve(ranked.size());
  for (const auto& r : ranked) pairs.push_back(r.second);
  return pairs;
}

// How well the ORTHO frame of the pair (a, b) suits the other cameras: the
// median over them of σ3/σ1 of their left 3 × 3 H once the pair is in the
// gauge, -1 when BringToOrthoGauge refuses the pair. The canonical frame puts
// its plane at infinity through b's centre, so with a short-baseline pair the
// cameras of a video near it get a nearly singular H, where the orthonormal
// chart of further views is strongly curved and LM crawls (Blender desktop:
// median 2.7e-3 and 128 iterations for the pair sharing the most tracks, 0.5
// and 10 for the first and last frames; docs/bundle_adjustment.md).
double OrthoFrameScore(const CameraBlocks& m, const std::vector<int>& frame_terms, FrameIndex a,
                       FrameIndex b) {
  const int F = static_cast<int>(m.size());
  Cameras cameras(F);
  for (FrameIndex f = 0; f < F; ++f) cameras[f] = FromRows(m[f]);
  Points4 none(4, 0);
  std::string why;
  if (!BringToOrthoGauge(a, b, &cameras, &none, &why)) return -1.0;
  std::vector<double> ratios;
  for (FrameIndex f = 0; f < F; ++f) {
    if (f == a || f == b || frame_terms[f] == 0) continue;
    const Vec3 sv = Eigen::JacobiSVD<Mat3>(cameras[f].leftCols<3>()).singularValues();
    ratios.push_back(sv(0) > 0.0 ? sv(2) / sv(0) : 0.0);
  }
  if (ratios.empty()) return 1.0;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

// Pairs among up to `count` frames spread evenly over those with adjusted
// observations (and with the given frame), sharing at least `min_shared`
// adjusted tracks, the lower frame first.
std::vector<std::array<FrameIndex, 2>> SpreadReferencePairs(const Tracks& tracks,
                                                            const std::vector<char>& adjusted,
                                                            const std::vector<int>& frame_terms,
                                                            FrameIndex with, int count,
                                                            int min_shared) {
  std::vector<FrameIndex> used;
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    if (frame_terms[f] > 0) used.push_back(f);
  }
  std::vector<FrameIndex> picked;
  const int n = static_cast<int>(used.size());
  for (int i = 0; i < count && n > 0; ++i) {
    picked.push_back(used[static_cast<std::size_t>(
        std::llround(static_cast<double>(i) * (n - 1) / std::max(1, count - 1)))]);
  }
  picked.push_back(with);
  std::sort(picked.begin(), picked.end());
  picked.erase(std::unique(picked.begin(), picked.end()), picked.end());
  std::vector<int> slot(tracks.num_frames(), -1);
  for (std::size_t i = 0; i < picked.size(); ++i) slot[picked[i]] = static_cast<int>(i);
  const std::size_t k = picked.size();
  std::vector<int> shared(k * k, 0);
  std::vector<int> seen;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (!adjusted[t]) continue;
    seen.clear();
    for (std::int32_t o : tracks.track_observations(t)) {
      const int s = slot[tracks.observation(o).frame];
      if (s >= 0) seen.push_back(s);
    }
    for (std::size_t i = 0; i < seen.size(); ++i) {
      for (std::size_t j = i + 1; j < seen.size(); ++j) ++shared[seen[i] * k + seen[j]];
    }
  }
  std::vector<std::array<FrameIndex, 2>> pairs;
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = i + 1; j < k; ++j) {
      if (shared[i * k + j] >= min_shared) pairs.push_back({picked[i], picked[j]});
    }
  }
  return pairs;
}

ceres::LinearSolverType CeresSolver(BundleLinearSolver solver) {
  switch (solver) {
    case BundleLinearSolver::kDenseSchur: return ceres::DENSE_SCHUR;
    case BundleLinearSolver::kSparseSchur: return ceres::SPARSE_SCHUR;
    case BundleLinearSolver::kIterativeSchur: return ceres::ITERATIVE_SCHUR;
    case BundleLinearSolver::kAuto: break;  // resolved before
  }
  return ceres::DENSE_SCHUR;
}

Termination FromCeres(ceres::TerminationType type) {
  switch (type) {
    case ceres::CONVERGENCE: return Termination::kConverged;
    case ceres::NO_CONVERGENCE: return Termination::kMaxIterations;
    case ceres::USER_SUCCESS: return Termination::kUserStopped;
    default: return Termination::kFailed;
  }
}

}  // namespace

BundleAdjustmentSummary RunBundleAdjustment(const BundleAdjustmentOptions& options,
                                            const Tracks& tracks, Cameras* cameras,
                                            Points4* points) {
  return RunBundleAdjustment(options, tracks, cameras, points, nullptr);
}

BundleAdjustmentSummary RunBundleAdjustment(const BundleAdjustmentOptions& options,
                                            const Tracks& tracks, Cameras* cameras,
                                            Points4* points,
                                            std::vector<RadialDistortion>* lenses) {
  if (lenses != nullptr && lenses->empty()) lenses = nullptr;
  CheckStageCall(__func__, options, cameras, points);
  PSFM_CHECK_MSG(static_cast<int>(cameras->size()) == tracks.num_frames() &&
                     points->cols() == tracks.num_tracks() && points->rows() == 4,
                 "start has " << cameras->size() << " cameras and " << points->cols()
                              << " points for " << tracks.num_frames() << " frames and "
                              << tracks.num_tracks() << " tracks");
  const int F = tracks.num_frames();
  const int N = tracks.num_tracks();
  for (FrameIndex f : options.reference_frames) {
    PSFM_CHECK_MSG(f < F, "reference frame " << f << " of " << F << " frames");
  }
  for (FrameIndex f : options.held_lenses) {
    PSFM_CHECK_MSG(f >= 0 && f < F, "held lens of frame " << f << " of " << F << " frames");
  }
  if (lenses != nullptr) {
    PSFM_CHECK_MSG(static_cast<int>(lenses->size()) == F,
                   lenses->size() << " lenses for " << F << " frames");
  }
  const std::vector<RadialDistortion> no_lenses;
  const std::vector<RadialDistortion>& lenses_in = lenses != nullptr ? *lenses : no_lenses;
  const auto start = SteadyNow();
  BundleAdjustmentSummary summary;
  summary.gauge = options.gauge;
  auto fail = [&](const std::string& message) {
    summary.termination = Termination::kFailed;
    summary.message = message;
    summary.time_s = SecondsSince(start);
    return summary;
  };

  for (FrameIndex f = 0; f < F; ++f) {
    const Mat34& M = (*cameras)[f];
    if (!M.allFinite() || M.isZero(0.0)) {
      return fail("the camera of frame " + std::to_string(tracks.frame_info(f).label) +
                  (M.allFinite() ? " is zero" : " is not finite"));
    }
  }

  for (FrameIndex f = 0; f < static_cast<int>(lenses_in.size()); ++f) {
    const RadialDistortion& lens = lenses_in[f];
    if (!lens.centre.allFinite() || !std::isfinite(lens.k1) || !std::isfinite(lens.k2) ||
        !(lens.unit > 0.0 && std::isfinite(lens.unit))) {
      return fail("the lens of frame " + std::to_string(tracks.frame_info(f).label) +
                  " is not finite (or its unit is not > 0)");
    }
  }

  summary.initial_stats = ReprojectionStats(tracks, *cameras, *points, lenses_in);
  summary.initial_normalized_cost_px = summary.initial_stats.normalized_cost_px;

  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  State state;
  state.m.resize(F);
  state.scale.resize(F);
  for (FrameIndex f = 0; f < F; ++f) {
    state.m[f] = RowsOf(NormalizedCamera(normalization.NormalizeCamera(f, (*cameras)[f])));
    state.scale[f] = normalization.transform(f)(0, 0);
  }

  // Which tracks are adjusted: a finite non-zero point, >= 2 views, and a
  // finite projection in each of them at the start (Ceres cannot start from
  // a residual that does not exist).
  std::vector<char> adjusted(N, 0);
  state.P = *points;
  for (TrackIndex t = 0; t < N; ++t) {
    const Vec4 P = points->col(t);
    const double norm = P.norm();
    if (!P.allFinite() || !(norm > 0.0) || !std::isfinite(norm)) {
      ++summary.tracks_nonfinite;
      summary.observations_left_out += tracks.track_length(t);
      continue;
    }
    state.P.col(t) = P / norm;
    if (tracks.track_length(t) < 2) {
      ++summary.tracks_single_view;
      summary.observations_left_out += tracks.track_length(t);
      continue;
    }
    bool at_infinity = false;
    for (std::int32_t k : tracks.track_observations(t)) {
      const Vec12& m = state.m[tracks.observation(k).frame];
      const double w = m.segment<4>(8).dot(state.P.col(t));
      const double u = m.segment<4>(0).dot(state.P.col(t));
      const double v = m.segment<4>(4).dot(state.P.col(t));
      if (w == 0.0 || !std::isfinite(u / w) || !std::isfinite(v / w)) at_infinity = true;
    }
    if (at_infinity) {
      ++summary.tracks_at_infinity;
      summary.observations_left_out += tracks.track_length(t);
      continue;
    }
    adjusted[t] = 1;
  }
  std::vector<int> frame_terms(F, 0);
  for (const Observation& o : tracks.observations()) {
    if (!adjusted[o.track]) continue;
    const Vec2 p = normalization.NormalizePoint(o.frame, Vec2(o.x, o.y));
    state.terms.push_back({o.frame, o.track, p.x(), p.y()});
    ++frame_terms[o.frame];
  }
  if (lenses != nullptr) {
    // The lenses in each frame's normalized coordinates, and their blocks of
    // (k1, k2): one per frame, or one for all (kShared, from the first frame
    // with adjusted observations).
    state.lens_centre.resize(F);
    state.lens_unit.resize(F);
    state.lens_block.assign(F, 0);
    for (FrameIndex f = 0; f < F; ++f) {
      const RadialDistortion& lens = lenses_in[f];
      state.lens_centre[f] = normalization.NormalizePoint(f, lens.centre);
      state.lens_unit[f] = lens.unit * state.scale[f];
    }
    // A block per lens group (every frame one for kShared, a frame's input
    // camera for kPerCamera), started from the group's first adjusted frame.
    int groups = F;
    if (options.distortion == DistortionModel::kShared) {
      groups = 1;
    } else if (options.distortion == DistortionModel::kPerCamera) {
      state.lens_block = CameraGroups(tracks, &groups);
    } else {
      std::iota(state.lens_block.begin(), state.lens_block.end(), 0);
    }
    std::vector<FrameIndex> start_frame(static_cast<std::size_t>(groups), -1);
    for (FrameIndex f = 0; f < F; ++f) {
      FrameIndex& first = start_frame[static_cast<std::size_t>(state.lens_block[f])];
      if (first < 0 || (frame_terms[first] == 0 && frame_terms[f] > 0)) first = f;
    }
    for (FrameIndex first : start_frame) state.k.push_back({lenses_in[first].k1, lenses_in[first].k2});
  }
  for (char a : adjusted) summary.num_adjusted_tracks += a;
  summary.num_adjusted_observations = static_cast<std::int64_t>(state.terms.size());
  for (int n : frame_terms) summary.num_adjusted_frames += n > 0;
  const int left_out = summary.tracks_nonfinite + summary.tracks_single_view +
                       summary.tracks_at_infinity;
  if (left_out > 0) {
    summary.warnings.push_back(
        {"tracks_left_out", std::to_string(left_out) + " tracks not adjusted (" +
                                std::to_string(summary.tracks_nonfinite) + " without a finite point, " +
                                std::to_string(summary.tracks_single_view) + " seen once, " +
                                std::to_string(summary.tracks_at_infinity) +
                                " projecting to infinity at the start)"});
  }
  if (summary.num_adjusted_frames < 2) {
    return fail("needs at least 2 frames with adjusted tracks, the input has " +
                std::to_string(summary.num_adjusted_frames));
  }
  for (FrameIndex f = 0; f < F; ++f) {
    if (frame_terms[f] > 0 && frame_terms[f] < 6) {
      summary.warnings.push_back(
          {"weak_frame", "frame " + std::to_string(tracks.frame_info(f).label) + " has only " +
                             std::to_string(frame_terms[f]) +
                             " adjusted observations: its camera is not determined"});
    }
  }

  // The reference frames, checked against the adjusted problem.
  std::vector<std::array<FrameIndex, 2>> candidates;
  const bool uses_reference = options.gauge == Gauge::kOrtho || options.gauge == Gauge::kParfree;
  if (uses_reference) {
    if (options.reference_frames[0] >= 0) {
      const std::array<FrameIndex, 2> given = options.reference_frames;
      const int needed = options.gauge == Gauge::kOrtho ? 2 : 1;
      for (int k = 0; k < needed; ++k) {
        if (frame_terms[given[k]] == 0) {
          return fail("reference frame " + std::to_string(tracks.frame_info(given[k]).label) +
                      " has no adjusted observations");
        }
      }
      candidates.push_back(given);
    } else {
      candidates = RankReferencePairs(tracks, adjusted, frame_terms);
      if (candidates.empty()) return fail("no two frames share an adjusted track");
      if (options.gauge == Gauge::kOrtho) {
        // Of the pair sharing the most tracks and the pairs among frames
        // spread over the sequence that still share half as many, the one
        // whose frame leaves the other cameras best conditioned
        // (OrthoFrameScore). Measured against the most-shared pair alone
        // (docs/bundle_adjustment.md): iterations 8→7 house, 14→9 corridor,
        // 23→17 dinosaur, 128→14 Blender desktop, 185→12 Hopkins, 32→10
        // Ladybug.
        const std::array<FrameIndex, 2> top = candidates[0];
        double best = OrthoFrameScore(state.m, frame_terms, top[0], top[1]);
        summary.ortho_frame_score = best;
        {
          int top_shared = 0;
          for (TrackIndex t = 0; t < N; ++t) {
            if (!adjusted[t]) continue;
            bool sa = false, sb = false;
            for (std::int32_t k : tracks.track_observations(t)) {
              sa = sa || tracks.observation(k).frame == top[0];
              sb = sb || tracks.observation(k).frame == top[1];
            }
            top_shared += sa && sb;
          }
          std::array<FrameIndex, 2> chosen = top;
          for (const auto& pair : SpreadReferencePairs(tracks, adjusted, frame_terms, top[0], 12,
                                                       std::max(8, top_shared / 2))) {
            const double score = OrthoFrameScore(state.m, frame_terms, pair[0], pair[1]);
            if (score > best) {
              best = score;
              chosen = pair;
            }
          }
          if (chosen != top) {
            candidates.insert(candidates.begin(), chosen);
            summary.ortho_frame_score = best;
          }
        }
      }
    }
  }

  // Gauge-specific starting frame.
  Mat4 conditioning = Mat4::Identity();
  bool conditioned = false;
  // Moves the whole state into the ORTHO frame of a pair (BringToOrthoGauge):
  // every finite point moves with the frame, the left-out ones too, so that
  // they stay consistent with the returned cameras. False, with the state
  // unchanged, when the pair is refused.
  auto to_ortho_frame = [&](const std::array<FrameIndex, 2>& pair, std::string* refusal) {
    std::vector<TrackIndex> finite_tracks;
    for (TrackIndex t = 0; t < N; ++t) {
      if (state.P.col(t).allFinite() && !state.P.col(t).isZero(0.0)) finite_tracks.push_back(t);
    }
    Cameras gauge_cameras(F);
    for (FrameIndex f = 0; f < F; ++f) gauge_cameras[f] = FromRows(state.m[f]);
    Points4 gauge_points(4, static_cast<Eigen::Index>(finite_tracks.size()));
    for (std::size_t j = 0; j < finite_tracks.size(); ++j) {
      gauge_points.col(static_cast<Eigen::Index>(j)) = state.P.col(finite_tracks[j]);
    }
    if (!BringToOrthoGauge(pair[0], pair[1], &gauge_cameras, &gauge_points, refusal)) return false;
    bool finite = true;
    for (const Mat34& M : gauge_cameras) finite = finite && M.allFinite();
    if (!finite || !gauge_points.allFinite()) {
      *refusal = "the gauge transform gave non-finite values";
      return false;
    }
    for (FrameIndex f = 0; f < F; ++f) state.m[f] = RowsOf(gauge_cameras[f]);
    for (std::size_t j = 0; j < finite_tracks.size(); ++j) {
      state.P.col(finite_tracks[j]) = gauge_points.col(static_cast<Eigen::Index>(j)).normalized();
    }
    return true;
  };
  if (options.gauge == Gauge::kOrtho) {
    constexpr std::size_t kMaxPairsTried = 10;
    bool placed = false;
    std::string refusals;
    for (std::size_t c = 0; c < candidates.size() && c < kMaxPairsTried && !placed; ++c) {
      std::string refusal;
      if (!to_ortho_frame(candidates[c], &refusal)) {
        refusals += (refusals.empty() ? "" : "; ") + std::string("frames ") +
                    std::to_string(tracks.frame_info(candidates[c][0]).label) + ", " +
                    std::to_string(tracks.frame_info(candidates[c][1]).label) + ": " + refusal;
        continue;
      }
      summary.reference_frames = candidates[c];
      placed = true;
      if (c > 0) {
        summary.warnings.push_back(
            {"reference_pair_refused", "the ortho gauge refused " + refusals});
      }
    }
    if (!placed) return fail("no reference pair for the ortho gauge: " + refusals);
  } else {
    if (options.gauge == Gauge::kParfree) summary.reference_frames = {candidates[0][0], -1};
    if (options.condition_projective_frame) {
      std::vector<Vec4> unit;
      unit.reserve(static_cast<std::size_t>(summary.num_adjusted_tracks));
      for (TrackIndex t = 0; t < N; ++t) {
        if (adjusted[t]) unit.push_back(state.P.col(t));
      }
      double spread = 0.0;
      const Mat4 T = ProjectiveConditioning3D(unit, &spread);
      // Coplanar points leave T clamped, nearly singular: keep the frame then.
      if (spread > 1e-8 && T.allFinite()) {
        const Mat4 T_inverse = T.fullPivLu().inverse();
        if (T_inverse.allFinite()) {
          conditioning = T;
          conditioned = true;
          for (TrackIndex t = 0; t < N; ++t) {
            if (adjusted[t]) state.P.col(t) = (T * state.P.col(t)).normalized();
          }
          for (FrameIndex f = 0; f < F; ++f) {
            state.m[f] = RowsOf(NormalizedCamera(FromRows(state.m[f]) * T_inverse));
          }
        }
      }
    }
  }

  // The linear solver, and with it the loop: Ceres', or psfm's own for the
  // gauge coarse space (schur_levenberg_marquardt.h).
  BundleLinearSolver solver = options.linear_solver;
  if (solver == BundleLinearSolver::kAuto) {
    std::vector<int> lengths(N, 0);
    for (const Term& t : state.terms) ++lengths[t.track];
    solver = ChooseBundleLinearSolver(summary.num_adjusted_frames, lengths);
  }
  summary.linear_solver_used = solver;
  // kOrtho on affine charts: the second reference camera and the further
  // views move only in their free entries (7 and 11). For Ceres they become
  // chart coordinates δ (zero at the start) that state.m follows through
  // update_cameras; psfm's loop moves the free entries of state.m itself.
  const bool affine = options.gauge == Gauge::kOrtho && options.ortho_chart == OrthoChart::kAffine;
  const bool own_loop = solver == BundleLinearSolver::kIterativeSchur &&
                        options.iterative_preconditioner == IterativePreconditioner::kGaugeCoarse &&
                        (options.gauge != Gauge::kOrtho || affine) &&
                        !(lenses != nullptr && (options.distortion == DistortionModel::kShared ||
                                                options.distortion == DistortionModel::kPerCamera));
  summary.preconditioner_used =
      solver != BundleLinearSolver::kIterativeSchur ? ""
      : own_loop ? ToString(IterativePreconditioner::kGaugeCoarse)
      : options.iterative_preconditioner == IterativePreconditioner::kSchurJacobi
          ? ToString(IterativePreconditioner::kSchurJacobi)
          : ToString(IterativePreconditioner::kJacobi);
  AlignedVector<AffineCameraChart> charts(affine ? F : 0);
  std::vector<std::array<double, 11>> chart_coordinates(affine ? F : 0);
  auto charted = [&](FrameIndex f) {
    return affine && frame_terms[f] > 0 && f != summary.reference_frames[0];
  };
  for (FrameIndex f = 0; f < F; ++f) {
    if (!charted(f)) continue;
    chart_coordinates[f].fill(0.0);
    const bool made = f == summary.reference_frames[1] ? MakeTwoViewChart(state.m[f], &charts[f])
                                                       : MakeViewChart(state.m[f], &charts[f]);
    if (!made) {
      return fail("no affine chart at camera " + std::to_string(tracks.frame_info(f).label) +
                  " in the ortho frame");
    }
  }
  auto camera_block = [&](FrameIndex f) {
    return charted(f) && !own_loop ? chart_coordinates[f].data() : state.m[f].data();
  };
  auto update_cameras = [&]() {
    if (own_loop) return;
    for (FrameIndex f = 0; f < F; ++f) {
      if (charted(f)) state.m[f] = charts[f].At(chart_coordinates[f].data());
    }
  };

  // psfm's loop: which entries of each camera move.
  ba_internal::SchurLmProblem own_problem;
  if (own_loop) {
    own_problem.cameras = &state.m;
    own_problem.points = &state.P;
    own_problem.terms = &state.terms;
    own_problem.scale = &state.scale;
    own_problem.free_entries.resize(F);
    own_problem.loss = options.loss;
    own_problem.loss_scale = options.loss_scale_px;
    if (lenses != nullptr) {
      // One (k1, k2) block per frame (kShared and kPerCamera run Ceres'), two
      // more entries of the camera's block when they move.
      own_problem.lens_centre = state.lens_centre;
      for (double unit : state.lens_unit) own_problem.lens_inverse_unit2.push_back(1.0 / (unit * unit));
      own_problem.lens_k = &state.k;
      own_problem.lens_free = options.distortion == DistortionModel::kPerFrame;
      if (own_problem.lens_free && !options.held_lenses.empty()) {
        own_problem.lens_held.assign(F, 0);
        for (FrameIndex f : options.held_lenses) own_problem.lens_held[f] = 1;
      }
    }
    if (options.gauge == Gauge::kNormalized) {
      own_problem.norm_weight.resize(F);
      for (FrameIndex f = 0; f < F; ++f) {
        own_problem.norm_weight[f] = options.normalization_weight / state.scale[f];
      }
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (frame_terms[f] == 0) continue;
      std::vector<int>& free = own_problem.free_entries[f];
      if (charted(f)) {
        free.assign(charts[f].free.begin(), charts[f].free.begin() + charts[f].tangent_size);
      } else if (!((options.gauge == Gauge::kOrtho || options.gauge == Gauge::kParfree) &&
                   f == summary.reference_frames[0])) {
        free.resize(12);
        std::iota(free.begin(), free.end(), 0);
      }
    }
    if (options.coarse_segment_frames > 0 && F > options.coarse_segment_frames) {
      own_problem.coarse_segment.resize(F);
      for (FrameIndex f = 0; f < F; ++f) own_problem.coarse_segment[f] = f / options.coarse_segment_frames;
    }
  }

  // Ceres' problem.
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const std::unique_ptr<ceres::LossFunction> loss = MakeCeresLoss(options.loss, options.loss_scale_px);
  ceres::SphereManifold<4> sphere;
  std::vector<std::unique_ptr<ceres::Manifold>> camera_manifolds;
  // Points first in the elimination order: they never share a residual.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  if (!own_loop) {
    for (const Term& t : state.terms) {
      ceres::CostFunction* cost = nullptr;
      if (lenses != nullptr) {
        const Vec2& c = state.lens_centre[t.frame];
        const double unit = state.lens_unit[t.frame];
        const double scale = state.scale[t.frame];
        if (!charted(t.frame)) {
          cost = new DistortedReprojectionError<12>(t.x, t.y, scale, c, unit, nullptr);
        } else if (charts[t.frame].tangent_size == 7) {
          cost = new DistortedReprojectionError<7>(t.x, t.y, scale, c, unit, &charts[t.frame]);
        } else {
          cost = new DistortedReprojectionError<11>(t.x, t.y, scale, c, unit, &charts[t.frame]);
        }
        problem.AddResidualBlock(cost, loss.get(), camera_block(t.frame),
                                 state.P.col(t.track).data(),
                                 state.k[state.lens_block[t.frame]].data());
        continue;
      }
      if (!charted(t.frame)) {
        cost = new ProjectiveReprojectionError(t.x, t.y, state.scale[t.frame]);
      } else if (charts[t.frame].tangent_size == 7) {
        cost = new ChartedReprojectionError<7>(t.x, t.y, state.scale[t.frame], &charts[t.frame]);
      } else {
        cost = new ChartedReprojectionError<11>(t.x, t.y, state.scale[t.frame], &charts[t.frame]);
      }
      problem.AddResidualBlock(cost, loss.get(), camera_block(t.frame), state.P.col(t.track).data());
    }
    for (TrackIndex t = 0; t < N; ++t) {
      if (adjusted[t]) problem.SetManifold(state.P.col(t).data(), &sphere);
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (frame_terms[f] == 0) continue;
      double* block = camera_block(f);
      switch (options.gauge) {
        case Gauge::kFree: break;
        case Gauge::kNormalized:
          problem.AddResidualBlock(
              new CameraNormResidual(options.normalization_weight / state.scale[f]), nullptr, block);
          break;
        case Gauge::kParfree:
          if (f == summary.reference_frames[0]) problem.SetParameterBlockConstant(block);
          break;
        case Gauge::kOrtho:
          if (f == summary.reference_frames[0]) {
            problem.SetParameterBlockConstant(block);
          } else if (affine) {
            // Euclidean chart coordinates: no manifold.
          } else if (f == summary.reference_frames[1]) {
            if (options.ortho_chart == OrthoChart::kSmooth) {
              camera_manifolds.push_back(std::make_unique<SmoothTwoViewManifold>());
            } else {
              camera_manifolds.push_back(std::make_unique<OrthoTwoViewManifold>());
            }
            problem.SetManifold(block, camera_manifolds.back().get());
          } else {
            // A further view's scale is invisible in its residuals, so the
            // sphere of its 12 entries is a chart of the same 11-dimensional
            // set (the orthonormal representation reads the same from it).
            if (options.ortho_chart == OrthoChart::kSmooth) {
              camera_manifolds.push_back(std::make_unique<ceres::SphereManifold<12>>());
            } else {
              camera_manifolds.push_back(std::make_unique<OrthoViewManifold>());
            }
            problem.SetManifold(block, camera_manifolds.back().get());
          }
          break;
      }
    }
    for (TrackIndex t = 0; t < N; ++t) {
      if (adjusted[t]) ordering->AddElementToGroup(state.P.col(t).data(), 0);
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (frame_terms[f] > 0) ordering->AddElementToGroup(camera_block(f), 1);
    }
    // The lens blocks in a group of their own after the cameras': Ceres orders
    // the blocks of a group by address, and two vectors' relative addresses
    // vary with the heap (docs/determinism.md).
    for (std::array<double, 2>& k : state.k) {
      if (!problem.HasParameterBlock(k.data())) continue;
      ordering->AddElementToGroup(k.data(), 2);
      if (options.distortion == DistortionModel::kNone) problem.SetParameterBlockConstant(k.data());
    }
    if (options.distortion == DistortionModel::kPerFrame ||
        options.distortion == DistortionModel::kPerCamera) {
      for (FrameIndex f : options.held_lenses) {
        double* k = state.k[state.lens_block[f]].data();
        if (problem.HasParameterBlock(k)) problem.SetParameterBlockConstant(k);
      }
    }
  }

  // Record 0.
  double initial_cost = 0.0;
  const bool initial_finite =
      own_loop ? ba_internal::EvaluateCost(own_problem, &initial_cost)
               : problem.Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr,
                                  nullptr, nullptr);
  if (!initial_finite || !std::isfinite(initial_cost)) {
    return fail("the cost is not finite at the start");
  }
  summary.initial_cost = summary.final_cost = initial_cost;
  {
    IterationRecord r;
    r.iteration = 0;
    r.cost = initial_cost;
    state.Errors(&r);
    r.time_s = SecondsSince(start);
    summary.history.push_back(r);
  }
  int parameters = 0;
  for (TrackIndex t = 0; t < N; ++t) parameters += adjusted[t] ? 3 : 0;
  if (own_loop) {
    for (const std::vector<int>& free : own_problem.free_entries) parameters += static_cast<int>(free.size());
    if (own_problem.lens_free) {
      for (FrameIndex f = 0; f < F; ++f) {
        if (frame_terms[f] > 0 && (own_problem.lens_held.empty() || !own_problem.lens_held[f])) {
          parameters += 2;
        }
      }
    }
    summary.num_residuals = 2 * static_cast<std::int64_t>(state.terms.size()) +
                            (options.gauge == Gauge::kNormalized ? summary.num_adjusted_frames : 0);
  } else {
    for (FrameIndex f = 0; f < F; ++f) {
      if (frame_terms[f] == 0) continue;
      const double* block = camera_block(f);
      if (!problem.IsParameterBlockConstant(block)) parameters += problem.ParameterBlockTangentSize(block);
    }
    for (const std::array<double, 2>& k : state.k) {
      if (problem.HasParameterBlock(k.data()) && !problem.IsParameterBlockConstant(k.data())) {
        parameters += 2;
      }
    }
    summary.num_residuals = problem.NumResiduals();
  }
  summary.num_parameters = parameters;

  // What the solver changed goes back to pixels, in the frame of the start
  // unless the gauge chose its own.
  auto write_back = [&]() {
    const Mat4& T = conditioning;
    for (FrameIndex f = 0; f < F; ++f) {
      Mat34 M = FromRows(state.m[f]);
      if (conditioned) M = M * T;
      (*cameras)[f] = normalization.DenormalizeCamera(f, M);
      if (lenses != nullptr) {
        (*lenses)[f].k1 = state.k[state.lens_block[f]][0];
        (*lenses)[f].k2 = state.k[state.lens_block[f]][1];
      }
    }
    const Mat4 T_inverse = conditioned ? Mat4(T.fullPivLu().inverse()) : Mat4::Identity();
    for (TrackIndex t = 0; t < N; ++t) {
      if (adjusted[t]) {
        points->col(t) = conditioned ? Vec4((T_inverse * state.P.col(t)).normalized())
                                     : Vec4(state.P.col(t));
      } else if (options.gauge == Gauge::kOrtho && state.P.col(t).allFinite() &&
                 !state.P.col(t).isZero(0.0)) {
        points->col(t) = state.P.col(t);
      }
    }
  };

  const bool stop_at_start =
      options.callback && options.callback(summary.history[0]) == CallbackReturn::kStop;
  if (stop_at_start || options.max_iterations == 0) {
    summary.termination = stop_at_start ? Termination::kUserStopped : Termination::kMaxIterations;
    summary.message = stop_at_start ? "stopped by the callback at the start" : "max_iterations is 0";
  } else {
    const double initial_radius =
        options.initial_trust_region_radius > 0 ? options.initial_trust_region_radius
        : options.gauge == Gauge::kOrtho      ? 1e6
                                              : 1e4;
    // Keeps LM's damping above 1e-10 of diag(JᵀJ): the free gauges leave the
    // normal equations singular along the gauge, and with Ceres' default cap
    // (1e16) the damped system loses positive definiteness near the optimum
    // (failed Cholesky steps, measured with robust losses); the minimal gauge
    // does not notice the cap.
    const double max_radius = 1e10;
    // Either loop leaves the parameters as they end; keep the start to give
    // back on failure.
    const CameraBlocks start_m = state.m;
    const Points4 start_P = state.P;
    const auto solve_start = SteadyNow();
    if (own_loop) {
      ba_internal::SchurLmOptions lm;
      lm.max_iterations = options.max_iterations;
      lm.function_tolerance = options.function_tolerance;
      lm.gradient_tolerance = options.gradient_tolerance;
      lm.parameter_tolerance = options.parameter_tolerance;
      lm.initial_trust_region_radius = initial_radius;
      lm.max_trust_region_radius = max_radius;
      lm.point_iterations = options.embedded_point_iterations;
      lm.callback = [&](int iteration, double cost) {
        IterationRecord r;
        r.iteration = iteration;
        r.cost = cost;
        if (options.record_normalized_cost) state.Errors(&r);
        r.time_s = SecondsSince(start);
        summary.history.push_back(r);
        return !(options.callback && options.callback(r) == CallbackReturn::kStop);
      };
      const ba_internal::SchurLmSummary lm_summary =
          ba_internal::SolveSchurLevenbergMarquardt(lm, &own_problem);
      summary.solver_time_s = SecondsSince(solve_start);
      summary.jacobian_time_s = lm_summary.jacobian_time_s;
      summary.residual_time_s = lm_summary.residual_time_s;
      summary.linear_solver_time_s = lm_summary.linear_solver_time_s;
      summary.linear_solver_iterations = lm_summary.linear_solver_iterations;
      summary.iterations = lm_summary.iterations;
      summary.successful_steps = lm_summary.successful_steps;
      summary.unsuccessful_steps = lm_summary.unsuccessful_steps;
      summary.termination = lm_summary.termination;
      if (summary.termination == Termination::kFailed) {
        state.m = start_m;
        state.P = start_P;
        summary.history.resize(1);
        return fail("psfm's Levenberg–Marquardt failed: " + lm_summary.message);
      }
      summary.final_cost = lm_summary.final_cost;
      summary.message = lm_summary.message;
    } else {
      ceres::Solver::Options solver_options;
      solver_options.minimizer_type = ceres::TRUST_REGION;
      solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
      solver_options.linear_solver_type = CeresSolver(solver);
      if (solver == BundleLinearSolver::kSparseSchur) {
        solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
      }
      if (solver == BundleLinearSolver::kIterativeSchur) {
        solver_options.preconditioner_type =
            options.iterative_preconditioner == IterativePreconditioner::kSchurJacobi
                ? ceres::SCHUR_JACOBI
                : ceres::JACOBI;
      }
      solver_options.linear_solver_ordering = ordering;
      solver_options.num_threads = CeresThreads(options.num_threads, options.deterministic);
      solver_options.max_num_iterations = options.max_iterations;
      solver_options.function_tolerance = options.function_tolerance;
      solver_options.gradient_tolerance = options.gradient_tolerance;
      solver_options.parameter_tolerance = options.parameter_tolerance;
      solver_options.max_solver_time_in_seconds = 1e9;
      solver_options.max_trust_region_radius = max_radius;
      solver_options.initial_trust_region_radius = initial_radius;
      solver_options.logging_type = ceres::SILENT;
      solver_options.minimizer_progress_to_stdout = false;
      // The callback reads the iterate; Ceres keeps it at the best one so far.
      solver_options.update_state_every_iteration = true;
      RecordingCallback recorder(options, state, update_cameras, start, &summary.history);
      solver_options.callbacks.push_back(&recorder);
      std::string invalid;
      if (!solver_options.IsValid(&invalid)) return fail("Ceres options: " + invalid);

      ceres::Solver::Summary ceres_summary;
      ceres::Solve(solver_options, &problem, &ceres_summary);
      summary.solver_time_s = SecondsSince(solve_start);
      summary.ceres_message = ceres_summary.message;
      summary.ceres_report = ceres_summary.FullReport();
      summary.jacobian_time_s = ceres_summary.jacobian_evaluation_time_in_seconds;
      summary.residual_time_s = ceres_summary.residual_evaluation_time_in_seconds;
      summary.linear_solver_time_s = ceres_summary.linear_solver_time_in_seconds;
      for (const ceres::IterationSummary& it : ceres_summary.iterations) {
        summary.linear_solver_iterations += it.linear_solver_iterations;
      }
      summary.iterations = std::max(0, static_cast<int>(ceres_summary.iterations.size()) - 1);
      summary.successful_steps = ceres_summary.num_successful_steps;
      summary.unsuccessful_steps = ceres_summary.num_unsuccessful_steps;
      summary.termination = FromCeres(ceres_summary.termination_type);
      if (recorder.stopped()) summary.termination = Termination::kUserStopped;
      if (summary.termination == Termination::kFailed) {
        state.m = start_m;
        state.P = start_P;
        summary.history.resize(1);
        return fail("Ceres failed: " + ceres_summary.message);
      }
      summary.final_cost = ceres_summary.final_cost;
      update_cameras();
      summary.message = ceres_summary.message;
    }
    if (affine) {
      // A chart stretches as its camera turns away from the anchor: the
      // metric LM used is off by the factor the held entries shrank by.
      for (FrameIndex f = 0; f < F; ++f) {
        if (!charted(f)) continue;
        const double stretch = charts[f].Stretch(state.m[f]);
        if (stretch > 2.0) {
          summary.warnings.push_back(
              {"chart_stretched", "camera " + std::to_string(tracks.frame_info(f).label) +
                                      " turned far from its start: its affine chart is stretched " +
                                      std::to_string(stretch) +
                                      " times; --ortho-chart smooth does not stretch"});
        }
      }
      // Back onto Bartoli's canonical set (the affine plane of the second
      // camera is only tangent to it): a change of frame, so no projection
      // moves.
      std::string refusal;
      if (!to_ortho_frame(summary.reference_frames, &refusal)) {
        summary.warnings.push_back(
            {"ortho_frame_not_restored",
             "the result stays in the affine chart's frame: " + refusal});
      }
    }
    // Ceres runs no callback for the iteration that meets a tolerance.
    const int last = summary.iterations;
    if (summary.history.back().iteration != last) {
      IterationRecord r;
      r.iteration = last;
      r.cost = summary.final_cost;
      r.time_s = SecondsSince(start);
      summary.history.push_back(r);
    }
  }
  IterationRecord& final_record = summary.history.back();
  if (!std::isfinite(final_record.normalized_cost_px)) state.Errors(&final_record);

  write_back();
  summary.final_stats = ReprojectionStats(tracks, *cameras, *points, lenses_in);
  summary.final_normalized_cost_px = summary.final_stats.normalized_cost_px;
  summary.time_s = SecondsSince(start);
  return summary;
}

}  // namespace psfm
