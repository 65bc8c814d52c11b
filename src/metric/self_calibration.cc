#include "psfm/metric/self_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include "metric_internal.h"
#include "psfm/core/check.h"
#include "psfm/core/parallel.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/linalg/svd.h"

namespace psfm {

using metric_internal::FrameNominal;
using metric_internal::PriorSigmas;

const char* ToString(FocalLengthModel model) { return EnumToName(model); }

bool ParseFocalLengthModel(const std::string& name, FocalLengthModel* model) {
  return ParseEnumName(name, model);
}

bool MetricUpgradeOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "MetricUpgradeOptions: ");
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  switch (focal_length) {
    case FocalLengthModel::kAuto:
    case FocalLengthModel::kShared:
    case FocalLengthModel::kPerFrame:
    case FocalLengthModel::kPerCamera: break;
    default: return fail("unknown focal length model");
  }
  for (const auto& size : image_sizes) {
    if (size[0] <= 0 || size[1] <= 0) return fail("image_sizes must be positive");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!positive(skew_sigma)) return fail("skew_sigma must be finite and > 0");
  if (!positive(aspect_sigma)) return fail("aspect_sigma must be finite and > 0");
  if (!positive(principal_point_sigma)) return fail("principal_point_sigma must be finite and > 0");
  if (!positive(focal_length_log_sigma)) return fail("focal_length_log_sigma must be finite and > 0");
  switch (loss) {
    case RobustLoss::kNone:
    case RobustLoss::kHuber:
    case RobustLoss::kCauchy: break;
    default: return fail("unknown loss");
  }
  if (!(std::isfinite(loss_scale_px) && loss_scale_px >= 0)) {
    return fail("loss_scale_px must be finite and >= 0 (0: from the data)");
  }
  if (!positive(loss_sigma_multiple)) return fail("loss_sigma_multiple must be finite and > 0");
  if (linear_reweighting_iterations < 0) return fail("linear_reweighting_iterations must be >= 0");
  if (!positive(max_skew_warning) || !positive(max_aspect_warning) ||
      !positive(max_principal_point_warning)) {
    return fail("the warning thresholds must be finite and > 0");
  }
  if (!(std::isfinite(critical_motion_threshold) && critical_motion_threshold >= 0)) {
    return fail("critical_motion_threshold must be finite and >= 0");
  }
  if (!(std::isfinite(min_points_in_front) && min_points_in_front >= 0 && min_points_in_front <= 1)) {
    return fail("min_points_in_front must be in [0, 1]");
  }
  if (!(std::isfinite(max_cost_growth) && max_cost_growth >= 1)) {
    return fail("max_cost_growth must be finite and >= 1");
  }
  if (!(std::isfinite(failed_centre_planarity_threshold) && failed_centre_planarity_threshold >= 0)) {
    return fail("failed_centre_planarity_threshold must be finite and >= 0");
  }
  if (!(std::isfinite(centre_planarity_threshold) && centre_planarity_threshold >= 0)) {
    return fail("centre_planarity_threshold must be finite and >= 0");
  }
  return true;
}

Mat34 MetricCamera::P() const {
  Mat34 Rt;
  Rt << R, t;
  return K * Rt;
}

Vec3 MetricCamera::Centre() const { return -R.transpose() * t; }

void SplitMetricCameras(const std::vector<MetricCamera>& cameras, std::vector<Mat3>* K,
                        std::vector<Mat3>* R, std::vector<Vec3>* t) {
  K->clear();
  R->clear();
  t->clear();
  for (const MetricCamera& c : cameras) {
    K->push_back(c.K);
    R->push_back(c.R);
    t->push_back(c.t);
  }
}

