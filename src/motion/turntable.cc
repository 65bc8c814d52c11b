#include "psfm/motion/turntable.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "psfm/ba/ceres_loss.h"
#include "psfm/ba/ceres_solver_options.h"
#include "psfm/core/check.h"
#include "psfm/core/parallel.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/linalg/svd.h"

namespace psfm {
namespace {

constexpr double kPi = 3.14159265358979323846;

Mat4 Rotation(double theta) {
  Mat4 G = Mat4::Identity();
  const double c = std::cos(theta), s = std::sin(theta);
  G(0, 0) = c, G(0, 1) = -s, G(1, 0) = s, G(1, 1) = c;
  return G;
}

double WrapAngle(double a) {  // into [0, 2π)
  a = std::fmod(a, 2 * kPi);
  return a < 0 ? a + 2 * kPi : a;
}

// σ3 of P − λ Q: zero where the two cameras image a line of points alike.
double ThirdSingularValue(const Mat34& P, const Mat34& Q, double lambda) {
  const Mat34 D = P - lambda * Q;
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(D * D.transpose(), Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
}

// The λ > 0 or < 0 minimizing σ3(P − λ Q), on a log grid then by golden section.
double BestPencilScale(const Mat34& P, const Mat34& Q) {
  double best_t = 0, best = std::numeric_limits<double>::infinity();
  int best_sign = 1;
  for (int sign : {1, -1}) {
    for (int k = -120; k <= 120; ++k) {
      const double t = k / 40.0;  // λ from e^-3 to e^3
      const double v = ThirdSingularValue(P, Q, sign * std::exp(t));
      if (v < best) best = v, best_t = t, best_sign = sign;
    }
  }
  double lo = best_t - 1 / 40.0, hi = best_t + 1 / 40.0;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 60; ++it) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    if (ThirdSingularValue(P, Q, best_sign * std::exp(a)) <
        ThirdSingularValue(P, Q, best_sign * std::exp(b))) {
      hi = b;
    } else {
      lo = a;
    }
  }
  return best_sign * std::exp((lo + hi) / 2);
}

// The image of X turned by theta about z, through A (conditioned frame).
template <typename T>
void TurntableImage(const T* A, const T* theta, const T* X, T* u) {
  using std::cos;
  using std::sin;
  const T c = cos(theta[0]), s = sin(theta[0]);
  const T Xr[4] = {c * X[0] - s * X[1], s * X[0] + c * X[1], X[2], X[3]};
  T p[3];
  for (int i = 0; i < 3; ++i) {
    p[i] = A[4 * i] * Xr[0] + A[4 * i + 1] * Xr[1] + A[4 * i + 2] * Xr[2] + A[4 * i + 3] * Xr[3];
  }
  u[0] = p[0] / p[2];
  u[1] = p[1] / p[2];
}

// TurntableResidual (below) through a lens, in the conditioned frame (its
// centre and unit moved there); k = (k1, k2) a block.
struct DistortedTurntableResidual {
  double x, y;
  double px_per_unit;
  double centre[2];
  double unit;
  template <typename T>
  bool operator()(const T* A, const T* theta, const T* X, const T* k, T* r) const {
    T u[2], d[2];
    TurntableImage(A, theta, X, u);
    DistortPoint(k, centre, unit, u, d);
    r[0] = (d[0] - x) * px_per_unit;
    r[1] = (d[1] - y) * px_per_unit;
    return true;
  }
};

struct TurntableResidual {
  double x, y;       // the observation, conditioned
  double px_per_unit;  // back to pixels
  template <typename T>
  bool operator()(const T* A, const T* theta, const T* X, T* r) const {
    T u[2];
    TurntableImage(A, theta, X, u);
    r[0] = (u[0] - x) * px_per_unit;
    r[1] = (u[1] - y) * px_per_unit;
    return true;
  }
};

class RecordingCallback : public ceres::IterationCallback {
 public:
  RecordingCallback(const psfm::IterationCallback& user, std::int64_t observations, bool least_squares,
                    std::vector<IterationRecord>* history)
      : user_(user), n_(observations), least_squares_(least_squares), history_(history) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0) return ceres::SOLVER_CONTINUE;  // record 0 is taken before Solve
    IterationRecord r;
    r.iteration = s.iteration;
    r.cost = s.cost;
    if (least_squares_) r.normalized_cost_px = std::sqrt(s.cost / static_cast<double>(n_));
    r.time_s = s.cumulative_time_in_seconds;
    history_->push_back(r);
    if (user_ && user_(r) == CallbackReturn::kStop) {
      stopped = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool stopped = false;

 private:
  const psfm::IterationCallback& user_;
  std::int64_t n_;
  bool least_squares_;
  std::vector<IterationRecord>* history_;
};

Mat3 CommonImageConditioning(const Tracks& tracks) {
  std::vector<Vec2> all;
  all.reserve(static_cast<std::size_t>(tracks.num_observations()));
  for (const Observation& o : tracks.observations()) all.emplace_back(o.x, o.y);
  return HartleyTransform2D(all);
}

Mat4 PointConditioning(const Points4& points) {
  std::vector<Vec4> p;
  for (Eigen::Index j = 0; j < points.cols(); ++j) p.push_back(points.col(j));
  return ProjectiveConditioning3D(p);
}

}  // namespace

