// The metric upgrade (self-calibration) of a projective reconstruction, under
// the assumptions that hold for most real cameras: zero skew, square pixels,
// principal point near the image centre, and (where the sequence allows it) one
// focal length for every frame. Four steps (docs/metric_upgrade.md):
//
//  1. a linear estimate of the absolute dual quadric Q* from the weighted
//     linear equations of Pollefeys et al. on ω*_i = P̃_i Q* P̃_iᵀ, with P̃_i the
//     camera normalized by a nominal K (focal width + height, principal point at
//     the centre), iteratively reweighted; rank 3 and positive semidefiniteness
//     enforced; H from its eigen-decomposition; the mirror ambiguity fixed by
//     cheirality;
//  2. a nonlinear refinement of Q* (as A Aᵀ, A 4 × 3) on the prior residuals;
//  3. a metric bundle adjustment on Ceres over K (focal length shared or per
//     frame, aspect, skew and principal point, with the assumptions as priors),
//     R (angle-axis), t and the 3D points, reprojection residuals in pixels;
//  4. how well the assumptions hold afterwards, and whether the motion is
//     (near) critical: rotations about a single axis (a turntable) or no
//     rotation at all leave a family of solutions.
//
// The result does not depend on the projective frame of the input: the input
// is first brought to a canonical frame (cameras of unit norm whose stacked
// columns are orthonormal), in which every step is invariant.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/error_stats.h"
#include "psfm/core/iteration.h"
#include "psfm/core/lens.h"
#include "psfm/core/robust_loss.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// kAuto: both models are adjusted, and the shared focal length is kept unless
// the per-frame model lowers the cost by more than BIC's penalty for its F − 1
// extra parameters: 2 ΔC / σ̂² > (F − 1) log(2p), with ΔC the drop in the
// bundle adjustment's total cost (½ Σ ρ(‖r‖²) plus the priors, px²), σ̂² the
// per-coordinate residual variance of the per-frame model (Σ ρ over its
// degrees of freedom) and p the number of observations.
//
// kPerCamera: frames of one input camera (FrameInfo::camera_id, COLMAP's
// camera_id) share a focal length, the others have their own. kAuto, when the
// input's camera ids group the frames (some share one, not all do), tests
// that model instead of one shared focal length against per frame (F − G more
// parameters for G cameras).
enum class FocalLengthModel { kAuto, kShared, kPerFrame, kPerCamera };
// "auto", "shared", "per-frame", "per-camera".
const char* ToString(FocalLengthModel model);
bool ParseFocalLengthModel(const std::string& name, FocalLengthModel* model);
PSFM_ENUM_NAMES(FocalLengthModel, {FocalLengthModel::kAuto, "auto"},
                {FocalLengthModel::kShared, "shared"}, {FocalLengthModel::kPerFrame, "per-frame"},
                {FocalLengthModel::kPerCamera, "per-camera"});

struct MetricUpgradeOptions {
  FocalLengthModel focal_length = FocalLengthModel::kAuto;
  // Optional, per frame {width, height} in pixels (empty, or one per frame).
  // The principal-point prior is the image centre ((w − 1) / 2, (h − 1) / 2:
  // the top-left pixel centre is (0, 0), docs/conventions.md) of these sizes;
  // when empty, of the frame's FrameInfo size if known; else the centre of the
  // bounding box of the frame's observations, with the box's width + height as
  // the nominal focal length.
  std::vector<std::array<int, 2>> image_sizes;
  int max_iterations = 100;  // metric bundle adjustment (per model run)
  int num_threads = 1;
  // false: Ceres also gets num_threads (faster on large problems, results
  // no longer identical across thread counts; CeresThreads in core/parallel.h).
  bool deterministic = true;
  // Called with every record of the metric bundle adjustment (record 0 first);
  // kStop ends it with its current iterate, skips kAuto's second model, and
  // sets MetricUpgradeSummary::user_stopped.
  IterationCallback callback;

