#include "psfm/bilinear/bilinear.h"

#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "psfm/core/parallel.h"
#include "psfm/core/row_major.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/normalization.h"
#include "psfm/kernels/bilinear_steps.h"
#include "psfm/linalg/symmetric_eigen.h"
#include "bilinear_kernels.h"

namespace psfm {

bool BilinearOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "BilinearOptions: ");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(function_tolerance >= 0)) return fail("function_tolerance must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (conditioning_interval < 0) return fail("conditioning_interval must be >= 0");
  if (!(max_extrapolation >= 1)) return fail("max_extrapolation must be >= 1");
  if (!(max_reprojection_growth > 1)) return fail("max_reprojection_growth must be > 1 (infinity: off)");
  return trivial.Check(why);
}

std::string BilinearSummary::BriefReport() const {
  std::ostringstream out;
  out << "bilinear: " << ToString(termination) << " after " << iterations << " iterations, E "
      << initial_cost << " -> " << final_cost;
  if (!history.empty()) out << ", normalized cost " << history.back().normalized_cost_px << " px";
  out << ", " << extrapolations_accepted << "/" << extrapolations_tried << " extrapolations kept, "
      << conditionings << " conditionings";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

namespace {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

// The unknowns in normalized coordinates: unit 12-vectors m_i, unit 4-vectors P_j.
using Cameras12 = std::vector<Vec12, Eigen::aligned_allocator<Vec12>>;
struct Iterate {
  Cameras12 m;  // contiguous: the kernels read them as 12 doubles a camera
  std::vector<Vec4, Eigen::aligned_allocator<Vec4>> P;
};

class BilinearProblem {
 public:
  BilinearProblem(const Tracks& tracks, const HartleyNormalization& normalization, int threads)
      : tracks_(tracks), pool_(threads), kernels_(bilinear_kernels::SelectKernels()) {
    const Span<Observation> obs = tracks.observations();
    const std::size_t p = obs.size();
    frame_track_.resize(p);
    frame_pw_.resize(4 * p);
    frame_pp_.resize(6 * p);
    p_norm2_.resize(p);
    for (std::size_t k = 0; k < p; ++k) {
      const Vec3 q = normalization.transform(obs[k].frame) * Vec3(obs[k].x, obs[k].y, 1.0);
      p_norm2_[k] = q.squaredNorm();
      const Vec3 unit = q.normalized();
      frame_track_[k] = obs[k].track;
      for (int a = 0; a < 3; ++a) frame_pw_[4 * k + a] = unit(a);
    }
    frame_begin_.resize(tracks.num_frames() + 1);
    std::int64_t offset = 0;
    for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
      frame_begin_[f] = offset;
      offset += tracks.frame_size(f);
    }
    frame_begin_[tracks.num_frames()] = offset;
    track_begin_.resize(tracks.num_tracks() + 1);
    track_frame_.resize(p);
    track_pw_.resize(4 * p);
    position_.resize(p);
    std::int64_t t = 0;
    for (TrackIndex j = 0; j < tracks.num_tracks(); ++j) {
      track_begin_[j] = t;
      for (std::int32_t k : tracks.track_observations(j)) {
        position_[k] = static_cast<std::int32_t>(t);
        track_frame_[t] = obs[k].frame;
        ++t;
      }
    }
    track_begin_[tracks.num_tracks()] = t;
    for (std::size_t k = 0; k < p; ++k) SetWeight(static_cast<std::int64_t>(k), 1.0);
    point_energy_.resize(tracks.num_tracks());
    frame_cost_.resize(tracks.num_frames());
    frame_reprojection_.resize(tracks.num_frames());
    // Normalization scales pixels isotropically: an error of e normalized units is e / s pixels.
    pixels_per_unit2_.resize(tracks.num_frames());
    for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
      const double scale = normalization.transform(f)(0, 0);
      pixels_per_unit2_[f] = 1.0 / (scale * scale);
    }
    frame_energy_.resize(tracks.num_frames());
    track_energy_.resize(p);
    gram_.resize(12 * static_cast<std::size_t>(tracks.num_frames()));
  }

  int num_frames() const { return tracks_.num_frames(); }
  int num_tracks() const { return tracks_.num_tracks(); }

  // Camera step: m_i ← argmin over unit m of mᵀ C_iᵀC_i m, C_iᵀC_i = I₃ ⊗ S −
  // Σ_j w (p pᵀ) ⊗ (P_j P_jᵀ) with S = Σ_j w P_j P_jᵀ (unit p). With
  // only_nonfinite, just the cameras the start lacks, from the points it has.
  void CameraStep(Iterate* x, bool only_nonfinite) {
    std::vector<Vec4, Eigen::aligned_allocator<Vec4>> known;
    if (only_nonfinite) {  // points the start lacks count for nothing
      known = x->P;
      for (Vec4& P : known) {
        if (!P.allFinite()) P.setZero();
      }
    }
    const double* points = (only_nonfinite ? known : x->P).data()->data();
    pool_.ParallelFor(num_frames(), [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        if (only_nonfinite && x->m[i].allFinite()) continue;
        const std::int64_t first = frame_begin_[i], count = frame_begin_[i + 1] - first;
        int used = 0;
        for (std::int64_t k = first; k < first + count; ++k) {
          used += only_nonfinite ? x->P[frame_track_[k]].allFinite() : 1;
        }
        // 11 degrees of freedom, 2 equations a point: fewer than 6 leave the camera undetermined.
        if (used < 6) continue;
        alignas(64) double T[6 * 12];
        kernels_.camera_normal_products(&frame_pp_[6 * first], &frame_track_[first], points,
                                               count, T);
        const Mat12 A = kernels::CameraNormalMatrix(T);
        const Vec12 warm = x->m[i];
        const SmallestEigenpair<12> e =
            ComputeSmallestEigenpair<12>(A, warm.allFinite() ? &warm : nullptr);
        x->m[i] = e.vector;
      }
    });
  }

  // Point step: P_j ← argmin over unit P of Pᵀ D_jᵀD_j P, D_jᵀD_j = Σ_i w (G_i
  // − r rᵀ) with G_i = M_iᵀ M_i and r = M_iᵀ p. With only_nonfinite, just the
  // points the start lacks, from the cameras it has.
  void PointStep(Iterate* x, bool only_nonfinite) {
    Cameras12 cameras;
    if (only_nonfinite) {  // cameras the start lacks count for nothing
      cameras = x->m;
      for (Vec12& m : cameras) {
        if (!m.allFinite()) m.setZero();
      }
    }
    const Cameras12& m = only_nonfinite ? cameras : x->m;
    for (int i = 0; i < num_frames(); ++i) {
      const Mat34 M = FromRowMajor<3, 4>(m[i]);
      const Mat4 G = M.transpose() * M;
      const double g[12] = {G(0, 0), G(0, 1), G(0, 2), G(0, 3), G(1, 1), G(1, 2),
                            G(1, 3), G(2, 2), G(2, 3), G(3, 3), 0.0,     0.0};
      std::copy(g, g + 12, &gram_[12 * i]);
    }
    pool_.ParallelFor(num_tracks(), [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t j = begin; j < end; ++j) {
        if (only_nonfinite && x->P[j].allFinite()) continue;
        const std::int64_t first = track_begin_[j], count = track_begin_[j + 1] - first;
        int used = 0;
        for (std::int64_t t = first; t < first + count; ++t) {
          used += only_nonfinite ? x->m[track_frame_[t]].allFinite() : 1;
        }
        if (used < 2) continue;  // one view does not fix a point
        double D10[10];
        kernels_.point_normal_products(&track_frame_[first], &track_pw_[4 * first],
                                              m.data()->data(), gram_.data(), count, D10);
        const Mat4 D = kernels::PointNormalMatrix(D10);
        const Vec4 warm = x->P[j];
        const SmallestEigenpair<4> e =
            ComputeSmallestEigenpair<4>(D, warm.allFinite() ? &warm : nullptr);
        x->P[j] = e.vector;
      }
    });
  }

  // E, summed per frame in a fixed order so that the total is the same for
  // any thread count. With `energies`, also the mean |M_i P_j|² over each
  // frame's and each track's observations (collapse detection), in the same
  // pass.
  double Cost(const Iterate& x, bool energies = false) {
    const double* points = x.P.data()->data();
    pool_.ParallelFor(num_frames(), [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        const std::int64_t first = frame_begin_[i], count = frame_begin_[i + 1] - first;
        double energy = 0.0, reprojection = 0.0;
        frame_cost_[i] = kernels_.frame_cost(
            &frame_track_[first], &frame_pw_[4 * first], x.m[i].data(), points, count,
            &position_[first], energies ? track_energy_.data() : nullptr, &energy, &reprojection);
        frame_reprojection_[i] = reprojection * pixels_per_unit2_[i];
        if (energies) frame_energy_[i] = count > 0 ? energy / static_cast<double>(count) : 0.0;
      }
    });
    if (energies) {
      pool_.ParallelFor(num_tracks(), [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t j = begin; j < end; ++j) {
          double energy = 0.0;
          for (std::int64_t t = track_begin_[j]; t < track_begin_[j + 1]; ++t) energy += track_energy_[t];
          point_energy_[j] = energy / static_cast<double>(track_begin_[j + 1] - track_begin_[j]);
        }
      });
    }
    double total = 0.0, reprojection = 0.0;
    for (double c : frame_cost_) total += c;
    for (double r : frame_reprojection_) reprojection += r;
    const double p = static_cast<double>(frame_track_.size());
    normalized_cost_px_ = std::sqrt(reprojection / (2.0 * p));
    // 0/0 (a point at a camera's centre) is as bad as a point on its principal plane.
    if (!(normalized_cost_px_ <= std::numeric_limits<double>::infinity())) {
      normalized_cost_px_ = std::numeric_limits<double>::infinity();
    }
    return total;
  }
  // The normalized cost √(Σ|r|² / 2p) in pixels of the iterate of the last
  // Cost pass: the same figure as ReprojectionStats', from the same pass as E.
  double normalized_cost_px() const { return normalized_cost_px_; }
  // Of the last Cost(x, true).
  const std::vector<double>& frame_energies() const { return frame_energy_; }
  const std::vector<double>& point_energies() const { return point_energy_; }

  // Weights |p_ij|² / (m_i3 · P_j)², p_ij = (x, y, 1) normalized: with the
  // prediction π = M P / (m_3 · P) and δ = p − π, w |p̂ × M P|² = |δ|² + (x δy −
  // y δx)², the squared reprojection error in normalized coordinates up to a
  // bounded term. The weighted E thus approximates the reprojection error,
  // which no choice of projective frame changes, where the unweighted E
  // weighs each observation by its depth² and so rewards points sinking into
  // camera kernels (Mahamud §6).
  void Reweight(const Iterate& x) {
    pool_.ParallelFor(num_frames(), [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        const Mat34 M = FromRowMajor<3, 4>(x.m[i]);
        for (std::int64_t k = frame_begin_[i]; k < frame_begin_[i + 1]; ++k) {
          const Vec3 MP = M * x.P[frame_track_[k]];
          // Depths near zero (a point near a camera's principal plane) would get
          // unbounded weights: cap at 1e6 times that of a ray along the axis.
          SetWeight(k, p_norm2_[k] / std::max(MP(2) * MP(2), 1e-6 * MP.squaredNorm() + 1e-300));
        }
      }
    });
  }

 private:
  // The weight of frame-ordered observation k, in all three copies.
  void SetWeight(std::int64_t k, double w) {
    const double* q = &frame_pw_[4 * k];
    frame_pw_[4 * k + 3] = w;
    const double pp[6] = {q[0] * q[0], q[0] * q[1], q[0] * q[2], q[1] * q[1], q[1] * q[2], q[2] * q[2]};
    for (int c = 0; c < 6; ++c) frame_pp_[6 * k + c] = w * pp[c];
    double* r = &track_pw_[4 * static_cast<std::int64_t>(position_[k])];
    for (int a = 0; a < 4; ++a) r[a] = q[a];
  }

  const Tracks& tracks_;
  ThreadPool pool_;
  const bilinear_kernels::Kernels& kernels_;
  // Frame order (that of Tracks): track index; unit normalized point and weight
  // (p0, p1, p2, w); w (p pᵀ) upper triangle; |p|² before the scaling to unit norm.
  std::vector<std::int32_t> frame_track_;
  std::vector<double> frame_pw_, frame_pp_, p_norm2_;
  std::vector<std::int64_t> frame_begin_;
  // Track order: frame index and (p0, p1, p2, w); position_[k]: the track-order
  // slot of frame-ordered observation k.
  std::vector<std::int32_t> track_frame_, position_;
  std::vector<double> track_pw_;
  std::vector<std::int64_t> track_begin_;
  std::vector<double> gram_;  // per frame, the 10 entries of M_iᵀ M_i, padded to 12
  std::vector<double> point_energy_, frame_cost_, frame_energy_, track_energy_;
  std::vector<double> frame_reprojection_, pixels_per_unit2_;
  double normalized_cost_px_ = 0.0;
};

