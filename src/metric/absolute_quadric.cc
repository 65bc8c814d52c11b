// The absolute dual quadric: the canonical projective frame, Pollefeys' linear
// estimate, the rank-3 PSD factor and the nonlinear refinement on the priors.
#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Eigenvalues>

#include "metric_internal.h"
#include "psfm/linalg/svd.h"

namespace psfm::metric_internal {

Mat3 FrameNominal::K() const {
  Mat3 K;
  K << fn, 0, cx, 0, fn, cy, 0, 0, 1;
  return K;
}

Mat4 CanonicalFrame(const Cameras& normalized_cameras, Cameras* canonical, int iterations) {
  Mat4 T = Mat4::Identity();
  *canonical = normalized_cameras;
  for (int it = 0; it < iterations; ++it) {
    Mat4 S = Mat4::Zero();
    for (Mat34& C : *canonical) {
      const double n = C.norm();
      if (n > 0) C /= n;
      S += C.transpose() * C;
    }
    Eigen::SelfAdjointEigenSolver<Mat4> eig(S);
    const Eigen::Vector4d lambda = eig.eigenvalues().cwiseMax(1e-300);
    const Mat4 S_inv_sqrt =
        eig.eigenvectors() * lambda.cwiseSqrt().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
    T = T * S_inv_sqrt;
    for (Mat34& C : *canonical) C = C * S_inv_sqrt;
    if ((S - Mat4::Identity() * (S.trace() / 4)).norm() < 1e-13 * S.trace()) break;
  }
  for (Mat34& C : *canonical) {
    const double n = C.norm();
    if (n > 0) C /= n;
  }
  return T;
}

namespace {

// q = (Q00, Q11, Q22, Q33, √2 Q01, √2 Q02, √2 Q03, √2 Q12, √2 Q13, √2 Q23):
// ‖q‖ = ‖Q‖_F, so the unit-norm solution is invariant to orthogonal frames.
constexpr int kPairs[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

// Coefficients of ω_ab = c_aᵀ Q c_b in q.
Eigen::Matrix<double, 1, 10> OmegaRow(const Mat34& C, int a, int b) {
  Eigen::Matrix<double, 1, 10> row;
  for (int k = 0; k < 4; ++k) row(k) = C(a, k) * C(b, k);
  for (int p = 0; p < 6; ++p) {
    const int k = kPairs[p][0], l = kPairs[p][1];
    row(4 + p) = (C(a, k) * C(b, l) + C(a, l) * C(b, k)) / std::sqrt(2.0);
  }
  return row;
}

Mat4 QuadricFromVector(const Eigen::Matrix<double, 10, 1>& q) {
  Mat4 Q = Mat4::Zero();
  for (int k = 0; k < 4; ++k) Q(k, k) = q(k);
  for (int p = 0; p < 6; ++p) {
    const int k = kPairs[p][0], l = kPairs[p][1];
    Q(k, l) = Q(l, k) = q(4 + p) / std::sqrt(2.0);
  }
  return Q;
}

}  // namespace

Mat4 LinearAbsoluteQuadric(const Cameras& canonical, int reweighting_iterations,
                           double* null_ratio) {
  const int F = static_cast<int>(canonical.size());
  std::vector<double> nu(F, 1.0);
  Mat4 Q = Mat4::Zero();
  for (int it = 0; it <= reweighting_iterations; ++it) {
    MatX A(6 * F, 10), hard(4 * F, 10);
    for (int i = 0; i < F; ++i) {
      const Mat34& C = canonical[i];
      const double v = nu[i];
      const auto w00 = OmegaRow(C, 0, 0), w11 = OmegaRow(C, 1, 1), w22 = OmegaRow(C, 2, 2);
      // Pollefeys et al.: focal length near nominal (factor 3: 1/9), unit
      // aspect (0.2), zero skew (0.01), principal point at the centre (0.1).
      A.row(6 * i + 0) = (w00 - w22) / (9.0 * v);
      A.row(6 * i + 1) = (w11 - w22) / (9.0 * v);
      A.row(6 * i + 2) = (w00 - w11) / (0.2 * v);
      A.row(6 * i + 3) = OmegaRow(C, 0, 1) / (0.01 * v);
      A.row(6 * i + 4) = OmegaRow(C, 0, 2) / (0.1 * v);
      A.row(6 * i + 5) = OmegaRow(C, 1, 2) / (0.1 * v);
      hard.row(4 * i + 0) = (w00 - w11) / v;
      hard.row(4 * i + 1) = OmegaRow(C, 0, 1) / v;
      hard.row(4 * i + 2) = OmegaRow(C, 0, 2) / v;
      hard.row(4 * i + 3) = OmegaRow(C, 1, 2) / v;
    }
    const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
    const Eigen::Matrix<double, 10, 1> q = svd.V.col(9);
    Q = QuadricFromVector(q);
    double sum_nu = 0;
    for (int i = 0; i < F; ++i) sum_nu += canonical[i].row(2) * Q * canonical[i].row(2).transpose();
    if (sum_nu < 0) Q = -Q;
    for (int i = 0; i < F; ++i) {
      const double v = canonical[i].row(2) * Q * canonical[i].row(2).transpose();
      nu[i] = std::max(std::abs(v), 1e-12);
    }
    if (it == reweighting_iterations && null_ratio) {
      const Svd hs = ComputeSvd(hard);
      const VecX s = hs.singular_values;
      *null_ratio = s(8) > 0 ? s(9) / s(8) : 1.0;
    }
  }
  return Q / Q.norm();
}

bool QuadricFactor(const Mat4& Q, Eigen::Matrix<double, 4, 3>* A, std::string* why) {
  Eigen::SelfAdjointEigenSolver<Mat4> eig(Q);
  // Ascending: the three largest are 1..3.
  const Vec4 lambda = eig.eigenvalues();
  const double largest = lambda(3);
  if (!(largest > 0)) {
    if (why) *why = "the absolute dual quadric has no positive eigenvalue";
    return false;
  }
  for (int k = 0; k < 3; ++k) {
    const double l = std::max(lambda(k + 1), 1e-6 * largest);
    A->col(k) = eig.eigenvectors().col(k + 1) * std::sqrt(l);
  }
  return true;
}

Mat4 UpgradeFromFactor(const Eigen::Matrix<double, 4, 3>& A) {
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullU);
  Mat4 H;
  H.leftCols<3>() = A;
  H.col(3) = svd.U.col(3);
  return H;
}

namespace {

// The calibration in the normalized coordinates of K_n, from ω = C A Aᵀ Cᵀ =
// K Kᵀ (upper-triangular K, Cholesky from the bottom): returns false when ω is
// not positive definite.
template <typename T>
bool CalibrationFromOmega(const T* a, const Mat34& C, T* f, T* skew, T* aspect, T* u, T* v) {
  // CA = C A (3 × 3), a column-major 4 × 3.
  T CA[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      CA[r][c] = T(0);
      for (int k = 0; k < 4; ++k) CA[r][c] += C(r, k) * a[c * 4 + k];
    }
  }
  T w[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      w[r][c] = CA[r][0] * CA[c][0] + CA[r][1] * CA[c][1] + CA[r][2] * CA[c][2];
    }
  }
  if (!(w[2][2] > T(0))) return false;
  const T k33 = sqrt(w[2][2]);
  const T k23 = w[1][2] / k33;
  const T k13 = w[0][2] / k33;
  const T d22 = w[1][1] - k23 * k23;
  if (!(d22 > T(0))) return false;
  const T k22 = sqrt(d22);
  const T k12 = (w[0][1] - k13 * k23) / k22;
  const T d11 = w[0][0] - k12 * k12 - k13 * k13;
  if (!(d11 > T(0))) return false;
  const T k11 = sqrt(d11);
  *f = k11 / k33;
  *skew = k12 / k11;
  *aspect = k22 / k11;
  *u = k13 / k33;
  *v = k23 / k33;
  return true;
}

