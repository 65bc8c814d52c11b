#include "psfm/initialization/pose_initialization.h"

#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/Cholesky>
#include <ceres/ceres.h>

#include "psfm/ba/ceres_solver_options.h"
#include "psfm/core/check.h"
#include "psfm/core/parallel.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/normalization.h"

namespace psfm {

bool PoseInitializationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "PoseInitializationOptions: ");
  if (eta_schedule.empty()) return fail("eta_schedule must not be empty");
  for (std::size_t k = 0; k < eta_schedule.size(); ++k) {
    const double eta = eta_schedule[k];
    if (!(eta > 0.0 && eta < 1.0)) return fail("every eta must be in (0, 1)");
    if (k > 0 && !(eta > eta_schedule[k - 1])) return fail("eta_schedule must increase");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(function_tolerance >= 0 && gradient_tolerance >= 0 && parameter_tolerance >= 0)) {
    return fail("tolerances must be >= 0");
  }
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (max_starts < 1) return fail("max_starts must be >= 1");
  return true;
}

namespace {

// Standard normal draws that std::normal_distribution would not give alike
// on every standard library: mt19937_64 (fixed by the standard) through a
// Box–Muller of our own.
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    const double u2 = static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::mt19937_64 rng_;
};

}  // namespace

Points4 DrawRandomPoints(int num_points, std::uint64_t seed) {
  Gaussian gaussian(seed);
  Points4 points(4, num_points);
  for (int j = 0; j < num_points; ++j) {
    for (int k = 0; k < 4; ++k) points(k, j) = gaussian();
  }
  return points;
}

Cameras DrawRandomCameras(const Tracks& tracks, std::uint64_t seed) {
  Gaussian gaussian(seed);
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  Cameras cameras(tracks.num_frames());
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    Mat34 M;
    for (int k = 0; k < 12; ++k) M.data()[k] = gaussian();
    cameras[f] = normalization.DenormalizeCamera(f, M);
  }
  return cameras;
}

std::string PoseInitializationSummary::BriefReport() const {
  std::ostringstream out;
  out << "pOSE initialization: " << ToString(termination) << ", " << iterations
      << " iterations over " << (history.empty() ? 0 : history.size() - 1) << " values of eta";
  out << ResultTail();
  return out.str();
}