const char* ToString(MotionModel motion) { return EnumToName(motion); }

bool ParseMotionModel(const std::string& name, MotionModel* motion) {
  return ParseEnumName(name, motion);
}

Mat34 TurntableModel::Camera(FrameIndex f) const {
  const double a = angles_rad[static_cast<std::size_t>(f)];
  if (!std::isfinite(a)) return Mat34::Constant(std::numeric_limits<double>::quiet_NaN());
  return A * Rotation(a);
}

Cameras TurntableModel::cameras() const {
  Cameras out;
  for (std::size_t f = 0; f < angles_rad.size(); ++f) out.push_back(Camera(static_cast<FrameIndex>(f)));
  return out;
}

bool TurntableOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "TurntableOptions: ");
  if (!(max_axis_residual > 0 && max_axis_residual <= 1)) return fail("max_axis_residual must be in (0, 1]");
  if (!(max_ellipse_residual > 0 && max_ellipse_residual <= 1)) {
    return fail("max_ellipse_residual must be in (0, 1]");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (loss != RobustLoss::kNone && loss != RobustLoss::kHuber && loss != RobustLoss::kCauchy) {
    return fail("unknown loss");
  }
  if (!(loss_scale_px > 0 && std::isfinite(loss_scale_px))) return fail("loss_scale_px must be > 0");
  for (double t : {function_tolerance, gradient_tolerance, parameter_tolerance}) {
    if (!(t >= 0 && std::isfinite(t))) return fail("tolerances must be finite and >= 0");
  }
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(max_cost_growth >= 1)) return fail("max_cost_growth must be >= 1");
  return true;
}

std::string TurntableSummary::BriefReport() const {
  std::ostringstream o;
  if (!success) {
    o << "turntable: failed: " << message;
    return o.str();
  }
  o << "turntable: " << iterations << " iterations, normalized cost " << input_stats.normalized_cost_px
    << " px (free) -> " << initial_stats.normalized_cost_px << " (fitted) -> "
    << final_stats.normalized_cost_px << " px; axis residual " << fit.axis_residual;
  return o.str();
}