// Re-chooses the projective frame so that Σ_j P_j P_jᵀ / n = I: P ← H P,
// M ← M H⁻¹ with H = S^{-1/2}, both renormalized. Projections are unchanged.
bool ConditionGauge(Iterate* x) {
  Mat4 S = Mat4::Zero();
  for (const Vec4& P : x->P) S.noalias() += P * P.transpose();
  S /= static_cast<double>(x->P.size());
  Eigen::SelfAdjointEigenSolver<Mat4> eig(S);
  const Vec4 values = eig.eigenvalues();
  if (!(values(0) > 1e-300) || !values.allFinite()) return false;
  const Mat4 H = eig.eigenvectors() * values.cwiseSqrt().cwiseInverse().asDiagonal() *
                 eig.eigenvectors().transpose();
  const Mat4 H_inverse = eig.eigenvectors() * values.cwiseSqrt().asDiagonal() *
                         eig.eigenvectors().transpose();
  for (Vec4& P : x->P) P = (H * P).normalized();
  for (Vec12& m : x->m) m = RowMajorVector(Mat34(FromRowMajor<3, 4>(m) * H_inverse)).normalized();
  return true;
}

Iterate Extrapolate(const Iterate& x, const Iterate& previous, double omega) {
  Iterate y = x;
  for (std::size_t i = 0; i < x.m.size(); ++i) y.m[i] = (x.m[i] + omega * (x.m[i] - previous.m[i])).normalized();
  for (std::size_t j = 0; j < x.P.size(); ++j) y.P[j] = (x.P[j] + omega * (x.P[j] - previous.P[j])).normalized();
  return y;
}

}  // namespace

