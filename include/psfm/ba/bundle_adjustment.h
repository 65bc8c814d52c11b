// Projective bundle adjustment, on Ceres' Levenberg–Marquardt or, for
// conjugate gradients with the gauge coarse space (kIterativeSchur with
// IterativePreconditioner::kGaugeCoarse), on psfm's own: minimizes the reprojection error in
// pixels, Σ_ij ρ(‖π(M_i P_j) − x_ij‖²), over every camera and point, with the
// gauge (the 15-dimensional projective ambiguity and the scale of each camera
// and point) handled in one of the four ways Bartoli (2002, §5–6) compares:
//
//  kOrtho      minimal: camera `first` fixed at [I | 0], camera `second` in
//              Bartoli's canonical two-view form (7 parameters), every other
//              camera with 11 (its scale fixed); by default on affine charts
//              of these sets, or on smooth manifolds of them or the paper's
//              rotation charts (OrthoChart);
//  kFree       every camera's 12 entries free: the gauge drifts, LM's damping
//              takes care of the rank deficiency;
//  kNormalized every camera's 12 entries free, plus the hallucinated
//              measurement w (‖m_i‖² − 1) per camera;
//  kParfree    camera `first` constant, the others 12 free ("partially free").
//
// Points are unit 4-vectors on ceres::SphereManifold<4> (3 parameters) in every
// gauge. Cameras and observations are Hartley-normalized per frame inside
// (geometry/normalization.h) with the residual scaled back to pixels
// (ba/reprojection_cost.h), so costs, tolerances and the robust loss scale are
// in pixels. docs/bundle_adjustment.md gives the choices and the measurements.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/iteration.h"
#include "psfm/core/lens.h"
#include "psfm/core/robust_loss.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"
#include "psfm/core/error_stats.h"

