// The whole job behind `psfm reconstruct`, as one library call: validated
// tracks in, cameras and points out, with a summary of every stage. The
// command line is a thin layer over this, so a program linking psfm can do
// whatever the command line does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "psfm/ba/bundle_adjustment.h"
#include "psfm/bilinear/bilinear.h"
#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/eval/reprojection.h"
#include "psfm/factorization/affine_factorization.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/initialization/blockwise_initialization.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/initialization/pose_initialization.h"
#include "psfm/initialization/sequential_initialization.h"
#include "psfm/initialization/two_view_initialization.h"
#include "psfm/metric/self_calibration.h"
#include "psfm/motion/turntable.h"
#include "psfm/screening/degeneracies.h"
#include "psfm/screening/outliers.h"

namespace psfm {

struct ReconstructionOptions {
  // One of Methods():
  //  "auto" (default): the best route psfm knows for the data — complete
  //    tracks: the convergent factorization (Table III), then bundle
  //    adjustment; missing data: `initialization`, the bilinear method (Table
  //    IV), then bundle adjustment from the better of the two (by normalized
  //    cost); the summary's `route` says what it chose and why;
  //  "ba": `initialization`, then bundle adjustment;
  //  "affine" (rank-4 Tomasi–Kanade), "sturm-triggs" (Mahamud Table I),
  //  "factorization" (Table III): one stage each, complete data;
  //  "bilinear": `initialization`, then Table IV.
  std::string method = "auto";
  // Iteration cap of the iterative stages; -1 = each stage's own default.
  int max_iterations = -1;
  int num_threads = 1;
  // Identical results for any num_threads: the Ceres stages (bundle
  // adjustment, pOSE, metric bundle adjustment) run on one thread. false
  // gives them num_threads too (docs/determinism.md).
  bool deterministic = true;
  // The start of the bilinear method and of bundle adjustment: "incremental"
  // (pair by parallax, then resection and triangulation), "blockwise"
  // (Mahamud §5.3) or "two-view" (Bartoli §5: 8-point F, canonic cameras,
  // optimal triangulation, resection; for complete, outlier-free data).
  // "random": cameras and points drawn at random (seeded by `seed`), to
  // measure how wide the basin of the rest of the route is.
  // "auto" (default): "sequential" for video-like sequences
  // (LooksLikeVideoSequence: many frames, short-lived tracks; segments
  // reconstructed on their own and merged, linear in the sequence), else
  // "incremental".
  std::string initialization = "auto";
  // Each stage's own options, for the stages `method` and `initialization`
  // run. What the fields above say is applied on top (max_iterations,
  // num_threads, deterministic, callback wherever a stage has them; pose's
  // max_starts and seed from `initialization` and `seed`; factorization's
  // initial_depths from `initial_depths`).
  SequentialInitializationOptions sequential;
  IncrementalInitializationOptions incremental;
  BlockwiseInitializationOptions blockwise;
  TwoViewInitializationOptions two_view;
  PoseInitializationOptions pose;
  AffineFactorizationOptions affine;
  ProjectiveFactorizationOptions factorization;
  BilinearOptions bilinear;
  // After the sequential initialization, bundle adjustment (and the inlier
  // refinement) stop at this relative decrease of the cost when
  // bundle_adjustment.function_tolerance is tighter (Ceres' own default; 0 =
  // keep bundle_adjustment's). On a loop of hundreds of frames conjugate
  // gradients converge the last, low-frequency mode slowly: from 1.0004 × the
  // optimum, 50 more iterations (55 s of 60) bought 4e-5 of the normalized
  // cost on the 300-frame ring at 1e-10 (docs/sequences.md).
  double sequence_function_tolerance = 1e-5;
  std::uint64_t seed = 1;
  // The bundle adjustment stage (gauge, solver, loss, tolerances). Its
  // max_iterations, num_threads and callback are overridden by the ones here.
  BundleAdjustmentOptions bundle_adjustment;
  // Starting depths of the factorization methods (sturm-triggs, factorization).
  InitialDepths initial_depths = InitialDepths::kUnit;
  // After the projective stages, the metric upgrade (metric/self_calibration.h)
  // as a last stage "metric_upgrade": the result's cameras become K [R | t]
  // and its points Euclidean. When it fails the projective result is kept,
  // with a "metric_upgrade_failed" warning. Its num_threads and callback are
  // overridden by the ones here.
  bool metric = false;
  MetricUpgradeOptions metric_upgrade;
  // The cameras' motion. kTurntable: after the projective stages (and the
  // outlier removal), a stage "turntable" fits circular motion to the result
  // and adjusts it (motion/turntable.h): one A for the sequence and one angle
  // per frame. For an object on a turntable, or a camera swung about an axis,
  // with fixed intrinsics; the free projective model is weakly held there
  // (docs/turntable.md). When the fit is refused the projective result is
  // kept, with a "turntable_failed" warning. Its num_threads, deterministic
  // and callback are overridden by the ones here.
  MotionModel motion = MotionModel::kGeneral;
  TurntableOptions turntable;
  // Gross outliers (screening/outliers.h): with outliers.remove, bundle adjustment
  // runs with a robust loss (bundle_adjustment.loss, or Cauchy when that is
  // none), then observations whose error exceeds the threshold are removed and
  // an "inlier_refinement" stage (bundle adjustment with bundle_adjustment.loss)
  // fits the rest, until a detection finds nothing (at most max_rounds). The
  // metric upgrade and the final errors use the inliers.
  OutlierOptions outliers;
  // Radial lens distortion (issue "Real lenses", docs/distortion.md): "none",
  // "shared" (one k1, k2 for every frame), "per-frame" or "per-camera" (one
  // for the frames of each input camera, FrameInfo::camera_id), estimated by the
  // bundle adjustment stages with the observations in their distorted pixels;
  // the stages before see the observations undistorted by the current
  // estimate. Each frame's lens starts from FrameInfo::lens (BAL's k1, k2),
  // else from no distortion about the image centre (StartingLenses).
  // "auto" (default): when the input describes its lenses, "per-camera" if
  // its camera ids group the frames (some share one, not all: a COLMAP
  // model or database) and "per-frame" otherwise; else "none". With "none" an input's own lenses still undistort its observations
  // once, and errors are in those undistorted pixels.
  std::string distortion = "auto";
  // Before any stage: degenerate input (planar scene, pure rotation, forward
  // motion, repeated frames; screening/degeneracies.h) is named in warnings.
  bool detect_degeneracies = true;
  DegeneracyOptions degeneracies;
  // Called with every iteration record of every stage.
  IterationCallback callback;
  // Called when a stage starts (name, method), e.g. for a progress display.
  std::function<void(const std::string& stage, const std::string& method)> on_stage_start;

