#include "psfm/factorization/projective_factorization.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/factorization/epipolar_depths.h"
#include "psfm/geometry/normalization.h"
#include "psfm/kernels/convergent_depth_step.h"
#include "psfm/linalg/low_rank.h"

namespace psfm {

const char* ToString(InitialDepths depths) { return EnumToName(depths); }

bool ParseInitialDepths(const std::string& name, InitialDepths* depths) {
  return ParseEnumName(name, depths);
}

bool ProjectiveFactorizationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "ProjectiveFactorizationOptions: ");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(function_tolerance >= 0)) return fail("function_tolerance must be >= 0");
  if (initial_depths == InitialDepths::kGiven && given_depths.size() == 0) {
    return fail("initial_depths is kGiven but given_depths is empty");
  }
  if (initial_depths == InitialDepths::kGiven && !given_depths.allFinite()) {
    return fail("given_depths has non-finite entries");
  }
  return trivial.Check(why);
}

std::string ProjectiveFactorizationSummary::BriefReport() const {
  std::ostringstream out;
  out << method << ": " << ToString(termination) << " after " << iterations << " iterations, E "
      << initial_cost << " -> " << final_cost;
  out << ResultTail();
  return out.str();
}

namespace {

enum class Variant { kSturmTriggs, kConvergent };


// The pieces both variants work on: normalized image points p_ij = (x, y, 1)
// in a 3m x n matrix, their norms, and the depth matrix Z (m x n). The scaled
// data matrix I has blocks z_ij p_ij.
class FactorizationState {
 public:
  FactorizationState(const Tracks& tracks, const HartleyNormalization& normalization)
      : m_(tracks.num_frames()), n_(tracks.num_tracks()), p_(3 * m_, n_), norms_(m_, n_) {
    const Tracks normalized = normalization.Apply(tracks);
    for (const Observation& o : normalized.observations()) {
      p_.block<3, 1>(3 * o.frame, o.track) = Vec3(o.x, o.y, 1.0);
      norms_(o.frame, o.track) = std::sqrt(o.x * o.x + o.y * o.y + 1.0);
    }
  }

  int m() const { return m_; }
  int n() const { return n_; }
  MatX& depths() { return z_; }
  const MatX& depths() const { return z_; }
  Vec3 point(int i, int j) const { return p_.block<3, 1>(3 * i, j); }
  double norm(int i, int j) const { return norms_(i, j); }
  auto norms_col(int j) const { return norms_.col(j); }

  // Energy of frame i's rows (axis 0) or point j's column (axis 1) of I.
  void NormalizeRows() {
    for (int i = 0; i < m_; ++i) {
      const double e = (z_.row(i).cwiseProduct(norms_.row(i))).norm();
      if (e > 0) z_.row(i) /= e;
    }
  }
  void NormalizeColumns() {
    for (int j = 0; j < n_; ++j) {
      const double e = (z_.col(j).cwiseProduct(norms_.col(j))).norm();
      if (e > 0) z_.col(j) /= e;
    }
  }
  MatX ScaledData() const {
    MatX I(3 * m_, n_);
    for (int j = 0; j < n_; ++j)
      for (int i = 0; i < m_; ++i) I.block<3, 1>(3 * i, j) = z_(i, j) * p_.block<3, 1>(3 * i, j);
    return I;
  }
  // |z_ij| |p_ij|: the block norms of I, for collapse detection.
  MatX WeightedDepths() const { return z_.cwiseAbs().cwiseProduct(norms_); }

  void set_depths(MatX z) { z_ = std::move(z); }

 private:
  int m_, n_;
  MatX p_;
  MatX norms_;
  MatX z_;
};

class RankFour {
 public:
  explicit RankFour(RankSolver solver) : solver_(solver), subspace_(4) {}
  const TruncatedSvd& Compute(const MatX& I) {
    ++calls_;
    if (solver_ == RankSolver::kFullSvd) {
      full_ = BestRankApproximation(I, 4);
      return full_;
    }
    const TruncatedSvd& r = subspace_.Compute(I);
    sweeps_ += subspace_.last_sweeps();
    return r;
  }
  int fallbacks() const { return static_cast<int>(subspace_.total_fallbacks()); }
  double mean_sweeps() const { return calls_ ? static_cast<double>(sweeps_) / calls_ : 0.0; }