Result<TurntableFit> FitTurntable(const TurntableOptions& options, const Tracks& tracks,
                                  const Cameras& cameras, const Points4& points) {
  CheckOptions(__func__, options);
  const Mat3 T = CommonImageConditioning(tracks);
  const Mat4 W = PointConditioning(points);
  const Mat4 W_inverse = W.inverse();
  std::vector<FrameIndex> frames;
  AlignedVector<Mat34> P;  // conditioned, unit Frobenius norm
  for (std::size_t f = 0; f < cameras.size(); ++f) {
    if (!cameras[f].allFinite()) continue;
    Mat34 c = T * cameras[f] * W_inverse;
    const double n = c.norm();
    if (!(n > 0)) continue;
    frames.push_back(static_cast<FrameIndex>(f));
    P.push_back(c / n);
  }
  const std::size_t n = P.size();
  // Five cameras: the fewest whose action off the axis fixes an ellipse.
  if (n < 5) {
    return Status::InvalidInput("a turntable needs at least 5 cameras (to fit the ellipse of their "
                                "angles); the reconstruction has " + std::to_string(n));
  }
  // 1. The axis S and the scales λ_i, by alternation from the pencils' own λ.
  std::vector<double> lambda(n, 1.0);
  for (std::size_t i = 1; i < n; ++i) lambda[i] = BestPencilScale(P[i], P[0]);
  Eigen::Matrix<double, 4, 2> S;
  Eigen::Matrix<double, 4, 2> C;  // its orthonormal complement
  double axis_residual = 0;
  for (int it = 0; it < 100; ++it) {
    MatX M(3 * (n - 1), 4);
    for (std::size_t i = 1; i < n; ++i) M.middleRows<3>(3 * static_cast<Eigen::Index>(i - 1)) = P[i] - lambda[i] * P[0];
    const Svd svd = ComputeSvd(M, Eigen::ComputeFullV);
    S = svd.V.rightCols<2>();
    C = svd.V.leftCols<2>();
    double change = 0, residual = 0, scale = 0;
    const Eigen::Matrix<double, 3, 2> ref = P[0] * S;
    for (std::size_t i = 1; i < n; ++i) {
      const Eigen::Matrix<double, 3, 2> x = P[i] * S;
      const double l = (x.array() * ref.array()).sum() / ref.squaredNorm();
      change = std::max(change, std::abs(l - lambda[i]) / std::abs(lambda[i]));
      lambda[i] = l;
      residual += (x - l * ref).squaredNorm();
      scale += x.squaredNorm();
    }
    axis_residual = std::sqrt(residual / scale);
    if (change < 1e-12) break;
  }
  if (!(axis_residual <= options.max_axis_residual)) {
    std::ostringstream m;
    m << "the cameras do not turn about one axis: no line of points is imaged alike by every "
         "camera (axis residual " << axis_residual << ", at most " << options.max_axis_residual << ")";
    return Status::Failed(m.str());
  }
  // 2. The angles: the action off the axis lies on an ellipse of a plane in R⁶.
  AlignedVector<Mat34> Q(n);
  for (std::size_t i = 0; i < n; ++i) Q[i] = P[i] / lambda[i];
  MatX B(static_cast<Eigen::Index>(n), 6);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 2> b = Q[i] * C;
    B.row(static_cast<Eigen::Index>(i)) << b(0, 0), b(1, 0), b(2, 0), b(0, 1), b(1, 1), b(2, 1);
  }
  const Eigen::Matrix<double, 1, 6> mean = B.colwise().mean();
  const MatX centred = B.rowwise() - mean;
  const Svd pca = ComputeSvd(centred, Eigen::ComputeThinV);
  const VecX sv = pca.singular_values;
  const double in_plane = sv(0) * sv(0) + sv(1) * sv(1);
  const double off_plane = sv.tail(sv.size() - 2).squaredNorm();
  const double plane_residual = in_plane > 0 ? std::sqrt(off_plane / in_plane) : 1.0;
  MatX p = centred * pca.V.leftCols<2>();  // n × 2
  const double spread = std::sqrt(p.squaredNorm() / static_cast<double>(n));
  if (!(spread > 0)) return Status::Failed("the cameras do not turn: they all act alike off the axis");
  p /= spread;
  MatX D(static_cast<Eigen::Index>(n), 6);
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double x = p(i, 0), y = p(i, 1);
    D.row(i) << x * x, x * y, y * y, x, y, 1.0;
  }
  // Full V: with five cameras D is 5 × 6, and its null vector is V's sixth column.
  const Svd conic_svd = ComputeSvd(D, Eigen::ComputeFullV);
  Eigen::Matrix<double, 6, 1> k = conic_svd.V.col(5);
  if (k(0) + k(2) < 0) k = -k;
  Eigen::Matrix2d M2;
  M2 << k(0), k(1) / 2, k(1) / 2, k(2);
  const Vec2 centre = -M2.ldlt().solve(Vec2(k(3) / 2, k(4) / 2));
  const double at_centre = centre.dot(M2 * centre) + k(3) * centre(0) + k(4) * centre(1) + k(5);
  Eigen::LLT<Eigen::Matrix2d> llt(M2 / -at_centre);
  if (!(4 * k(0) * k(2) - k(1) * k(1) > 0) || !(at_centre < 0) || llt.info() != Eigen::Success) {
    return Status::Failed(
        "the cameras do not turn about one axis: their action off the axis is not an ellipse "
        "(too short an arc of turning, or another motion)");
  }
  const Eigen::Matrix2d L = llt.matrixL();
  std::vector<double> phi(n);
  double ellipse_sq = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 q = L.transpose() * (Vec2(p.row(static_cast<Eigen::Index>(i)).transpose()) - centre);
    phi[i] = std::atan2(q(1), q(0));
    ellipse_sq += (q.norm() - 1) * (q.norm() - 1);
  }
  const double ellipse_residual = std::sqrt(ellipse_sq / static_cast<double>(n));
  if (!(ellipse_residual <= options.max_ellipse_residual)) {
    std::ostringstream m;
    m << "the cameras do not turn about one axis: their action off the axis is far from an "
         "ellipse (residual " << ellipse_residual << ", at most " << options.max_ellipse_residual << ")";
    return Status::Failed(m.str());
  }
  std::vector<double> theta(n);
  for (std::size_t i = 0; i < n; ++i) theta[i] = WrapAngle(phi[i] - phi[0]);
  // Turning forward: most steps between consecutive frames positive.
  int forward = 0;
  for (std::size_t i = 1; i < n; ++i) forward += WrapAngle(theta[i] - theta[i - 1]) < kPi ? 1 : -1;
  if (forward < 0) {
    for (double& t : theta) t = WrapAngle(-t);
  }
  // 3. H = [h1 h2 S] and A = [a1 a2 A34] with Q_i H = A G(θ_i).
  MatX E(static_cast<Eigen::Index>(6 * n), 14);
  E.setZero();
  Eigen::Matrix<double, 3, 2> A34 = Eigen::Matrix<double, 3, 2>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double c = std::cos(theta[i]), s = std::sin(theta[i]);
    const Eigen::Index r = static_cast<Eigen::Index>(6 * i);
    E.block<3, 4>(r, 0) = Q[i];
    E.block<3, 3>(r, 8) = -c * Mat3::Identity();
    E.block<3, 3>(r, 11) = -s * Mat3::Identity();
    E.block<3, 4>(r + 3, 4) = Q[i];
    E.block<3, 3>(r + 3, 8) = s * Mat3::Identity();
    E.block<3, 3>(r + 3, 11) = -c * Mat3::Identity();
    A34 += Q[i] * S / static_cast<double>(n);
  }
  const Svd e_svd = ComputeSvd(E, Eigen::ComputeThinV);
  const Eigen::Matrix<double, 14, 1> z = e_svd.V.col(13);
  Mat4 H;
  H << z.segment<4>(0), z.segment<4>(4), S;
  // The gauge leaves (h1, h2) a free scale against S: comparable columns.
  const double hs = H.leftCols<2>().norm() / std::sqrt(2.0);
  H.leftCols<2>() /= hs;
  Mat34 A;
  A << z.segment<3>(8) / hs, z.segment<3>(11) / hs, A34;
  const Eigen::Vector4d h_sv = Eigen::JacobiSVD<Mat4>(H).singularValues();
  if (!(h_sv(3) > 1e-10 * h_sv(0))) {
    return Status::Failed("the turntable frame is singular: the cameras' axis and turning are not "
                          "independent (a degenerate motion)");
  }
  TurntableFit fit;
  fit.axis_residual = axis_residual;
  fit.plane_residual = plane_residual;
  fit.ellipse_residual = ellipse_residual;
  fit.frame = W_inverse * H;
  fit.model.A = T.inverse() * A;
  fit.model.A /= fit.model.A.norm();
  fit.model.angles_rad.assign(cameras.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < n; ++i) fit.model.angles_rad[static_cast<std::size_t>(frames[i])] = theta[i];
  fit.model.reference_frame = frames[0];
  return fit;
}