namespace psfm {

enum class Gauge { kOrtho, kFree, kNormalized, kParfree };
// "ortho", "free", "normalized", "parfree".
const char* ToString(Gauge gauge);
// The inverse of ToString; false (and *gauge untouched) for any other name.
bool ParseGauge(const std::string& name, Gauge* gauge);
PSFM_ENUM_NAMES(Gauge, {Gauge::kOrtho, "ortho"}, {Gauge::kFree, "free"},
                {Gauge::kNormalized, "normalized"}, {Gauge::kParfree, "parfree"});

// How the reduced camera system is solved (points are always eliminated).
enum class BundleLinearSolver {
  kDenseSchur,      // dense Cholesky of the Schur complement: small problems
  kSparseSchur,     // sparse Cholesky of the Schur complement (SuiteSparse)
  kIterativeSchur,  // conjugate gradients on it (preconditioner: iterative_preconditioner)
  kAuto,            // one of the three, by the problem's size and visibility (ChooseBundleLinearSolver)
};
// "dense_schur", "sparse_schur", "iterative_schur", "auto".
const char* ToString(BundleLinearSolver solver);
bool ParseBundleLinearSolver(const std::string& name, BundleLinearSolver* solver);
PSFM_ENUM_NAMES(BundleLinearSolver, {BundleLinearSolver::kAuto, "auto"},
                {BundleLinearSolver::kDenseSchur, "dense_schur"},
                {BundleLinearSolver::kSparseSchur, "sparse_schur"},
                {BundleLinearSolver::kIterativeSchur, "iterative_schur"});
// kAuto.
BundleLinearSolver DefaultBundleLinearSolver();
bool IsAvailable(BundleLinearSolver solver);

// kAuto's rule, from the number of adjusted frames and each adjusted track's
// number of views k_j. Forming the Schur complement costs Σ_j k_j² camera-pair
// blocks: when that exceeds 16 per observation (tracks longer than about 16
// views, as in a tracked video), conjugate gradients on the implicit Schur
// complement win by far; otherwise DENSE_SCHUR up to 300 frames and
// SPARSE_SCHUR beyond (ITERATIVE_SCHUR without SuiteSparse).
// docs/bundle_adjustment.md has the measurements behind the thresholds.
BundleLinearSolver ChooseBundleLinearSolver(int frames, const std::vector<int>& track_lengths);

// The preconditioner of kIterativeSchur.
enum class IterativePreconditioner {
  kJacobi,       // Ceres: block Jacobi of the cameras' normal matrix, cheap to build
  kSchurJacobi,  // Ceres: block Jacobi of the Schur complement, fewer CG iterations, dearer
  // psfm's own Levenberg–Marquardt (the same trust-region rules as Ceres')
  // with block Jacobi plus the 16 gauge directions M_i ↦ M_i E as a coarse
  // space. A gauge fixed by holding cameras (kOrtho, kParfree) makes each step
  // carry a global change of frame that Jacobi-preconditioned CG assembles
  // slowly (about 4x FREE's CG iterations at 192 000 observations); the coarse
  // space solves it directly at O(observations) cost. For the free gauges it
  // is block Jacobi in psfm's loop. Supports every gauge with
  // OrthoChart::kAffine; kOrtho on the other charts falls back to kJacobi.
  // docs/bundle_adjustment.md has the derivation and measurements.
  kGaugeCoarse,
};
// "jacobi", "schur_jacobi", "gauge_coarse".
const char* ToString(IterativePreconditioner preconditioner);
bool ParseIterativePreconditioner(const std::string& name, IterativePreconditioner* preconditioner);
PSFM_ENUM_NAMES(IterativePreconditioner, {IterativePreconditioner::kGaugeCoarse, "gauge_coarse"},
                {IterativePreconditioner::kJacobi, "jacobi"},
                {IterativePreconditioner::kSchurJacobi, "schur_jacobi"});

// kOrtho's charts. All three fix the same gauge with the same parameter counts
// and return in Bartoli's canonical frame.
//   kAffine  the second camera and the further views as coordinates of
//            affine charts fixed for the solve (ba/affine_camera_chart.h):
//            the entries the gauge moves are held, the others move (7 and
//            11), no ceres::Manifold;
//   kSmooth  the second camera on SmoothTwoViewManifold (Bartoli's canonical
//            set with a Frobenius instead of a spectral normalization, smooth
//            at σ = 1), the further views on ceres::SphereManifold<12>;
//   kPaper   Bartoli's charts, U ← U R(x), V ← V R(y), σ ← σ + δ:
//            OrthoTwoViewManifold and OrthoViewManifold.
// kPaper's charts are singular where singular values meet (σ = 1, σ1 = 1),
// which cameras with equal intrinsics are close to: measured
// (docs/bundle_adjustment.md), kSmooth needs as many iterations as PARFREE,
// kPaper up to twice as many; kAffine about as many as kSmooth, at PARFREE's
// cost per iteration or less (Ceres' manifold products are what kSmooth pays
// beyond it), which makes it the fastest gauge on Bartoli's benchmark.
enum class OrthoChart { kSmooth, kPaper, kAffine };
// "smooth", "paper", "affine".
const char* ToString(OrthoChart chart);
bool ParseOrthoChart(const std::string& name, OrthoChart* chart);
PSFM_ENUM_NAMES(OrthoChart, {OrthoChart::kAffine, "affine"}, {OrthoChart::kSmooth, "smooth"},
                {OrthoChart::kPaper, "paper"});

struct BundleAdjustmentOptions {
  Gauge gauge = Gauge::kOrtho;
  OrthoChart ortho_chart = OrthoChart::kAffine;
  BundleLinearSolver linear_solver = DefaultBundleLinearSolver();
  // Measured per LM iteration at 192 000 observations (bench_ba_speed,
  // docs/bundle_adjustment.md).
  IterativePreconditioner iterative_preconditioner = IterativePreconditioner::kGaugeCoarse;
  // kGaugeCoarse on an ordered sequence: the 16 gauge directions once per
  // run of this many consecutive frames (frame f in segment f / n) instead of
  // once for all cameras: a two-level preconditioner that holds on long
  // sequences and loops, whose bending along the sequence one global change
  // of frame cannot undo (docs/sequences.md). 0: one global coarse space.
  int coarse_segment_frames = 0;
  // psfm's own Levenberg–Marquardt loop (iterative Schur, the gauge coarse
  // preconditioner): after each step every point is refined alone for the new
  // cameras by up to this many Gauss–Newton steps before the step is judged
  // (embedded point iterations, Jeong et al. 2012). On a long sequence's
  // smooth bending the joint step leaves the points behind: 2 halved the
  // iterations of a 500-frame sequence (docs/sequences.md). 0: off.
  int embedded_point_iterations = 0;
  int num_threads = 1;
  // false: Ceres also gets num_threads (faster on large problems, results
  // no longer identical across thread counts; CeresThreads in core/parallel.h).
  bool deterministic = true;

  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_px = 1.0;  // a above, pixels of reprojection error