 private:
  RankSolver solver_;
  SubspaceRankApproximation subspace_;
  TruncatedSvd full_;
  long long calls_ = 0, sweeps_ = 0;
};

Cameras NormalizedCameras(const MatX& M, int m) {
  Cameras cameras(m);
  for (int i = 0; i < m; ++i) cameras[i] = M.block<3, 4>(3 * i, 0);
  return cameras;
}

ProjectiveFactorizationSummary Run(Variant variant, const ProjectiveFactorizationOptions& options,
                                   const Tracks& tracks, Cameras* cameras, Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  ProjectiveFactorizationSummary summary;
  summary.method = variant == Variant::kSturmTriggs ? "sturm-triggs" : "factorization";
  summary.initial_depths = options.initial_depths;
  const int m = tracks.num_frames(), n = tracks.num_tracks();

  if (m < 2 || n < 6) {
    summary.message = "needs at least 2 frames and 6 tracks, the input has " + std::to_string(m) +
                      " and " + std::to_string(n);
    return summary;
  }
  if (!tracks.complete()) {
    std::ostringstream out;
    out << "the factorization methods need every track in every frame, but "
        << tracks.CompleteTracks().size() << " of " << n << " tracks are complete ("
        << 100.0 * tracks.missing_fraction()
        << " % of the data is missing); use the default route (--method auto) or the bilinear method (--method bilinear), which "
           "handles missing data";
    summary.message = out.str();
    return summary;
  }

  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  FactorizationState state(tracks, normalization);
  switch (options.initial_depths) {
    case InitialDepths::kUnit: state.set_depths(MatX::Ones(m, n)); break;
    case InitialDepths::kGiven:
      PSFM_CHECK_MSG(options.given_depths.rows() == m && options.given_depths.cols() == n,
                     "given_depths is " << options.given_depths.rows() << " x "
                                        << options.given_depths.cols() << ", the data " << m
                                        << " x " << n);
      state.set_depths(options.given_depths);
      break;
    case InitialDepths::kEpipolar: {
      Result<MatX> z = EpipolarDepths(normalization.Apply(tracks));
      if (z.ok()) {
        state.set_depths(*z);
      } else {
        summary.warnings.push_back(
            {"epipolar_depths_failed", z.status().message() + "; started from unit depths"});
        state.set_depths(MatX::Ones(m, n));
      }
      break;
    }
  }
  if (variant == Variant::kSturmTriggs) state.NormalizeRows();
  state.NormalizeColumns();

  RankFour rank(options.rank_solver);
  MatX I = state.ScaledData();
  TruncatedSvd svd = rank.Compute(I);
  // E = |I - U Uᵀ I|², formed explicitly: |I|² - Σσ² would lose everything
  // below 1e-16 |I|² to cancellation, and noise-free data goes far below that.
  auto rank_step_cost = [](const MatX& data, const TruncatedSvd& s) {
    return (data - s.U * (s.U.transpose() * data)).squaredNorm();
  };
  double cost = rank_step_cost(I, svd);
  if (variant == Variant::kConvergent) summary.rank_step_costs.push_back(cost);
  MatX M = svd.Left();                                       // 3m x 4, normalized coordinates
  Points4 P = svd.Right();                                   // 4 x n

  CollapseWatch collapse_watch(options.trivial);
  auto record = [&](int iteration, bool with_errors) {
    IterationRecord r;
    r.iteration = iteration;
    r.cost = cost;
    const Cameras normalized_cameras = NormalizedCameras(M, m);
    Cameras pixel_cameras;
    if (with_errors || options.observer) {
      pixel_cameras = normalization.DenormalizeCameras(normalized_cameras);
    }
    if (with_errors) r.SetErrors(ReprojectionStats(tracks, pixel_cameras, P));
    r.time_s = SecondsSince(start);
    summary.history.push_back(r);
    if (options.observer) options.observer(r, pixel_cameras, P);
    const CollapseMeasures collapse = MeasureCollapse(state.WeightedDepths(), normalized_cameras);
    collapse_watch.Observe(iteration, collapse, &summary.warnings);
    summary.collapse = collapse;
    return options.callback ? options.callback(r) : CallbackReturn::kContinue;
  };

  summary.initial_cost = cost;
  bool stopped = record(0, true) == CallbackReturn::kStop;
  summary.termination = stopped ? Termination::kUserStopped : Termination::kMaxIterations;
  for (int k = 1; k <= options.max_iterations && !stopped; ++k) {
    const double previous = cost;
    if (variant == Variant::kSturmTriggs) {
      // (c) of the previous round: depths by least squares against M P.
      const MatX SV = svd.singular_values.asDiagonal() * svd.V.transpose();  // 4 x n
      MatX& z = state.depths();
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < m; ++i) {
          const Vec3 predicted = svd.U.block<3, 4>(3 * i, 0) * SV.col(j);
          const double pn = state.norm(i, j);
          z(i, j) = state.point(i, j).dot(predicted) / (pn * pn);
        }
      }
      // (a) renormalize, (b) rank 4.
      state.NormalizeRows();
      state.NormalizeColumns();
      I = state.ScaledData();
      svd = rank.Compute(I);
      cost = rank_step_cost(I, svd);
      M = svd.Left();
      P = svd.Right();
    } else {
      if (k > 1) {  // (a) rank 4 of the updated data (iteration 1's is the start's)
        I = state.ScaledData();
        svd = rank.Compute(I);
        summary.rank_step_costs.push_back(rank_step_cost(I, svd));
        M = svd.Left();
      }
      // (b) per point, the largest generalized eigenpair (kernels/convergent_depth_step.h).
      const VecX inv_sqrt_s = svd.singular_values.cwiseSqrt().cwiseInverse();
      MatX& z = state.depths();
      double total = 0.0;
      Eigen::Matrix<double, 4, Eigen::Dynamic> A(4, m);
      VecX norms(m);
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < m; ++i) {
          norms(i) = state.norm(i, j);
          A.col(i) = svd.U.block<3, 4>(3 * i, 0).transpose() * (state.point(i, j) / norms(i));
        }
        const ConvergentDepthStep<double> step = SolveConvergentDepthStep(A, norms);
        if (step.eigenvalue > 0) {
          z.col(j) = step.depths;
          // P_j = M† d_j = S^{-1/2} Uᵀ d_j = S^{-1/2} A w = S^{-1/2} √λ v (signed like w).
          P.col(j) = std::sqrt(step.eigenvalue) * inv_sqrt_s.cwiseProduct(step.direction);
        }
        // E_j = |d_j - U Uᵀ d_j|² explicitly (1 - λ cancels like the rank step's E).
        const Vec4 projection = A * z.col(j).cwiseProduct(state.norms_col(j));
        for (int i = 0; i < m; ++i) {
          const Vec3 d = z(i, j) * state.point(i, j);
          total += (d - svd.U.block<3, 4>(3 * i, 0) * projection).squaredNorm();
        }
      }
      cost = total;
    }
    summary.iterations = k;
    const bool last = k == options.max_iterations;
    const bool converged = std::abs(previous - cost) <= options.function_tolerance * previous;
    stopped = record(k, options.record_reprojection_errors || last || converged) ==
              CallbackReturn::kStop;
    if (stopped) {
      summary.termination = Termination::kUserStopped;
    } else if (converged) {
      summary.termination = Termination::kConverged;
      break;
    }
  }
  if (stopped) summary.termination = Termination::kUserStopped;
  // The last record carries errors even when the per-iteration ones were skipped.
  if (!std::isfinite(summary.history.back().mean_error_px)) {
    summary.history.back().SetErrors(
        ReprojectionStats(tracks, normalization.DenormalizeCameras(NormalizedCameras(M, m)), P));
  }

  *cameras = normalization.DenormalizeCameras(NormalizedCameras(M, m));
  *points = P;
  summary.final_cost = cost;
  summary.depths = state.depths();
  summary.rank_fallbacks = rank.fallbacks();
  summary.mean_rank_sweeps = rank.mean_sweeps();
  if (summary.collapse.collapsed(options.trivial)) {
    summary.message = "ended at or near a trivial solution: " + summary.collapse.Describe(options.trivial);
  }
  summary.time_s = SecondsSince(start);
  return summary;
}

}  // namespace

ProjectiveFactorizationSummary RunSturmTriggs(const ProjectiveFactorizationOptions& options,
                                              const Tracks& tracks, Cameras* cameras,
                                              Points4* points) {
  return Run(Variant::kSturmTriggs, options, tracks, cameras, points);
}

ProjectiveFactorizationSummary RunConvergentFactorization(
    const ProjectiveFactorizationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points) {
  return Run(Variant::kConvergent, options, tracks, cameras, points);
}

}  // namespace psfm