  static std::vector<std::string> Methods();
  // The values of `initialization`, "auto" first.
  static std::vector<std::string> Initializations();
  bool Check(std::string* why) const;
};

struct StageSummary {
  std::string name;    // "initialization", "refinement", …
  std::string method;  // "affine", …
  int iterations = 0;
  Termination termination = Termination::kFailed;
  std::string message;
  double time_s = 0.0;
  ErrorStats stats;  // at the end of the stage, own cameras, original pixels
  // The stage whose result this one started from, when not the one before it
  // (bundle adjustment starts from the lowest normalized cost so far).
  std::string start;
  // Bundle adjustment: the linear solver that ran, and for iterative_schur
  // its preconditioner ("dense_schur", "iterative_schur, gauge_coarse", …).
  std::string solver;
  std::vector<IterationRecord> history;
};

struct Reconstruction {
  // One per frame, pixels; NaN for a frame that sees fewer than 6 tracks:
  // the others are reconstructed without it (warning frames_without_camera).
  Cameras cameras;
  Points4 points;   // one column per track; NaN columns for tracks without a point
  // After a successful metric upgrade: cameras are metric.cameras[i].P() and
  // points (metric.points; 1) in a Euclidean frame (up to a similarity).
  bool is_metric = false;
  MetricReconstruction metric;
  // After a successful turntable stage: cameras are turntable.cameras() and
  // points are in its frame (NaN angles for frames without a camera).
  bool is_turntable = false;
  TurntableModel turntable;
  // One per frame when lenses were fitted or the input described them
  // (ReconstructionOptions::distortion): the projections of cameras and
  // points are distorted by them into the input's pixels. Empty otherwise.
  std::vector<RadialDistortion> lenses;
  // ReconstructionOptions::outliers: indices into the input's observations()
  // that were removed (ascending); RemoveObservations(tracks, &copy) gives the
  // tracks the result was fitted to.
  std::vector<std::int64_t> removed_observations;
};

// ReconstructionOptions::distortion: what was fitted, from where.
struct DistortionSummary {
  DistortionModel model = DistortionModel::kNone;  // what bundle adjustment estimated
  bool from_input = false;  // the lenses started from the input's (FrameInfo::lens)
  std::vector<RadialDistortion> start;  // per frame, before any stage
  // kPerFrame: frames whose lens stayed where it started, because their
  // observations cannot determine it (warning lens_undetermined) or its fit
  // folded the image (warning lens_folds).
  std::vector<FrameIndex> held;
};

struct ReconstructionSummary {
  // The stages run, and why (for "auto": what it saw in the data).
  std::string route;
  std::vector<StageSummary> stages;
  // Errors of the result with its own cameras, and (Mahamud §5's protocol)
  // with cameras re-estimated by linear resection from its points.
  ErrorStats final_stats;
  ErrorStats resected_stats;
  bool has_resected_stats = false;
  std::vector<Warning> warnings;
  // ReconstructionOptions::metric: what the upgrade did (success or not).
  bool has_metric = false;
  MetricUpgradeSummary metric;
  // ReconstructionOptions::motion kTurntable: what the stage did (success or not).
  bool has_turntable = false;
  TurntableSummary turntable;
  // Lenses fitted, or given by the input (Reconstruction::lenses).
  bool has_distortion = false;
  DistortionSummary distortion;
  // ReconstructionOptions::outliers.remove: what was removed.
  bool has_outliers = false;
  OutlierSummary outliers;
  double total_time_s = 0.0;
  bool success = false;
  std::string message;  // why not, when !success

  bool IsSolutionUsable() const { return success; }
  std::string BriefReport() const;
  std::string FullReport() const;
};

ReconstructionSummary Reconstruct(const ReconstructionOptions& options, const Tracks& tracks,
                                  Reconstruction* reconstruction);

// Whether input of this format (RawTracks::format) comes with gross outliers
// as a rule, so that the command line and Python remove them unless told
// not to: tracks joined from descriptor matches ("colmap-db") carry wrong
// matches that geometric verification lets through (templeRing: 5.25 px and
// a failed metric upgrade with them, 0.19 px without; docs/formats.md).
bool OutliersExpectedIn(const std::string& format);

}  // namespace psfm