namespace {

struct TrackObservation {
  FrameIndex frame;
  double u, v;  // normalized coordinates
};

// The rows of one track's pOSE residual, A x + c, for cameras m (row-major
// 12-vectors) and weights a = √η, b = √(1 − η).
void TrackSystem(const std::vector<TrackObservation>& obs, const double* const* m, double a,
                 double b, MatX* A, VecX* c) {
  const Eigen::Index k = static_cast<Eigen::Index>(obs.size());
  A->resize(4 * k, 3);
  c->resize(4 * k);
  for (Eigen::Index i = 0; i < k; ++i) {
    const double* p = m[i];
    const double u = obs[static_cast<std::size_t>(i)].u, v = obs[static_cast<std::size_t>(i)].v;
    for (int d = 0; d < 3; ++d) {
      (*A)(4 * i, d) = a * (p[d] - u * p[8 + d]);
      (*A)(4 * i + 1, d) = a * (p[4 + d] - v * p[8 + d]);
      (*A)(4 * i + 2, d) = b * p[d];
      (*A)(4 * i + 3, d) = b * p[4 + d];
    }
    (*c)(4 * i) = a * (p[3] - u * p[11]);
    (*c)(4 * i + 1) = a * (p[7] - v * p[11]);
    (*c)(4 * i + 2) = b * (p[3] - u);
    (*c)(4 * i + 3) = b * (p[7] - v);
  }
}

// x minimizing ‖A x + c‖². Without `ridge`, false when A does not determine
// it, which makes it a barrier: LM does not take a step that would leave a
// point undetermined. The pOSE cost can fall toward such configurations, and
// LM then ends pressed against the barrier, where the next η's solve cannot
// start; that solve runs with a ridge of 1e-12 of AᵀA's trace instead, which
// lets the iterate through. (A ridge throughout reached the best optimum of
// the trimmed dinosaur from 3 of 12 random starts, the barrier from most.)
bool SolvePoint(const MatX& A, const VecX& c, bool ridge, Eigen::LDLT<Mat3>* ldlt, Vec3* x) {
  Mat3 AtA = A.transpose() * A;
  const double trace = AtA.trace();
  if (!(trace > 0.0) || !std::isfinite(trace)) return false;
  if (ridge) AtA.diagonal().array() += 1e-12 * trace;
  ldlt->compute(AtA);
  if (ldlt->info() != Eigen::Success) return false;
  if (!ridge && !(ldlt->vectorD().minCoeff() > 1e-14 * trace)) return false;
  *x = -ldlt->solve(A.transpose() * c);
  return x->allFinite();
}

// One track's reduced residual: its point eliminated. Parameter blocks: the
// cameras of its observations, in order.
class ReducedTrackCost final : public ceres::DynamicCostFunction {
 public:
  ReducedTrackCost(std::vector<TrackObservation> obs, const double* eta, const bool* ridge)
      : obs_(std::move(obs)), eta_(eta), ridge_(ridge) {
    for (std::size_t k = 0; k < obs_.size(); ++k) AddParameterBlock(12);
    SetNumResiduals(static_cast<int>(4 * obs_.size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double a = std::sqrt(*eta_), b = std::sqrt(1.0 - *eta_);
    MatX A;
    VecX c;
    TrackSystem(obs_, parameters, a, b, &A, &c);
    Eigen::LDLT<Mat3> ldlt;
    Vec3 x;
    if (!SolvePoint(A, c, *ridge_, &ldlt, &x)) return false;
    const Eigen::Index rows = A.rows();
    Eigen::Map<VecX>(residuals, rows) = A * x + c;
    if (jacobians == nullptr) return true;
    // Kaufman: J_i = (I − A (AᵀA)⁻¹ Aᵀ) G_i, G_i the derivative at fixed x,
    // non-zero only in camera i's four rows.
    const Vec4 X(x(0), x(1), x(2), 1.0);
    for (std::size_t i = 0; i < obs_.size(); ++i) {
      if (jacobians[i] == nullptr) continue;
      const Eigen::Index r = 4 * static_cast<Eigen::Index>(i);
      Eigen::Matrix<double, 4, 12> Gi = Eigen::Matrix<double, 4, 12>::Zero();
      Gi.block<1, 4>(0, 0) = a * X.transpose();
      Gi.block<1, 4>(0, 8) = -a * obs_[i].u * X.transpose();
      Gi.block<1, 4>(1, 4) = a * X.transpose();
      Gi.block<1, 4>(1, 8) = -a * obs_[i].v * X.transpose();
      Gi.block<1, 4>(2, 0) = b * X.transpose();
      Gi.block<1, 4>(3, 4) = b * X.transpose();
      // Aᵀ G_i touches only A's four rows of camera i.
      const Eigen::Matrix<double, 3, 12> AtG = A.middleRows<4>(r).transpose() * Gi;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 12, Eigen::RowMajor>> J(jacobians[i], rows, 12);
      J.noalias() = -A * ldlt.solve(AtG);
      J.middleRows<4>(r) += Gi;
    }
    return true;
  }

  // The point for the current cameras (NaN when not determined).
  Vec4 Point(const double* const* cameras) const {
    MatX A;
    VecX c;
    TrackSystem(obs_, cameras, std::sqrt(*eta_), std::sqrt(1.0 - *eta_), &A, &c);
    Eigen::LDLT<Mat3> ldlt;
    Vec3 x;
    if (!SolvePoint(A, c, *ridge_, &ldlt, &x)) {
      return Vec4::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    return Vec4(x(0), x(1), x(2), 1.0);
  }

 private:
  std::vector<TrackObservation> obs_;
  const double* eta_;  // the schedule's current η, owned by the caller
  const bool* ridge_;  // see SolvePoint, owned by the caller
};


// One run of the schedule from `cameras`.
PoseInitializationSummary RunPoseSchedule(const PoseInitializationOptions& options,
                                          const Tracks& tracks, Cameras* cameras, Points4* points) {
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  PSFM_CHECK_MSG(static_cast<int>(cameras->size()) == F,
                 cameras->size() << " cameras for " << F << " frames");
  const auto start = SteadyNow();
  PoseInitializationSummary summary;
  auto fail = EarlyExit(&summary, start);
  for (FrameIndex f = 0; f < F; ++f) {
    if (!(*cameras)[f].allFinite()) {
      return fail("the start camera of frame " + std::to_string(tracks.frame_info(f).label) +
                  " is not finite");
    }
  }

  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  std::vector<std::array<double, 12>> m(static_cast<std::size_t>(F));
  for (FrameIndex f = 0; f < F; ++f) {
    Mat34 M = normalization.NormalizeCamera(f, (*cameras)[f]);
    M /= M.norm() > 0 ? M.norm() : 1.0;
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 4; ++col) m[f][4 * r + col] = M(r, col);
    }
  }

  double eta = options.eta_schedule.front();
  bool ridge = false;
  ceres::Problem problem;
  std::vector<const ReducedTrackCost*> costs(static_cast<std::size_t>(N), nullptr);
  std::vector<std::vector<double*>> blocks(static_cast<std::size_t>(N));
  for (TrackIndex t = 0; t < N; ++t) {
    if (tracks.track_length(t) < 2) continue;
    std::vector<TrackObservation> obs;
    for (std::int32_t k : tracks.track_observations(t)) {
      const Observation& o = tracks.observation(k);
      const Vec2 p = normalization.NormalizePoint(o.frame, Vec2(o.x, o.y));
      obs.push_back({o.frame, p.x(), p.y()});
      blocks[t].push_back(m[o.frame].data());
    }
    auto* cost = new ReducedTrackCost(std::move(obs), &eta, &ridge);
    costs[t] = cost;
    problem.AddResidualBlock(cost, nullptr, blocks[t]);
  }

  auto to_pixels = [&]() {
    for (FrameIndex f = 0; f < F; ++f) {
      Mat34 M;
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 4; ++col) M(r, col) = m[f][4 * r + col];
      }
      (*cameras)[f] = normalization.DenormalizeCamera(f, M);
    }
    *points = Points4::Constant(4, N, std::numeric_limits<double>::quiet_NaN());
    summary.tracks_without_point = 0;
    for (TrackIndex t = 0; t < N; ++t) {
      if (costs[t]) points->col(t) = costs[t]->Point(blocks[t].data());
      summary.tracks_without_point += !points->col(t).allFinite();
    }
  };
  auto record = [&](int k, double cost) {
    to_pixels();
    IterationRecord r;
    r.iteration = k;
    r.cost = cost;
    r.SetErrors(ReprojectionStats(tracks, *cameras, *points));
    r.time_s = SecondsSince(start);
    summary.history.push_back(r);
    return options.callback ? options.callback(r) : CallbackReturn::kContinue;
  };