std::string MetricUpgradeSummary::BriefReport() const {
  std::ostringstream out;
  out << "metric upgrade: ";
  if (!success) {
    out << "failed: " << message;
  } else {
    out << (shared_focal_length ? "shared focal length"
                                : focal_lengths == static_cast<int>(focal_length_px.size())
                                      ? "per-frame focal length"
                                      : std::to_string(focal_lengths) + " focal lengths (per camera)");
    if (!focal_length_px.empty()) {
      const auto mm = std::minmax_element(focal_length_px.begin(), focal_length_px.end());
      out << " (" << *mm.first;
      if (*mm.second != *mm.first) out << ".." << *mm.second;
      out << " px)";
    }
    out << ", normalized cost " << initial_normalized_cost_px << " -> " << final_normalized_cost_px
        << " px after " << iterations << " iterations";
    if (loss != RobustLoss::kNone) out << " (" << ToString(loss) << " loss at " << loss_scale_px << " px)";
    out << "; max |skew| " << max_skew
        << ", max |aspect - 1| " << max_aspect_deviation << ", max principal point offset "
        << max_principal_point_offset_px << " px; critical motion score " << critical_motion_score;
  }
  for (const Warning& w : warnings) out << "\n  warning " << w.code << ": " << w.message;
  return out.str();
}

namespace metric_internal {

void DecomposeCamera(const Mat34& P, MetricCamera* camera) {
  const Mat3 M = P.leftCols<3>();
  Mat3 J = Mat3::Zero();
  J(0, 2) = J(1, 1) = J(2, 0) = 1;
  const Mat3 Mf = J * M;
  Eigen::HouseholderQR<Mat3> qr(Mf.transpose());
  const Mat3 Q = qr.householderQ();
  const Mat3 U = qr.matrixQR().triangularView<Eigen::Upper>();
  Mat3 K = J * U.transpose() * J;
  Mat3 R = J * Q.transpose();
  const Vec3 signs(K(0, 0) < 0 ? -1 : 1, K(1, 1) < 0 ? -1 : 1, K(2, 2) < 0 ? -1 : 1);
  K = K * signs.asDiagonal();
  R = signs.asDiagonal() * R;
  const Vec3 t = K.fullPivLu().solve(P.col(3));
  camera->K = K / K(2, 2);
  camera->R = R;
  camera->t = t;
}

}  // namespace metric_internal

