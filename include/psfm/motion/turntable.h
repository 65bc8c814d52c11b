// Circular motion: a camera that turns about one fixed axis with fixed
// intrinsics (an object on a turntable before a still camera, or a camera on
// a rig swung about a post). In a projective frame whose z axis is the
// rotation axis, every camera is
//
//     P_i = A G(θ_i),   G(θ) = | R(θ) 0 |   R(θ) = | cos θ  −sin θ |
//                              |  0   I₂ |          | sin θ   cos θ |
//
// one 3 × 4 matrix A for the whole sequence (11 parameters) and one angle per
// frame, instead of 11 parameters per frame. A free projective reconstruction
// of such a sequence is weakly held: the cameras' perspective effects are
// small, and the camera centres move far along directions where the cost
// barely changes (docs/turntable.md: the dinosaur's centres end 17 % from
// Oxford's with the free model, and about 1 % under this one). Fitzgibbon,
// Cross and Zisserman's turntable reconstructions rest on the same
// parametrization.
//
// FitTurntable finds the model in a projective reconstruction (no calibration
// needed):
//  1. the axis: the line of points that every camera images as the first
//     camera does, up to one scale per camera λ_i: the 2-dimensional S with
//     (P_i − λ_i P_0) S = 0, by alternating least squares;
//  2. the angles: the cameras' action on a complement of S,
//     vec(P_i C / λ_i) = v + cos θ_i u₁ + sin θ_i u₂, lies on an ellipse in a
//     plane of R⁶; the ellipse mapped to the unit circle gives θ_i up to one
//     offset (θ_0 = 0) and the direction of turning (either is a valid model);
//  3. A and the frame H (P_i H ∝ A G(θ_i)): linear least squares given S, λ
//     and θ.
// RefineTurntable then runs bundle adjustment over A, the angles and the
// points (Ceres, points on SphereManifold<4>, residuals in pixels).
#pragma once

#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/error_stats.h"
#include "psfm/core/iteration.h"
#include "psfm/core/lens.h"
#include "psfm/core/robust_loss.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// How the cameras move: kGeneral, any projective cameras; kTurntable, circular
// motion with fixed intrinsics (below).
enum class MotionModel { kGeneral, kTurntable };
// "general", "turntable".
const char* ToString(MotionModel motion);
bool ParseMotionModel(const std::string& name, MotionModel* motion);
PSFM_ENUM_NAMES(MotionModel, {MotionModel::kGeneral, "general"},
                {MotionModel::kTurntable, "turntable"});

// The model: cameras()[i] = A G(angles[i]) in pixels; points in its frame.
struct TurntableModel {
  Mat34 A = Mat34::Zero();
  std::vector<double> angles_rad;  // one per frame; NaN for a frame without a camera
  FrameIndex reference_frame = 0;  // its angle is 0

  Mat34 Camera(FrameIndex f) const;
  Cameras cameras() const;
};

// How well a projective reconstruction fits circular motion, before any
// refinement: relative algebraic residuals, 0 for exact circular motion.
struct TurntableFit {
  TurntableModel model;
  Mat4 frame = Mat4::Identity();  // H: points of the input frame X ↦ H⁻¹ X in the model's
  // sqrt(Σ ‖(P_i − λ_i P_0) S‖² / Σ ‖P_i S‖²): the axis.
  double axis_residual = 0.0;
  // The cameras' action off the axis, off the plane of its ellipse (relative
  // to the spread in it), and off the ellipse (RMS distance from the unit circle
  // after the ellipse is mapped onto it).
  double plane_residual = 0.0;
  double ellipse_residual = 0.0;
};

struct TurntableOptions {
  // Refusals of FitTurntable: a reconstruction whose cameras do not turn about
  // one axis (measured: exact circular motion below 1e-9; the dinosaur's
  // free reconstructions 0.006–0.038; general motions 0.27 and more,
  // docs/turntable.md).
  double max_axis_residual = 0.1;
  double max_ellipse_residual = 0.2;
  // The bundle adjustment.
  int max_iterations = 200;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 1.0;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  int num_threads = 1;
  bool deterministic = true;
  // Refused when the refined model's normalized cost exceeds this multiple of
  // the input's: the sequence is not a turntable (or its intrinsics change).
  double max_cost_growth = 1.5;
  IterationCallback callback;
  // Lenses (issue "Real lenses", docs/distortion.md): one per frame, which the
  // tracks given to RefineTurntable were seen through; empty: pinhole. The
  // fit then works on the tracks undistorted by them, and the bundle
  // adjustment fits `distortion`'s parameters of them (kNone: held; kShared:
  // one k1, k2), except held_lenses, on the tracks as given; errors are in
  // those pixels, and TurntableSummary::lenses has the result.
  std::vector<RadialDistortion> lenses;
  DistortionModel distortion = DistortionModel::kNone;
  std::vector<FrameIndex> held_lenses;

  bool Check(std::string* why) const;
};

struct TurntableSummary : SolverSummary {
  bool success = false;
  // message: why it failed, or how the refinement ended
  TurntableFit fit;      // of the input, before refinement
  ErrorStats input_stats;    // the projective input, own cameras
  ErrorStats initial_stats;  // the fitted model before refinement
  ErrorStats final_stats;
  std::vector<double> angles_deg;  // refined, per frame (reference frame 0); NaN where no camera
  std::vector<RadialDistortion> lenses;  // with TurntableOptions::lenses: as adjusted

  std::string BriefReport() const;
};

// The model closest (algebraically) to `cameras`, and the points' frame. The
// fit runs in coordinates conditioned by the tracks' observations (one
// Hartley transform for all frames: the model has one A) and by the points
// (ProjectiveConditioning3D); both only condition it. Frames whose camera is
// not finite are skipped (angle NaN). Fails with a message for fewer than 5
// cameras, or cameras that do not turn about one axis (the residuals beyond
// the options' bounds).
Result<TurntableFit> FitTurntable(const TurntableOptions& options, const Tracks& tracks,
                                  const Cameras& cameras, const Points4& points);

// FitTurntable, then bundle adjustment of the model on `tracks`. On success
// cameras and points are replaced by the model's (in its frame); on failure
// they are left as given and the summary says why. Options that fail Check
// throw UsageError.
TurntableSummary RefineTurntable(const TurntableOptions& options, const Tracks& tracks,
                                 Cameras* cameras, Points4* points, TurntableModel* model = nullptr);

}  // namespace psfm