  ceres::Solver::Options solver = CeresSolverOptions(options);
  // The reduced problem has cameras only; their normal matrix couples the
  // cameras that share tracks: sparse.
  solver.linear_solver_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
          ? ceres::SPARSE_NORMAL_CHOLESKY
          : ceres::DENSE_QR;
  summary.termination = Termination::kConverged;
  if (record(0, std::numeric_limits<double>::quiet_NaN()) == CallbackReturn::kStop) {
    summary.termination = Termination::kUserStopped;
  }
  for (std::size_t k = 0; k < options.eta_schedule.size() &&
                          summary.termination != Termination::kUserStopped;
       ++k) {
    eta = options.eta_schedule[k];
    ceres::Solver::Summary s;
    ridge = false;
    ceres::Solve(solver, &problem, &s);
    if (s.termination_type == ceres::FAILURE) {
      // The cameras sit at the barrier (a point undetermined at this η): this
      // solve with the ridge (see SolvePoint).
      ridge = true;
      ++summary.ridge_solves;
      ceres::Solve(solver, &problem, &s);
      ridge = false;
      if (s.termination_type == ceres::FAILURE) {
        to_pixels();
        return fail("the pOSE solve at eta " + std::to_string(eta) + " failed: " + s.message);
      }
    }
    summary.iterations += static_cast<int>(s.iterations.size()) - 1;
    if (s.termination_type == ceres::NO_CONVERGENCE) summary.termination = Termination::kMaxIterations;
    if (record(static_cast<int>(k) + 1, s.final_cost) == CallbackReturn::kStop) {
      summary.termination = Termination::kUserStopped;
    }
  }
  summary.time_s = SecondsSince(start);
  return summary;
}

}  // namespace

PoseInitializationSummary RunPoseInitialization(const PoseInitializationOptions& options,
                                                const Tracks& tracks, Cameras* cameras,
                                                Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  PoseInitializationSummary best;
  Cameras best_cameras;
  Points4 best_points;
  double best_cost = std::numeric_limits<double>::infinity();
  int iterations = 0, repeats = 0, starts = 0;
  for (int k = 0; k < options.max_starts; ++k) {
    Cameras c = k == 0 ? *cameras : DrawRandomCameras(tracks, options.seed + static_cast<std::uint64_t>(k));
    Points4 p;
    PoseInitializationSummary s = RunPoseSchedule(options, tracks, &c, &p);
    ++starts;
    iterations += s.iterations;
    const double cost = s.history.empty() ? std::numeric_limits<double>::infinity()
                                          : s.history.back().normalized_cost_px;
    const bool usable = s.IsSolutionUsable() && std::isfinite(cost);
    if (usable && std::abs(cost - best_cost) <= 1e-6 * best_cost) ++repeats;
    if ((usable && cost < best_cost * (1 - 1e-6)) || (k == 0 && !usable)) {
      if (usable) {
        best_cost = cost;
        repeats = 1;
      }
      best = s;
      best.best_start = k;
      best_cameras = c;
      best_points = p;
    }
    if (s.termination == Termination::kUserStopped) break;
    if (options.stop_when_repeated && repeats >= 2) break;
  }
  best.iterations = iterations;
  best.starts = starts;
  best.time_s = SecondsSince(start);
  if (best.IsSolutionUsable() || !best_cameras.empty()) {
    *cameras = best_cameras;
    *points = best_points;
  }
  return best;
}

}  // namespace psfm