namespace {

using Factor = Eigen::Matrix<double, 4, 3>;

struct Candidate {
  bool ok = false;
  std::string message;
  Mat4 H = Mat4::Identity();  // input frame -> metric (similarity-normalized)
  std::vector<MetricCamera> cameras;
  Points3 points;
  double positive_depth_fraction = 0;
  metric_internal::MetricBundleResult ba;
};

// sqrt(Σ ρ(e²) / 2n) over the finite errors: the normalized cost under the
// loss (ρ(s) = s without one), which gross errors do not dominate.
double NormalizedLossCost(const std::vector<double>& errors, RobustLoss loss, double a) {
  double sum = 0;
  std::int64_t n = 0;
  for (double e : errors) {
    if (!std::isfinite(e)) continue;
    sum += RobustLossRho(loss, a, e * e);
    ++n;
  }
  return n > 0 ? std::sqrt(sum / (2.0 * n)) : 0.0;
}

double PositiveDepthFraction(const Tracks& tracks, const std::vector<MetricCamera>& cameras,
                             const Points3& points) {
  std::int64_t n = 0, positive = 0;
  for (const Observation& o : tracks.observations()) {
    const Vec3 X = points.col(o.track);
    if (!X.allFinite()) continue;
    ++n;
    if ((cameras[o.frame].R * X + cameras[o.frame].t).z() > 0) ++positive;
  }
  return n > 0 ? static_cast<double>(positive) / static_cast<double>(n) : 0.0;
}

// Cameras and points of the upgrade H_c (canonical frame -> metric), the
// better of H_c and its mirror H_c diag(1, 1, 1, -1) by cheirality.
Candidate BuildCandidate(const Tracks& tracks, const Cameras& canonical,
                         const std::vector<FrameNominal>& nominal, const Mat4& T,
                         const Points4& canonical_points, const Factor& A) {
  Candidate best;
  const int F = static_cast<int>(canonical.size());
  const int N = static_cast<int>(canonical_points.cols());
  for (int mirror = 0; mirror < 2; ++mirror) {
    Candidate c;
    Mat4 Hc = metric_internal::UpgradeFromFactor(A);
    if (mirror) Hc.col(3) = -Hc.col(3);
    const Eigen::FullPivLU<Mat4> lu(Hc);
    if (!lu.isInvertible()) {
      c.message = "the upgrade is singular";
      continue;
    }
    const Mat4 Hc_inv = lu.inverse();
    Points3 X(3, N);
    Vec3 centroid = Vec3::Zero();
    int count = 0;
    for (int j = 0; j < N; ++j) {
      const Vec4 P = canonical_points.col(j);
      X.col(j).setConstant(std::numeric_limits<double>::quiet_NaN());
      if (!P.allFinite()) continue;
      const Vec4 Y = Hc_inv * P;
      if (std::abs(Y(3)) <= 1e-12 * Y.head<3>().norm()) continue;  // at infinity
      X.col(j) = Y.head<3>() / Y(3);
      centroid += X.col(j);
      ++count;
    }
    if (count < 5) {
      c.message = "fewer than 5 finite points after the upgrade";
      if (!best.ok) best = c;
      continue;
    }
    centroid /= count;
    double sum = 0;
    for (int j = 0; j < N; ++j) {
      if (X.col(j).allFinite()) sum += (X.col(j) - centroid).squaredNorm();
    }
    const double rho = std::sqrt(sum / count);
    if (!(rho > 0)) continue;
    for (int j = 0; j < N; ++j) {
      if (X.col(j).allFinite()) X.col(j) = (X.col(j) - centroid) / rho;
    }
    // S: metric -> normalized metric, X' = (X - c) / rho.
    Mat4 S = Mat4::Identity();
    S.topLeftCorner<3, 3>() /= rho;
    S.topRightCorner<3, 1>() = -centroid / rho;
    c.cameras.resize(F);
    for (int i = 0; i < F; ++i) {
      Mat34 P = nominal[i].K() * canonical[i] * Hc * S.inverse();
      if (P.leftCols<3>().determinant() < 0) P = -P;
      metric_internal::DecomposeCamera(P, &c.cameras[i]);
    }
    c.points = X;
    c.H = T * Hc * S.inverse();
    c.positive_depth_fraction = PositiveDepthFraction(tracks, c.cameras, c.points);
    c.ok = true;
    if (!best.ok || c.positive_depth_fraction > best.positive_depth_fraction) best = c;
  }
  return best;
}

// sqrt(λ2/λ1) of Σ θ² a aᵀ over the relative rotations, times min(1, θmax / 10°).
double CriticalMotionScore(const std::vector<MetricCamera>& cameras) {
  Mat3 S = Mat3::Zero();
  double max_angle = 0;
  for (size_t i = 0; i < cameras.size(); ++i) {
    for (size_t j = i + 1; j < cameras.size(); ++j) {
      const Eigen::AngleAxisd aa(Mat3(cameras[i].R.transpose() * cameras[j].R));
      const double theta = aa.angle();
      S += theta * theta * aa.axis() * aa.axis().transpose();
      max_angle = std::max(max_angle, theta);
    }
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig(S);
  const Vec3 l = eig.eigenvalues();  // ascending
  if (!(l(2) > 0)) return 0.0;
  const double spread = std::sqrt(std::max(l(1), 0.0) / l(2));
  constexpr double kTenDegrees = 10.0 * 3.14159265358979323846 / 180.0;
  return spread * std::min(1.0, max_angle / kTenDegrees);
}

void Fail(MetricUpgradeSummary* summary, MetricReconstruction* result, const std::string& why) {
  summary->success = false;
  summary->message = why;
  summary->warnings.push_back({"metric_upgrade_failed", why + "; keep the projective reconstruction"});
  *result = MetricReconstruction();
}

}  // namespace

MetricUpgradeSummary UpgradeToMetric(const MetricUpgradeOptions& options, const Tracks& observed,
                                     const Cameras& cameras, const Points4& points,
                                     MetricReconstruction* result) {
  StartStage(__func__, options, result);
  std::string why;  // of the steps below that can fail
  const auto start = SteadyNow();
  auto elapsed = [&] {
    return SecondsSince(start);
  };
  MetricUpgradeSummary summary;
  const int F = observed.num_frames();
  const int N = observed.num_tracks();
  auto fail = [&](const std::string& m) {
    Fail(&summary, result, m);
    summary.time_s = elapsed();
    return summary;
  };
  // With lenses, `observed` is as they saw it: everything but the metric
  // bundle adjustment and the errors works on `tracks`, undistorted.
  const std::vector<RadialDistortion>& lenses = options.lenses;
  PSFM_CHECK_MSG(lenses.empty() || static_cast<int>(lenses.size()) == F,
                 lenses.size() << " lenses for " << F << " frames");
  Tracks undistorted;
  if (!lenses.empty()) {
    Result<Tracks> u = UndistortTracks(observed, lenses);
    if (!u.ok()) return fail(u.status().message());
    undistorted = std::move(*u);
  }
  const Tracks& tracks = lenses.empty() ? observed : undistorted;
  if (static_cast<int>(cameras.size()) != F) {
    return fail("got " + std::to_string(cameras.size()) + " cameras for " + std::to_string(F) +
                " frames");
  }
  if (points.cols() != N) {
    return fail("got " + std::to_string(points.cols()) + " points for " + std::to_string(N) +
                " tracks");
  }
  if (F < 3) return fail("self-calibration needs at least 3 frames, got " + std::to_string(F));
  for (int i = 0; i < F; ++i) {
    if (!AllFinite(cameras[i])) return fail("camera " + std::to_string(i) + " is not finite");
    if (Eigen::FullPivLU<Mat34>(NormalizedCamera(cameras[i])).rank() < 3) {
      return fail("camera " + std::to_string(i) + " has rank < 3");
    }
  }
  if (!options.image_sizes.empty() && static_cast<int>(options.image_sizes.size()) != F) {
    return fail("image_sizes has " + std::to_string(options.image_sizes.size()) + " entries for " +
                std::to_string(F) + " frames");
  }

  // Nominal calibration per frame.
  std::vector<FrameNominal> nominal(F);
  for (int i = 0; i < F; ++i) {
    int w = 0, h = 0;
    if (!options.image_sizes.empty()) {
      w = options.image_sizes[i][0];
      h = options.image_sizes[i][1];
    } else {
      w = tracks.frame_info(i).width;
      h = tracks.frame_info(i).height;
    }
    if (w > 0 && h > 0) {
      nominal[i].cx = (w - 1) / 2.0;
      nominal[i].cy = (h - 1) / 2.0;
      nominal[i].fn = w + h;
    } else {
      const Span<Observation> obs = tracks.frame_observations(i);
      if (obs.size() < 2) return fail("frame " + std::to_string(i) + " has fewer than 2 observations");
      double x0 = obs[0].x, x1 = x0, y0 = obs[0].y, y1 = y0;
      for (const Observation& o : obs) {
        x0 = std::min(x0, o.x), x1 = std::max(x1, o.x);
        y0 = std::min(y0, o.y), y1 = std::max(y1, o.y);
      }
      if (!(x1 - x0 + y1 - y0 > 0)) return fail("frame " + std::to_string(i) + " has no extent");
      nominal[i].cx = (x0 + x1) / 2;
      nominal[i].cy = (y0 + y1) / 2;
      nominal[i].fn = (x1 - x0) + (y1 - y0);
    }
  }
  const PriorSigmas sigmas{options.skew_sigma, options.aspect_sigma, options.principal_point_sigma,
                           options.focal_length_log_sigma};

  // 1. Canonical frame, linear estimate of Q*.
  Cameras normalized(F);
  for (int i = 0; i < F; ++i) normalized[i] = nominal[i].K().inverse() * cameras[i];
  Cameras canonical;
  const Mat4 T = metric_internal::CanonicalFrame(normalized, &canonical);
  const Mat4 T_inv = T.inverse();
  Points4 canonical_points(4, N);
  for (int j = 0; j < N; ++j) {
    const Vec4 P = points.col(j);
    canonical_points.col(j) = P.allFinite() && P.squaredNorm() > 0
                                  ? Vec4(T_inv * P)
                                  : Vec4::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  // Coplanarity of the camera centres, a projective invariant: σ4 / σ3 of the
  // unit homogeneous centres, read in the frame where the scene's points are
  // whitened (ProjectiveConditioning3D). There distances compare with the
  // scene's size: a turntable seen from far (the dinosaur) has its centres
  // on a plane to 0.025, where the cameras' own canonical frame stretches the
  // far-away centres apart and reads 0.24.
  if (F >= 4) {
    std::vector<Vec4> unit_points;
    for (int j = 0; j < N; ++j) {
      if (canonical_points.col(j).allFinite()) unit_points.push_back(canonical_points.col(j).normalized());
    }
    double point_spread = 0.0;
    const Mat4 W = unit_points.size() >= 5 ? ProjectiveConditioning3D(unit_points, &point_spread)
                                           : Mat4::Identity();
    const bool whitened = point_spread > 1e-8 && W.allFinite();
    MatX centres(4, F);
    for (int i = 0; i < F; ++i) {
      const Vec4 c = CameraCenter(canonical[i]);
      centres.col(i) = whitened ? Vec4((W * c).normalized()) : c;
    }
    const Svd svd = ComputeSvd(centres);
    summary.centre_planarity = svd.singular_values(2) > 0 ? svd.singular_values(3) / svd.singular_values(2) : 0.0;
  }
  const Mat4 Q = metric_internal::LinearAbsoluteQuadric(
      canonical, options.linear_reweighting_iterations, &summary.linear_null_ratio);
  Factor A_linear;
  if (!metric_internal::QuadricFactor(Q, &A_linear, &why)) return fail(why);

  // 2. Nonlinear refinement, per frame and (if wanted) shared, and 3. the
  // metric bundle adjustment of each model wanted.
  // The model of fewer focal lengths ("shared" below) that kAuto weighs
  // against one per frame: the input's cameras when they group the frames,
  // else one focal length for all.
  int num_cameras = 0;
  const std::vector<int> by_camera = CameraGroups(tracks, &num_cameras);
  const bool cameras_group = num_cameras > 1 && num_cameras < F;
  const bool per_camera = options.focal_length == FocalLengthModel::kPerCamera ||
                          (options.focal_length == FocalLengthModel::kAuto && cameras_group);
  const std::vector<int> grouped = per_camera ? by_camera : std::vector<int>(F, 0);
  const int groups = per_camera ? num_cameras : 1;
  const bool want_per_frame = options.focal_length == FocalLengthModel::kAuto ||
                              options.focal_length == FocalLengthModel::kPerFrame;
  const bool want_shared = options.focal_length != FocalLengthModel::kPerFrame;
  Factor A_per_frame = A_linear;
  if (!metric_internal::RefineQuadric(canonical, nominal, sigmas, false, &A_per_frame, nullptr, &why)) {
    A_per_frame = A_linear;  // keep the linear estimate; the bundle adjustment may still work
  }
  metric_internal::MetricBundleSettings settings;
  settings.sigmas = sigmas;
  settings.loss = options.loss;
  settings.loss_scale_px = options.loss_scale_px;
  // The projective input's errors: its noise sets the loss scale, and the
  // cost-growth check below compares the metric result with them.
  const std::vector<double> errors_before = ReprojectionErrors(observed, cameras, points, lenses);
  if (options.loss != RobustLoss::kNone && settings.loss_scale_px == 0) {
    // The projective optimum's noise: the metric frame moves it little (at
    // most max_cost_growth), and gross errors are not yet pulled into it.
    const double sigma = RobustNoiseSigma(errors_before);
    settings.loss_scale_px = std::max(0.01, options.loss_sigma_multiple * sigma);
  }
  summary.loss = options.loss;
  summary.loss_scale_px = options.loss == RobustLoss::kNone ? 0.0 : settings.loss_scale_px;
  settings.max_iterations = options.max_iterations;
  settings.num_threads = CeresThreads(options.num_threads, options.deterministic);
  settings.lenses = lenses.empty() ? nullptr : &lenses;
  settings.distortion = options.distortion;
  settings.held_lenses = options.held_lenses;
  auto run = [&](const Factor& A, const std::vector<int>& focal_group) {
    Candidate c = BuildCandidate(tracks, canonical, nominal, T, canonical_points, A);
    if (!c.ok) return c;
    settings.focal_group = focal_group;
    c.ba = metric_internal::MetricBundleAdjust(observed, nominal, settings, options.callback,
                                               &c.cameras, &c.points);
    summary.user_stopped = summary.user_stopped || c.ba.stopped;
    if (!c.ba.ok) {
      c.ok = false;
      c.message = c.ba.message;
    }
    return c;
  };
  Candidate per_frame, shared;
  if (want_per_frame) per_frame = run(A_per_frame, {});
  // Stopped by the callback: the model already adjusted is the result.
  if (want_shared && !summary.user_stopped) {
    // The quadric's refinement ties every focal length to one; for several
    // cameras the per-frame refinement is the start.
    Factor A_shared = A_per_frame;
    if (groups == 1 &&
        !metric_internal::RefineQuadric(canonical, nominal, sigmas, true, &A_shared, nullptr, &why)) {
      A_shared = A_per_frame;
    }
    shared = run(A_shared, grouped);
  }
  const std::string grouped_name =
      groups == 1 ? "shared" : "per camera (" + std::to_string(groups) + " cameras in the input)";
  Candidate* chosen = nullptr;
  if (options.focal_length == FocalLengthModel::kPerFrame) {
    chosen = &per_frame;
    summary.focal_length_choice = "per frame (asked for)";
  } else if (options.focal_length == FocalLengthModel::kShared ||
             options.focal_length == FocalLengthModel::kPerCamera) {
    chosen = &shared;
    summary.focal_length_choice = grouped_name + " (asked for)";
  } else if (summary.user_stopped && !shared.ok) {
    chosen = &per_frame;
    summary.focal_length_choice = "per frame (stopped before the shared model ran)";
  } else if (per_frame.ok && shared.ok) {
    const double p = static_cast<double>(per_frame.ba.num_observations);
    const double dof = std::max(1.0, 2 * p - per_frame.ba.num_parameters);
    const double sigma2 = 2 * per_frame.ba.final_data_cost / dof;
    const double drop = std::max(0.0, shared.ba.final_cost - per_frame.ba.final_cost);
    const double statistic = sigma2 > 0 ? 2 * drop / sigma2 : 0.0;
    const double penalty = (F - groups) * std::log(2 * p);
    std::ostringstream out;
    out << "BIC: per-frame focal lengths lower 2 dC / sigma^2 by " << statistic << " against "
        << penalty << " for " << F - groups << " more parameters than " << grouped_name;
    if (statistic > penalty) {
      chosen = &per_frame;
      out << ": per frame";
    } else {
      chosen = &shared;
      out << ": " << grouped_name;
    }
    summary.focal_length_choice = out.str();
  } else {
    chosen = shared.ok ? &shared : &per_frame;
    summary.focal_length_choice = (shared.ok ? grouped_name : std::string("per frame")) +
                                  " (the other model failed: " +
                                  (shared.ok ? per_frame.message : shared.message) + ")";
  }
  if (!chosen->ok) {
    return fail(chosen->message.empty() ? std::string("the upgrade failed") : chosen->message);
  }
  summary.shared_focal_length = chosen == &shared && groups == 1;
  summary.focal_lengths = chosen == &shared ? groups : F;

  result->cameras = chosen->cameras;
  result->points = chosen->points;
  result->lenses = lenses.empty() ? lenses : chosen->ba.lenses;
  for (int j = 0; j < N; ++j) {
    if (!canonical_points.col(j).allFinite()) {
      result->points.col(j).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  result->H = chosen->H / chosen->H.norm();
  for (const MetricCamera& c : result->cameras) {
    if (!c.K.allFinite() || !c.R.allFinite() || !c.t.allFinite()) {
      return fail("the metric bundle adjustment returned cameras that are not finite");
    }
  }

  // 4. How well the assumptions hold.
  for (int i = 0; i < F; ++i) {
    const Mat3& K = result->cameras[i].K;
    const double f = K(0, 0);
    summary.focal_length_px.push_back(f);
    summary.skew.push_back(K(0, 1) / f);
    summary.aspect_ratio.push_back(K(1, 1) / f);
    const double offset = std::hypot(K(0, 2) - nominal[i].cx, K(1, 2) - nominal[i].cy);
    summary.principal_point_offset_px.push_back(offset);
    summary.max_skew = std::max(summary.max_skew, std::abs(K(0, 1) / f));
    summary.max_aspect_deviation = std::max(summary.max_aspect_deviation, std::abs(K(1, 1) / f - 1));
    summary.max_principal_point_offset_px = std::max(summary.max_principal_point_offset_px, offset);
  }
  {
    std::ostringstream out;
    bool violated = false;
    for (int i = 0; i < F; ++i) {
      const double pp = summary.principal_point_offset_px[i] / nominal[i].fn;
      const double sk = std::abs(summary.skew[i]), as = std::abs(summary.aspect_ratio[i] - 1);
      if (sk > options.max_skew_warning || as > options.max_aspect_warning ||
          pp > options.max_principal_point_warning) {
        if (violated) out << "; ";
        out << "frame " << i << ": skew " << summary.skew[i] << ", aspect " << summary.aspect_ratio[i]
            << ", principal point " << summary.principal_point_offset_px[i] << " px off centre";
        violated = true;
      }
    }
    if (violated) summary.warnings.push_back({"priors_violated", out.str()});
  }
  const double positive = PositiveDepthFraction(tracks, result->cameras, result->points);
  if (positive < 0.95) {
    std::ostringstream out;
    out << "only " << 100 * positive << " % of the observations are in front of their camera";
    summary.warnings.push_back({"cheirality", out.str()});
  }
  // A metric frame the data do not support: many points behind their cameras,
  // or priors that cost far more reprojection error than they should (a
  // camera obeying them fits the projective optimum to within its noise).
  {
    Cameras adjusted;
    for (const MetricCamera& c : result->cameras) adjusted.push_back(c.P());
    const std::vector<double> errors_after = ReprojectionErrors(
        observed, adjusted, HomogeneousPoints(result->points), result->lenses);
    summary.initial_normalized_cost_px = ComputeStats(errors_before).normalized_cost_px;
    summary.final_normalized_cost_px = ComputeStats(errors_after).normalized_cost_px;
    // Under the loss: the robust fit lets gross errors grow, which is not the
    // priors' price.
    const double before = NormalizedLossCost(errors_before, summary.loss, summary.loss_scale_px);
    const double after = NormalizedLossCost(errors_after, summary.loss, summary.loss_scale_px);
    std::ostringstream why;
    if (positive < options.min_points_in_front) {
      why << "only " << 100 * positive << " % of the observations are in front of their camera";
    } else if (!(after <= options.max_cost_growth * before)) {
      why << "the priors raise the normalized cost" << (summary.loss == RobustLoss::kNone ? "" : " under the loss")
          << " from " << before << " to " << after << " px";
    }
    if (!why.str().empty()) {
      why << " after the metric upgrade: the data and the priors do not fix a metric frame "
             "(near-critical motion such as a turntable, nearly affine cameras, or cameras "
             "far from the priors)";
      Fail(&summary, result, why.str());
      if (F >= 4 && summary.centre_planarity < options.failed_centre_planarity_threshold) {
        std::ostringstream out;
        out << "the camera centres are nearly coplanar (planarity " << summary.centre_planarity
            << " < " << options.failed_centre_planarity_threshold
            << ") and the metric upgrade failed: a near-critical motion such as a turntable "
               "leaves a family of metric frames";
        summary.warnings.push_back({"near_critical_motion", out.str()});
      }
      summary.time_s = elapsed();
      return summary;
    }
  }
  summary.critical_motion_score = CriticalMotionScore(result->cameras);
  const bool single_axis = summary.critical_motion_score < options.critical_motion_threshold;
  const bool planar = F >= 4 && summary.centre_planarity < options.centre_planarity_threshold;
  if (single_axis || planar) {
    std::ostringstream out;
    if (single_axis) {
      out << "the camera rotations are close to rotations about a single axis (or to no rotation): "
             "critical motion score "
          << summary.critical_motion_score << " < " << options.critical_motion_threshold;
    }
    if (planar) {
      out << (single_axis ? "; " : "") << "the camera centres are close to a plane (planar motion): "
          << "planarity " << summary.centre_planarity << " < " << options.centre_planarity_threshold;
    }
    out
        << "; a family of metric reconstructions fits the priors about as well (a turntable, for "
           "one), this one is only the most plausible under them";
    summary.warnings.push_back({"near_critical_motion", out.str()});
  }

  summary.history = chosen->ba.history;
  summary.iterations = chosen->ba.iterations;
  summary.success = true;
  summary.message = "metric upgrade with " + summary.focal_length_choice;
  summary.time_s = elapsed();
  return summary;
}

}  // namespace psfm