  // Ceres' Levenberg–Marquardt stopping rules (Solver::Options), on the cost
  // ½ Σ ρ in px²: |Δcost| <= function_tolerance · cost, max-norm of the
  // projected gradient <= gradient_tolerance, ‖Δx‖ <= parameter_tolerance ·
  // (‖x‖ + parameter_tolerance). max_iterations = 0 evaluates the start only.
  int max_iterations = 200;
  // Levenberg–Marquardt's first trust region (its damping starts at the
  // inverse, relative to the Jacobi-scaled diagonal); 0 = by gauge: 1e6 for
  // kOrtho, whose scaled normal equations have a wider spectrum (a fixed
  // gauge, curved charts) so that Ceres' default 1e4 damps its first steps
  // far below Gauss–Newton's while their model is good (step quality ≈ 1):
  // iterations at 1e4 → 1e6 (measured on the paper's charts; the smooth ones
  // gain too, corridor 9 → 6, Hopkins 6 → 4), house 7 → 5, corridor 9 → 8, dinosaur 17 → 19,
  // Blender desktop 14 → 11, Hopkins 12 → 9, Ladybug 10 → 6; 1e4 (Ceres'
  // default) for the free gauges, which 1e6 does not help.
  double initial_trust_region_radius = 0.0;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;

  // kNormalized: the weight w of the hallucinated measurement
  // w (‖m_i‖² − 1) / s_i added per camera (m_i in the normalized coordinates
  // of frame i, s_i its Hartley scale): a change of 1 in ‖m_i‖² then weighs
  // like an image error of one normalized unit, 1/s_i pixels (about the spread
  // of the frame's points), whatever the image size. The gauge lets every
  // ‖m_i‖ be 1 without changing a projection, so the optimum is the same for
  // any w > 0: w only shapes the path (docs/bundle_adjustment.md measures it).
  double normalization_weight = 1.0;

  // The two reference frames: kOrtho fixes the first at [I | 0] and puts the
  // second on the two-view manifold; kParfree holds the first constant (the
  // second is unused). {-1, -1} = automatic: the pair of frames sharing the
  // most adjusted tracks (ties to the lower frames), the lower frame first;
  // for kOrtho, of that pair and pairs spread over the sequence, the one whose
  // canonical frame leaves the other cameras best conditioned (a short
  // baseline puts them near singular, which slows LM; OrthoFrameScore);
  // should BringToOrthoGauge refuse that pair (no parallax, rank-deficient
  // fundamental matrix), the next pairs are tried, with a warning.
  std::array<FrameIndex, 2> reference_frames = {-1, -1};

  // kFree, kNormalized, kParfree: start in a projective frame where the unit
  // points' second-moment matrix is the identity (P ← T P, M ← M T⁻¹,
  // projections unchanged), undone on return so that the result is in the
  // frame of the start. Keeps LM's scaling meaningful when the start is badly
  // conditioned (points near the plane at infinity). kOrtho chooses its own
  // frame, and returns in it.
  bool condition_projective_frame = true;

  // With lenses given to RunBundleAdjustment: which of their parameters move.
  // Ignored without lenses.
  DistortionModel distortion = DistortionModel::kNone;
  // With kPerFrame and kPerCamera: frames whose lens stays as given (the data
  // cannot determine it, UndeterminedLenses in geometry/radial_distortion.h);
  // with kPerCamera a held frame holds its camera's lens.
  std::vector<FrameIndex> held_lenses;

  // Evaluate the normalized cost, mean and max error in pixels after every
  // iteration (O(observations) each); off: only the first and last records
  // carry them.
  bool record_normalized_cost = true;

  // Called with record 0 (the start, before Ceres runs) and after every Ceres
  // iteration. kStop ends the run through a ceres::IterationCallback returning
  // SOLVER_TERMINATE_SUCCESSFULLY, not SOLVER_ABORT: Ceres then keeps the
  // current iterate, the best so far (steps that raise the cost are never
  // taken), and the summary says kUserStopped.
  IterationCallback callback;