  // Priors, as standard deviations; a prior residual r / σ weighs like one
  // pixel of reprojection error (the bundle adjustment's cost is in px²).
  double skew_sigma = 0.01;              // of s / f (K12 / K11)
  double aspect_sigma = 0.02;            // of K22 / K11 − 1
  double principal_point_sigma = 0.03;   // of the offset from the centre, in units of w + h
  double focal_length_log_sigma = 1.5;   // of log(f / (w + h)): a very weak prior
  // The loss on the metric bundle adjustment's reprojection residuals
  // (ba/bundle_adjustment.h's definitions). Huber by default: along a
  // near-critical family the data barely hold the metric frame, and a few
  // gross errors pull it along as hard as the priors do (the Oxford house:
  // 5.0 % centre error in least squares, 4.6 % with Huber;
  // docs/metric_upgrade.md). Inliers cost what they cost in least squares.
  RobustLoss loss = RobustLoss::kHuber;
  // Its scale a in pixels; 0: loss_sigma_multiple · σ̂, σ̂ the robust noise of
  // the projective input's errors (RobustNoiseSigma, eval/reprojection.h),
  // and at least 0.01 px.
  double loss_scale_px = 0.0;
  double loss_sigma_multiple = 3.0;
  // Linear step: iterations of Pollefeys' reweighting (ν = ω*_33).
  int linear_reweighting_iterations = 3;

  // Warnings. "priors_violated" when, after the bundle adjustment, some frame
  // has |s / f| > max_skew_warning, |K22 / K11 − 1| > max_aspect_warning or a
  // principal point more than max_principal_point_warning · (w + h) off centre.
  double max_skew_warning = 0.01;
  double max_aspect_warning = 0.02;
  double max_principal_point_warning = 0.1;
  // "near_critical_motion" when critical_motion_score (MetricUpgradeSummary)
  // is below this.
  double critical_motion_threshold = 0.1;
  // ... or (4 frames or more) when centre_planarity is below this; or, when
  // the upgrade fails (below), below failed_centre_planarity_threshold: the
  // failure is then the evidence that the nearly coplanar centres of, say, a
  // turntable leave the metric frame undetermined. (Nearly coplanar centres
  // alone are common and harmless: a general synthetic motion reads 0.031.)
  double centre_planarity_threshold = 0.02;
  double failed_centre_planarity_threshold = 0.05;
  // The upgrade fails (success = false, the projective result is kept) when
  // fewer than this fraction of the observations end in front of their
  // camera, or when the metric bundle adjustment ends above max_cost_growth
  // times the projective normalized cost, both under the loss
  // (sqrt(Σ ρ(e²) / 2n)).
  double min_points_in_front = 0.9;
  double max_cost_growth = 1.25;

  // Lenses (issue "Real lenses", docs/distortion.md): one per frame, which the
  // tracks given to UpgradeToMetric were seen through; empty: pinhole cameras.
  // The self-calibration and the candidates then work on the tracks
  // undistorted by them, and the metric bundle adjustment fits `distortion`'s
  // parameters of them (kNone: held; kShared: one k1, k2) to the tracks as
  // given, except the lenses of held_lenses. Errors are in the given pixels;
  // MetricReconstruction::lenses has the result.
  std::vector<RadialDistortion> lenses;
  DistortionModel distortion = DistortionModel::kNone;
  std::vector<FrameIndex> held_lenses;

  bool Check(std::string* why) const;
};

// P ~ K [R | t], R world-to-camera, det R = +1; K upper triangular, K33 = 1,
// K11 > 0, K22 > 0.
struct MetricCamera {
  Mat3 K = Mat3::Identity();
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();

  Mat34 P() const;
  Vec3 Centre() const;  // −Rᵀ t
};

// The cameras' K, R and t as three lists, in frame order (the COLMAP writer's
// and the Python module's layout).
void SplitMetricCameras(const std::vector<MetricCamera>& cameras, std::vector<Mat3>* K,
                        std::vector<Mat3>* R, std::vector<Vec3>* t);