struct FramePriorResidual {
  FramePriorResidual(const Mat34& C, const PriorSigmas& s) : C(C), s(s) {}
  template <typename T>
  bool operator()(const T* a, T* r) const {
    T f, skew, aspect, u, v;
    if (!CalibrationFromOmega(a, C, &f, &skew, &aspect, &u, &v)) return false;
    r[0] = skew / s.skew;
    r[1] = (aspect - T(1)) / s.aspect;
    r[2] = u / s.principal_point;
    r[3] = v / s.principal_point;
    r[4] = log(f) / s.focal_log;
    return true;
  }
  Mat34 C;
  PriorSigmas s;
};

// log(f_n f̃) equal to the shared log focal length (pixels).
struct SharedFocalResidual {
  SharedFocalResidual(const Mat34& C, double log_fn, double sigma) : C(C), log_fn(log_fn), sigma(sigma) {}
  template <typename T>
  bool operator()(const T* a, const T* log_f, T* r) const {
    T f, skew, aspect, u, v;
    if (!CalibrationFromOmega(a, C, &f, &skew, &aspect, &u, &v)) return false;
    r[0] = (log(f) + T(log_fn) - log_f[0]) / T(sigma);
    return true;
  }
  Mat34 C;
  double log_fn, sigma;
};

}  // namespace

bool RefineQuadric(const Cameras& canonical, const std::vector<FrameNominal>& nominal,
                   const PriorSigmas& sigmas, bool shared, Eigen::Matrix<double, 4, 3>* A,
                   double* cost, std::string* why) {
  const int F = static_cast<int>(canonical.size());
  Eigen::Matrix<double, 4, 3> a = *A / A->norm();
  double log_f = 0;
  if (shared) {
    std::vector<double> logs;
    for (int i = 0; i < F; ++i) {
      double f, s, as, u, v;
      if (CalibrationFromOmega(a.data(), canonical[i], &f, &s, &as, &u, &v)) {
        logs.push_back(std::log(f * nominal[i].fn));
      }
    }
    if (logs.empty()) {
      if (why) *why = "no frame has a positive definite ω* at the start of the refinement";
      return false;
    }
    std::nth_element(logs.begin(), logs.begin() + logs.size() / 2, logs.end());
    log_f = logs[logs.size() / 2];
  }
  ceres::Problem problem;
  for (int i = 0; i < F; ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<FramePriorResidual, 5, 12>(
            new FramePriorResidual(canonical[i], sigmas)),
        nullptr, a.data());
    if (shared) {
      // The shared focal length: tight (0.1 %), the other priors as they are.
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<SharedFocalResidual, 1, 12, 1>(
              new SharedFocalResidual(canonical[i], std::log(nominal[i].fn), 1e-3)),
          nullptr, a.data(), &log_f);
    }
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable() || !a.allFinite()) {
    if (why) *why = "refinement of the absolute dual quadric failed: " + summary.message;
    return false;
  }
  *A = a / a.norm();
  if (cost) *cost = summary.final_cost;
  return true;
}

}  // namespace psfm::metric_internal