  bool Check(std::string* why) const;
};

struct BundleAdjustmentSummary : SolverSummary {
  // message (psfm's): why it failed, or how it ended
  std::string ceres_message;  // Solver::Summary::message, empty if Ceres did not run
  Gauge gauge = Gauge::kOrtho;
  std::array<FrameIndex, 2> reference_frames = {-1, -1};  // as used (-1: none)
  // kOrtho with automatic reference frames: the median σ3/σ1 of the other
  // cameras' left 3 × 3 in the chosen pair's frame (0 when not computed).
  double ortho_frame_score = 0.0;

  // iterations: Ceres iterations (accepted and rejected steps)
  int successful_steps = 0;
  int unsuccessful_steps = 0;
  // history: record 0 is the start; record k follows Ceres' iteration k. `cost` is
  // Ceres' ½ Σ ρ(‖r‖²) in px² (plus ½ Σ (w (‖m_i‖² − 1) / s_i)² for kNormalized);
  // normalized_cost_px, mean_error_px and max_error_px are over the adjusted
  // observations, in pixels.
  double initial_cost = 0.0;  // Ceres cost at the start
  double final_cost = 0.0;

  // psfm's ReprojectionStats of the whole input (every observation, the
  // tracks left out included), in pixels: the figures comparable to other
  // stages. Infinite if a track left out has no finite point.
  ErrorStats initial_stats;
  ErrorStats final_stats;
  double initial_normalized_cost_px = 0.0;  // initial_stats.normalized_cost_px
  double final_normalized_cost_px = 0.0;

  // Sizes of the problem Ceres solved.
  std::int64_t num_residuals = 0;  // 2 per observation (+1 per camera, kNormalized)
  int num_parameters = 0;          // effective (tangent) parameters, constant blocks excluded
  int num_adjusted_frames = 0;
  int num_adjusted_tracks = 0;
  std::int64_t num_adjusted_observations = 0;
  // Tracks not adjusted, by reason; their points are returned as given (kOrtho:
  // moved into its frame with the others).
  int tracks_nonfinite = 0;     // point not finite, or zero
  int tracks_single_view = 0;   // fewer than 2 observations
  int tracks_at_infinity = 0;   // the start projects to infinity in one of its views
  std::int64_t observations_left_out = 0;

  // time_s: the whole call
  double solver_time_s = 0.0;  // inside ceres::Solve
  // Where Ceres spent it, and how hard the linear solver worked (the sum of
  // its iterations over the LM steps: conjugate-gradient iterations for
  // kIterativeSchur, 1 a step for the direct solvers).
  double jacobian_time_s = 0.0;
  double residual_time_s = 0.0;
  double linear_solver_time_s = 0.0;
  int linear_solver_iterations = 0;
  std::string ceres_report;  // Solver::Summary::FullReport(), empty if Ceres did not run
  BundleLinearSolver linear_solver_used = BundleLinearSolver::kAuto;  // kAuto resolved
  // With kIterativeSchur, the preconditioner that ran (ToString of
  // IterativePreconditioner: kGaugeCoarse means psfm's own loop, whose
  // ceres_message and ceres_report are empty); empty otherwise.
  std::string preconditioner_used;

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// cameras (one per frame, pixels) and points (one column per track) hold the
// start and receive the result. kFailed (bad data: a camera that is not
// finite, fewer than 2 frames with adjusted tracks, Ceres failing) leaves both
// as given and says why in the message; nothing is thrown for bad data.
// Options that fail Check, and outputs of the wrong size, throw UsageError.
BundleAdjustmentSummary RunBundleAdjustment(const BundleAdjustmentOptions& options,
                                            const Tracks& tracks, Cameras* cameras,
                                            Points4* points);

// The same for lenses with radial distortion: frame f's projections are
// distorted by (*lenses)[f] before they are compared with the observations,
// which are as the lens saw them, so that residuals, costs and statistics are
// in observed pixels. lenses: one per frame, holding the start and receiving
// k1, k2 as options.distortion estimated them (centre and unit stay). The lens
// parameters are Ceres blocks beside the cameras, and in psfm's own loop
// (kGaugeCoarse) two more entries of each camera's block; kShared, one block
// for every frame, runs Ceres' iterative Schur with Jacobi instead of psfm's
// loop. A null or empty `lenses` is the pinhole call above.
BundleAdjustmentSummary RunBundleAdjustment(const BundleAdjustmentOptions& options,
                                            const Tracks& tracks, Cameras* cameras,
                                            Points4* points,
                                            std::vector<RadialDistortion>* lenses);

}  // namespace psfm