struct MetricReconstruction {
  std::vector<MetricCamera> cameras;  // one per frame
  // One column per track, NaN where the projective point is missing or not
  // finite (or lands at infinity in the metric frame).
  Points3 points;
  // The upgrade: P_metric ~ P_projective H, X_metric ~ H⁻¹ X_projective
  // (before the metric bundle adjustment, and before its similarity gauge:
  // cameras and points after the adjustment are not exactly P H, H⁻¹ X).
  Mat4 H = Mat4::Identity();
  // With MetricUpgradeOptions::lenses: the lenses as the metric bundle
  // adjustment left them.
  std::vector<RadialDistortion> lenses;
};

struct MetricUpgradeSummary {
  bool success = false;  // false: the upgrade failed, keep the projective result
  std::string message;
  // Codes: "near_critical_motion", "priors_violated", "metric_upgrade_failed",
  // "cheirality" (points behind cameras after the upgrade).
  std::vector<Warning> warnings;
  bool shared_focal_length = false;
  // How many focal lengths the result has: 1 shared, the number of input
  // cameras per camera, F per frame.
  int focal_lengths = 0;
  // The loss of the metric bundle adjustment and its scale (px) as used.
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 0;
  std::string focal_length_choice;  // why shared or per frame (kAuto's test)

  // How well the assumptions hold, after the metric bundle adjustment, per
  // frame: f = K11 in pixels, skew = K12 / K11, aspect = K22 / K11, principal
  // point offset from the centre (as chosen above) in pixels; and the worst
  // case over the frames (|skew|, |aspect − 1|, offset).
  std::vector<double> focal_length_px, skew, aspect_ratio, principal_point_offset_px;
  double max_skew = 0, max_aspect_deviation = 0, max_principal_point_offset_px = 0;

  // sqrt(λ2 / λ1) of the scatter matrix Σ θ² a aᵀ of the relative rotations
  // R_iᵀ R_j (axis a, angle θ, all pairs of frames), times min(1, θ_max / 10°):
  // 0 for rotations about one axis (a turntable: a one-parameter family of
  // solutions) or no rotation; about 1 for rotations about axes spread in two
  // or more directions. Below options.critical_motion_threshold (0.1): warning
  // "near_critical_motion".
  double critical_motion_score = 0;
  // σ4 / σ3 of the unit homogeneous camera centres of the projective input in
  // the frame where its points are whitened (coplanarity is a projective
  // invariant, so this holds even when the upgrade goes wrong; the frame makes
  // the measure compare with the scene's size): 0 when the centres are
  // coplanar, as on a turntable; 0 (not computed) below 4 frames, where centres
  // are always coplanar.
  double centre_planarity = 0;
  // σ10 / σ9 of the linear system in Q* (10 unknowns, the soft focal-length
  // equations left out), from the canonical frame: close to 1 when a second
  // solution (a family) nearly exists; reported, not used for the warning.
  double linear_null_ratio = 0;

  // Reprojection, as psfm's ReprojectionStats: at the start of the metric
  // bundle adjustment (the projective input, up to the points it drops) and at
  // its end.
  double initial_normalized_cost_px = 0, final_normalized_cost_px = 0;
  std::vector<IterationRecord> history;  // of the metric BA kept
  int iterations = 0;
  bool user_stopped = false;  // options.callback stopped it
  double time_s = 0;

  bool IsSolutionUsable() const { return success; }
  std::string BriefReport() const;
};

// cameras: one projective camera per frame (pixels), points: one column per
// track (NaN columns: no point). Bad input (sizes that do not match, cameras
// that are not finite, fewer than 3 frames) or a failed upgrade: success =
// false, the message says why, warning "metric_upgrade_failed", and *result is
// cleared (the caller keeps the projective reconstruction). Options failing
// Check throw UsageError.
MetricUpgradeSummary UpgradeToMetric(const MetricUpgradeOptions& options, const Tracks& tracks,
                                     const Cameras& cameras, const Points4& points,
                                     MetricReconstruction* result);

}  // namespace psfm
