// Pieces of the metric upgrade (include/psfm/metric/self_calibration.h), one
// file per step: absolute_quadric.cc (canonical frame, linear and nonlinear
// estimates of Q*, H), metric_bundle_adjustment.cc, self_calibration.cc (the
// driver, decomposition, critical motion, summary).
#pragma once

#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/metric/self_calibration.h"

namespace psfm::metric_internal {

// The nominal calibration of a frame: principal point (pixels) and the nominal
// focal length w + h; K_n = [f_n 0 cx; 0 f_n cy; 0 0 1].
struct FrameNominal {
  double cx = 0, cy = 0, fn = 1;
  Mat3 K() const;
};

// P_i T / s_i with K_n⁻¹ applied, balanced: every camera of unit Frobenius
// norm and Σ C_iᵀ C_i = I (alternating, up to `iterations` rounds). Returns T
// (4 × 4) with C_i ∝ K_n,i⁻¹ P_i T.
Mat4 CanonicalFrame(const Cameras& normalized_cameras, Cameras* canonical, int iterations = 50);

// Pollefeys' weighted linear equations on ω*_i = C_i Q C_iᵀ, reweighted by
// ν_i = |ω*_i,33|. Returns Q (symmetric, unit Frobenius norm, sign chosen so
// that Σ ν_i > 0). null_ratio: σ10 / σ9 of the unweighted hard equations
// (skew, principal point, aspect) at the final weights.
Mat4 LinearAbsoluteQuadric(const Cameras& canonical, int reweighting_iterations,
                           double* null_ratio);

// A (4 × 3) with A Aᵀ the closest rank-3 PSD matrix to Q (eigenvalues: the
// three largest kept, negatives clamped to 1e-6 of the largest). False when Q
// has no positive eigenvalue.
bool QuadricFactor(const Mat4& Q, Eigen::Matrix<double, 4, 3>* A, std::string* why);

// H = [A | n], n the unit normal of A's column space: Q* = H diag(1,1,1,0) Hᵀ.
Mat4 UpgradeFromFactor(const Eigen::Matrix<double, 4, 3>& A);

struct PriorSigmas {
  double skew, aspect, principal_point, focal_log;
};

// Nonlinear refinement of A on the prior residuals of every frame (in the
// normalized coordinates of K_n: skew ratio, aspect − 1, principal point / f_n,
// log focal), with a shared focal length (tight residuals to one log f) when
// `shared`. Returns false (A untouched) when Ceres fails. *cost: Ceres' final cost.
bool RefineQuadric(const Cameras& canonical, const std::vector<FrameNominal>& nominal,
                   const PriorSigmas& sigmas, bool shared, Eigen::Matrix<double, 4, 3>* A,
                   double* cost, std::string* why);

// K R = M (RQ), K with a positive diagonal and K33 = 1; M must have det > 0.
void DecomposeCamera(const Mat34& P, MetricCamera* camera);

struct MetricBundleResult {
  bool ok = false;
  std::string message;
  double initial_cost = 0, final_cost = 0;  // Ceres' ½ Σ ρ, priors included
  double final_data_cost = 0;               // ½ Σ ρ(‖r‖²) of the reprojection residuals
  std::int64_t num_observations = 0;        // adjusted
  int num_parameters = 0;
  std::vector<IterationRecord> history;
  int iterations = 0;
  bool stopped = false;  // the callback asked to stop
  std::vector<RadialDistortion> lenses;  // with settings.lenses: as fitted
};

struct MetricBundleSettings {
  PriorSigmas sigmas;
  // Per frame, the group whose one focal length it shares (started at the
  // median of the group's); empty: a focal length per frame.
  std::vector<int> focal_group;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 1.0;
  int max_iterations = 100;
  int num_threads = 1;
  // Lenses the tracks were seen through (null: pinhole), and which of their
  // parameters move (MetricUpgradeOptions::distortion, held_lenses).
  const std::vector<RadialDistortion>* lenses = nullptr;
  DistortionModel distortion = DistortionModel::kNone;
  std::vector<FrameIndex> held_lenses;
};

// Adjusts cameras (K, R, t) and points (finite columns seen in >= 2 frames)
// with the priors of `settings.sigmas` around `nominal`. The gauge: the pose
// of frame 0 is held, and the distance to the centre farthest from it.
MetricBundleResult MetricBundleAdjust(const Tracks& tracks, const std::vector<FrameNominal>& nominal,
                                      const MetricBundleSettings& settings,
                                      const IterationCallback& callback,
                                      std::vector<MetricCamera>* cameras, Points3* points);

}  // namespace psfm::metric_internal