TurntableSummary RefineTurntable(const TurntableOptions& options, const Tracks& observed,
                                 Cameras* cameras, Points4* points, TurntableModel* model_out) {
  // With lenses, `observed` is as they saw it: the fit works on `tracks`,
  // undistorted, the adjustment and the errors on `observed`.
  const std::vector<RadialDistortion>& lenses_in = options.lenses;
  PSFM_CHECK_MSG(lenses_in.empty() || static_cast<int>(lenses_in.size()) == observed.num_frames(),
                 lenses_in.size() << " lenses for " << observed.num_frames() << " frames");
  Tracks undistorted;
  if (!lenses_in.empty()) {
    Result<Tracks> u = UndistortTracks(observed, lenses_in);
    if (!u.ok()) {
      TurntableSummary refused;
      refused.message = u.status().message();
      return refused;
    }
    undistorted = std::move(*u);
  }
  const Tracks& tracks = lenses_in.empty() ? observed : undistorted;
  std::vector<std::array<double, 2>> lens_k(static_cast<std::size_t>(observed.num_frames()));
  for (std::size_t f = 0; f < lenses_in.size(); ++f) lens_k[f] = {lenses_in[f].k1, lenses_in[f].k2};
  const std::vector<int> lens_owner = LensOwners(observed, options.distortion);
  auto lens_block = [&](FrameIndex f) {
    return lens_k[static_cast<std::size_t>(lens_owner[static_cast<std::size_t>(f)])].data();
  };
  // The lenses with the current k.
  auto lenses_now = [&] {
    std::vector<RadialDistortion> out = lenses_in;
    for (std::size_t f = 0; f < out.size(); ++f) {
      const double* kf = lens_block(static_cast<FrameIndex>(f));
      out[f].k1 = kf[0];
      out[f].k2 = kf[1];
    }
    return out;
  };
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  CheckStartFits(__func__, tracks, *cameras, *points);
  TurntableSummary summary;
  auto failed = EarlyExit(&summary, start);
  summary.input_stats = ReprojectionStats(observed, *cameras, *points, lenses_in);
  Result<TurntableFit> fitted = FitTurntable(options, tracks, *cameras, *points);
  if (!fitted.ok()) return failed(fitted.status().message());
  summary.fit = *fitted;
  TurntableModel model = fitted->model;
  // Column by column: a NaN point stays NaN without touching the others.
  Points4 X = fitted->frame.inverse() * *points;
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const double norm = X.col(j).norm();
    if (norm > 0 && std::isfinite(norm)) X.col(j) /= norm;
  }
  summary.initial_stats = ReprojectionStats(observed, model.cameras(), X, lenses_in);

  // Bundle adjustment in one conditioned image frame, residuals in pixels.
  const Mat3 T = CommonImageConditioning(tracks);
  const double px_per_unit = 1.0 / T(0, 0);
  Mat34 Ac = T * model.A;
  Ac /= Ac.norm();
  Eigen::Matrix<double, 12, 1> a;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) a(4 * i + j) = Ac(i, j);
  }
  std::vector<double> theta = model.angles_rad;
  const std::unique_ptr<ceres::LossFunction> loss = MakeCeresLoss(options.loss, options.loss_scale_px);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::SphereManifold<12> camera_sphere;
  ceres::SphereManifold<4> point_sphere;
  std::int64_t adjusted = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const auto obs = tracks.track_observations(t);
    if (!X.col(t).allFinite() || X.col(t).norm() == 0) continue;
    int usable = 0;
    for (std::int32_t k : obs) usable += std::isfinite(theta[static_cast<std::size_t>(tracks.observation(k).frame)]) ? 1 : 0;
    if (usable < 2) continue;
    for (std::int32_t k : obs) {
      const Observation& o = tracks.observation(k);
      double* th = &theta[static_cast<std::size_t>(o.frame)];
      if (!std::isfinite(*th)) continue;
      if (!lenses_in.empty()) {
        // The observation as the lens saw it, and the lens, in the conditioned frame.
        const Observation& seen = observed.observation(k);
        const Vec3 x = T * Vec3(seen.x, seen.y, 1.0);
        const RadialDistortion& lens = lenses_in[static_cast<std::size_t>(o.frame)];
        const Vec3 c = T * Vec3(lens.centre.x(), lens.centre.y(), 1.0);
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<DistortedTurntableResidual, 2, 12, 1, 4, 2>(
                new DistortedTurntableResidual{x(0), x(1), px_per_unit, {c(0), c(1)},
                                               lens.unit * T(0, 0)}),
            loss.get(), a.data(), th, X.col(t).data(), lens_block(o.frame));
      } else {
        const Vec3 x = T * Vec3(o.x, o.y, 1.0);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TurntableResidual, 2, 12, 1, 4>(
                                     new TurntableResidual{x(0), x(1), px_per_unit}),
                                 loss.get(), a.data(), th, X.col(t).data());
      }
      ++adjusted;
    }
    problem.SetManifold(X.col(t).data(), &point_sphere);
  }
  if (adjusted == 0) return failed("no track is seen by two cameras of the turntable");
  problem.SetManifold(a.data(), &camera_sphere);
  problem.SetParameterBlockConstant(&theta[static_cast<std::size_t>(model.reference_frame)]);
  for (FrameIndex f = 0; f < static_cast<FrameIndex>(lenses_in.size()); ++f) {
    double* kf = lens_block(f);
    if (!problem.HasParameterBlock(kf)) continue;
    const bool held = options.distortion == DistortionModel::kNone ||
                      ((options.distortion == DistortionModel::kPerFrame ||
                        options.distortion == DistortionModel::kPerCamera) &&
                       std::find(options.held_lenses.begin(), options.held_lenses.end(), f) !=
                           options.held_lenses.end());
    if (held) problem.SetParameterBlockConstant(kf);
  }

  ceres::Solver::Options solver = CeresSolverOptions(options);
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  const bool least_squares = options.loss == RobustLoss::kNone;
  {
    IterationRecord r0;
    r0.SetErrors(summary.initial_stats);
    if (least_squares) r0.cost = summary.initial_stats.sum_squared_px2 / 2;
    summary.history.push_back(r0);
    if (options.callback) options.callback(r0);
  }
  RecordingCallback callback(options.callback, adjusted, least_squares, &summary.history);
  solver.callbacks.push_back(&callback);
  solver.update_state_every_iteration = false;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver, &problem, &ceres_summary);
  if (!ceres_summary.IsSolutionUsable()) {
    return failed("the turntable bundle adjustment failed: " + ceres_summary.message);
  }
  summary.iterations = static_cast<int>(ceres_summary.iterations.size()) - 1;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) Ac(i, j) = a(4 * i + j);
  }
  model.A = T.inverse() * Ac;
  const double scale = model.A.norm();
  model.A /= scale;
  for (double& t : theta) {
    if (std::isfinite(t)) t = WrapAngle(t);
  }
  model.angles_rad = theta;
  const Cameras result = model.cameras();
  if (!lenses_in.empty()) summary.lenses = lenses_now();
  summary.final_stats = ReprojectionStats(observed, result, X, summary.lenses);
  if (!summary.history.empty()) {
    summary.history.back().SetErrors(summary.final_stats);
  }
  const double growth = summary.final_stats.normalized_cost_px / summary.input_stats.normalized_cost_px;
  if (!(summary.final_stats.valid()) ||
      !(growth <= options.max_cost_growth)) {
    std::ostringstream m;
    m << "the tracks do not fit a turntable: its normalized cost is "
      << summary.final_stats.normalized_cost_px << " px against " << summary.input_stats.normalized_cost_px
      << " px for the free reconstruction (at most " << options.max_cost_growth << " times)";
    return failed(m.str());
  }
  summary.termination = callback.stopped ? Termination::kUserStopped
                        : ceres_summary.termination_type == ceres::NO_CONVERGENCE
                            ? Termination::kMaxIterations
                            : Termination::kConverged;
  summary.message = ceres_summary.message;
  summary.success = true;
  for (double t : theta) summary.angles_deg.push_back(t * 180 / kPi);
  *cameras = result;
  *points = X;
  if (model_out) *model_out = model;
  summary.time_s = SecondsSince(start);
  return summary;
}

}  // namespace psfm