// Below this normalized cost (pixels) the safeguard does not compare: on
// noise-free data the costs are rounding, 1e-13 px, and double between
// iterations without meaning anything.
constexpr double kSafeguardFloorPx = 1e-6;

BilinearSummary RunBilinear(const BilinearOptions& options, const Tracks& tracks, Cameras* cameras,
                            Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  CheckStartFits(__func__, tracks, *cameras, *points);
  BilinearSummary summary;
  const int m = tracks.num_frames(), n = tracks.num_tracks();
  if (m < 2 || n < 6) {
    summary.message = "needs at least 2 frames and 6 tracks, the input has " + std::to_string(m) +
                      " and " + std::to_string(n);
    return summary;
  }

  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  BilinearProblem problem(tracks, normalization, options.num_threads);
  Iterate x;
  x.m.resize(m);
  x.P.resize(n);
  for (int i = 0; i < m; ++i) {
    const Mat34 M = normalization.NormalizeCamera(i, (*cameras)[i]);
    x.m[i] = M.allFinite() && M.norm() > 0 ? Vec12(RowMajorVector(M).normalized())
                                            : Vec12::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  for (int j = 0; j < n; ++j) {
    const Vec4 P = points->col(j);
    x.P[j] = P.allFinite() && P.norm() > 0 ? Vec4(P.normalized())
                                            : Vec4::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  // Fill what the start lacks with the steps themselves: a camera step is a
  // linear resection, a point step a linear triangulation.
  for (const Vec12& v : x.m) summary.cameras_filled += !v.allFinite();
  for (const Vec4& v : x.P) summary.points_filled += !v.allFinite();
  if (summary.cameras_filled) problem.CameraStep(&x, true);
  if (summary.points_filled) problem.PointStep(&x, true);
  for (int i = 0; i < m; ++i) {
    if (!x.m[i].allFinite()) {
      summary.message = "frame " + std::to_string(tracks.frame_info(i).label) +
                        " has no camera and too few points to estimate one";
      return summary;
    }
  }
  for (int j = 0; j < n; ++j) {
    if (!x.P[j].allFinite()) {
      summary.message = "track " + std::to_string(tracks.track_label(j)) +
                        " has no point and could not be triangulated";
      return summary;
    }
  }

  auto to_pixels = [&](const Iterate& it, Cameras* c, Points4* P) {
    c->resize(m);
    for (int i = 0; i < m; ++i) {
      (*c)[i] = normalization.DenormalizeCamera(i, FromRowMajor<3, 4>(it.m[i]));
    }
    P->resize(4, n);
    for (int j = 0; j < n; ++j) P->col(j) = it.P[j];
  };

  if (options.depth_reweighting) problem.Reweight(x);
  double cost = problem.Cost(x, true);
  double cost_px = problem.normalized_cost_px();
  CollapseWatch collapse_watch(options.trivial);
  // energies_current: the last Cost pass with energies was of x itself.
  auto record = [&](int iteration, bool with_errors, bool energies_current) {
    IterationRecord r;
    r.iteration = iteration;
    r.cost = cost;
    r.normalized_cost_px = cost_px;
    Cameras pixel_cameras;
    Points4 pixel_points;
    if (with_errors || options.observer) to_pixels(x, &pixel_cameras, &pixel_points);
    if (with_errors) r.SetErrors(ReprojectionStats(tracks, pixel_cameras, pixel_points));
    r.time_s = SecondsSince(start);
    summary.history.push_back(r);
    if (options.observer) options.observer(r, pixel_cameras, pixel_points);
    Cameras normalized_cameras(m);
    for (int i = 0; i < m; ++i) normalized_cameras[i] = FromRowMajor<3, 4>(x.m[i]);
    if (!energies_current) problem.Cost(x, true);
    const CollapseMeasures collapse = MeasureCollapseFromEnergies(
        problem.frame_energies(), problem.point_energies(), normalized_cameras,
        options.trivial.point_quantile);
    collapse_watch.Observe(iteration, collapse, &summary.warnings);
    summary.collapse = collapse;
    return options.callback ? options.callback(r) : CallbackReturn::kContinue;
  };

  summary.initial_cost = cost;
  bool stopped = record(0, true, true) == CallbackReturn::kStop;
  summary.termination = stopped ? Termination::kUserStopped : Termination::kMaxIterations;
  // The iterate with the lowest normalized cost, for the safeguard.
  Iterate best = x;
  double best_px = cost_px, best_cost = cost;
  int best_iteration = 0;
  Iterate previous = x;
  bool have_previous = false;
  double omega = 1.0;
  for (int k = 1; k <= options.max_iterations && !stopped; ++k) {
    if (options.depth_reweighting) {
      problem.Reweight(x);
      cost = problem.Cost(x);
    }
    const double before = cost;
    if (options.record_half_steps) summary.start_costs.push_back(cost);
    problem.CameraStep(&x, false);
    if (options.record_half_steps) summary.camera_step_costs.push_back(problem.Cost(x));
    problem.PointStep(&x, false);
    cost = problem.Cost(x, true);
    cost_px = problem.normalized_cost_px();
    bool energies_current = true;

    if (options.extrapolation && have_previous) {
      ++summary.extrapolations_tried;
      Iterate y = Extrapolate(x, previous, omega);
      const double extrapolated = problem.Cost(y);
      if (extrapolated < cost) {
        ++summary.extrapolations_accepted;
        x = std::move(y);
        cost = extrapolated;
        cost_px = problem.normalized_cost_px();
        energies_current = false;
        omega = std::min(2.0 * omega, options.max_extrapolation);
      } else {
        omega = 1.0;
      }
    }
    summary.iterations = k;
    const bool last = k == options.max_iterations;
    const bool converged = std::abs(before - cost) <= options.function_tolerance * before;
    stopped = record(k, options.record_reprojection_errors || last || converged,
                     energies_current) == CallbackReturn::kStop;
    if (stopped) {
      summary.termination = Termination::kUserStopped;
      break;
    }
    if (cost_px < best_px) {
      best = x;
      best_px = cost_px;
      best_cost = cost;
      best_iteration = k;
    } else if (!(cost_px <= options.max_reprojection_growth * std::max(best_px, kSafeguardFloorPx))) {
      summary.warnings.push_back(
          {"reprojection_growth",
           "iteration " + std::to_string(k) + ": normalized cost " + std::to_string(cost_px) +
               " px, above " + std::to_string(options.max_reprojection_growth) +
               " times the lowest (" + std::to_string(best_px) + " px at iteration " +
               std::to_string(best_iteration) + "): stopped, the iterate of iteration " +
               std::to_string(best_iteration) + " returned"});
      x = best;
      cost = best_cost;
      summary.termination = Termination::kSafeguard;
      break;
    }
    if (converged) {
      summary.termination = Termination::kConverged;
      break;
    }
    previous = x;
    have_previous = true;
    if (options.conditioning_interval > 0 && k % options.conditioning_interval == 0) {
      // previous and x are the same iterate here, so both move to the new frame.
      if (ConditionGauge(&x)) {
        ++summary.conditionings;
        previous = x;
        cost = problem.Cost(x);
      }
    }
  }
  summary.returned_iteration = summary.iterations;
  if (summary.termination == Termination::kSafeguard) {
    // A last record repeats the returned iterate's, so that history.back()
    // always describes what the caller gets.
    summary.returned_iteration = best_iteration;
    IterationRecord r = summary.history[static_cast<std::size_t>(best_iteration)];
    r.time_s = SecondsSince(start);
    summary.history.push_back(r);
    problem.Cost(x, true);
    Cameras normalized_cameras(m);
    for (int i = 0; i < m; ++i) normalized_cameras[i] = FromRowMajor<3, 4>(x.m[i]);
    summary.collapse = MeasureCollapseFromEnergies(problem.frame_energies(), problem.point_energies(),
                                                   normalized_cameras, options.trivial.point_quantile);
  }
  if (!std::isfinite(summary.history.back().mean_error_px)) {
    Cameras c;
    Points4 P;
    to_pixels(x, &c, &P);
    summary.history.back().SetErrors(ReprojectionStats(tracks, c, P));
  }
  to_pixels(x, cameras, points);
  summary.final_cost = summary.history.back().cost;
  if (summary.collapse.collapsed(options.trivial)) {
    summary.message = "ended at or near a trivial solution: " + summary.collapse.Describe(options.trivial);
  }
  summary.time_s = SecondsSince(start);
  return summary;
}

}  // namespace psfm
