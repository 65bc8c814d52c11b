#include "psfm/geometry/fundamental.h"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "psfm/geometry/homography.h"
#include "psfm/geometry/normalization.h"
#include "psfm/linalg/svd.h"

namespace psfm {

Result<Mat3> EstimateFundamental8Point(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2) {
  PSFM_CHECK_MSG(x1.size() == x2.size(), x1.size() << " vs " << x2.size() << " points");
  const std::size_t n = x1.size();
  if (n < 8) {
    return Status::Failed("the 8-point algorithm needs at least 8 correspondences, got " +
                          std::to_string(n));
  }
  const Mat3 T1 = HartleyTransform2D(x1), T2 = HartleyTransform2D(x2);
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(n, 9);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 a = T1 * x1[k].homogeneous(), b = T2 * x2[k].homogeneous();
    // Row of b ᵀ F a = 0 in the row-major entries of F.
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(static_cast<Eigen::Index>(k), 3 * r + c) = b(r) * a(c);
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const VecX& s = svd.singular_values;
  // The null space must be one-dimensional: s(7) is the second-smallest
  // singular value (the smallest of all with exactly 8 points, whose null
  // space is then the 9th column of the full V).
  if (s(7) <= 1e-12 * s(0)) {
    return Status::Failed("degenerate correspondences: they do not determine F (points on a "
                          "plane or a critical surface, or repeated)");
  }
  const Eigen::Matrix<double, 9, 1> f = svd.V.col(8);
  Mat3 F;
  F << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  // Nearest rank-2 matrix.
  Eigen::JacobiSVD<Mat3> svd3(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 d = svd3.singularValues();
  d(2) = 0.0;
  F = svd3.matrixU() * d.asDiagonal() * svd3.matrixV().transpose();
  F = T2.transpose() * F * T1;
  return Mat3(F / F.norm());
}

namespace {

// F = T2ᵀ U diag(1, s, 0) Vᵀ T1: the parameters of RefineFundamentalSampson
// in Hartley-conditioned coordinates (T1, T2), so that the rotations' steps
// are of comparable size.
struct OrthonormalFundamental {
  Mat3 U, V;
  double s = 0.0;
  Mat3 InPixels(const Mat3& T1, const Mat3& T2) const {
    return T2.transpose() * U * Vec3(1.0, s, 0.0).asDiagonal() * V.transpose() * T1;
  }
  OrthonormalFundamental Plus(const Eigen::Matrix<double, 7, 1>& d) const {
    OrthonormalFundamental r = *this;
    const Vec3 w1 = d.head<3>(), w2 = d.segment<3>(3);
    if (w1.norm() > 0) r.U = U * Eigen::AngleAxisd(w1.norm(), w1.normalized()).toRotationMatrix();
    if (w2.norm() > 0) r.V = V * Eigen::AngleAxisd(w2.norm(), w2.normalized()).toRotationMatrix();
    r.s = s + d(6);
    return r;
  }
};

double Huber(double r, double c) {
  const double a = std::abs(r);
  return a <= c ? 0.5 * r * r : c * (a - 0.5 * c);
}

}  // namespace

Mat3 RefineFundamentalSampson(const Mat3& start, const std::vector<Vec2>& x1,
                              const std::vector<Vec2>& x2, int max_iterations) {
  PSFM_CHECK_MSG(x1.size() == x2.size(), x1.size() << " vs " << x2.size() << " points");
  const std::size_t n = x1.size();
  const Mat3 start_unit = start / start.norm();
  if (n < 8 || !start_unit.allFinite()) return start_unit;
  const Mat3 T1 = HartleyTransform2D(x1), T2 = HartleyTransform2D(x2);
  const Mat3 conditioned = T2.inverse().transpose() * start_unit * T1.inverse();
  Eigen::JacobiSVD<Mat3> svd(conditioned, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sigma = svd.singularValues();
  if (!(sigma(0) > 0.0)) return start_unit;
  OrthonormalFundamental x{svd.matrixU(), svd.matrixV(), sigma(1) / sigma(0)};

  auto distances = [&](const OrthonormalFundamental& p, VecX* r) {
    const Mat3 F = p.InPixels(T1, T2);
    r->resize(static_cast<Eigen::Index>(n));
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 a = x1[j].homogeneous(), b = x2[j].homogeneous();
      const Vec3 Fa = F * a, Ftb = F.transpose() * b;
      const double d = std::sqrt(Fa(0) * Fa(0) + Fa(1) * Fa(1) + Ftb(0) * Ftb(0) + Ftb(1) * Ftb(1));
      (*r)(static_cast<Eigen::Index>(j)) = d > 0.0 ? b.dot(Fa) / d : 0.0;
    }
  };
  VecX r;
  distances(x, &r);
  // Huber's threshold from the start's robust spread (1.4826 MAD about 0).
  std::vector<double> magnitude(n);
  for (std::size_t j = 0; j < n; ++j) magnitude[j] = std::abs(r(static_cast<Eigen::Index>(j)));
  std::nth_element(magnitude.begin(), magnitude.begin() + n / 2, magnitude.end());
  const double c = std::max(0.5, 3.0 * 1.4826 * magnitude[n / 2]);
  auto cost = [&](const VecX& res) {
    double sum = 0.0;
    for (Eigen::Index j = 0; j < res.size(); ++j) sum += Huber(res(j), c);
    return sum;
  };
  double current = cost(r);
  if (!std::isfinite(current)) return start_unit;
  double lambda = 1e-3;
  Eigen::Matrix<double, Eigen::Dynamic, 7> J(static_cast<Eigen::Index>(n), 7);
  VecX plus, minus;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    // Central differences: 7 parameters, a diagnostic's few hundred points.
    for (int k = 0; k < 7; ++k) {
      Eigen::Matrix<double, 7, 1> h = Eigen::Matrix<double, 7, 1>::Zero();
      h(k) = 1e-6;
      distances(x.Plus(h), &plus);
      distances(x.Plus(-h), &minus);
      J.col(k) = (plus - minus) / 2e-6;
    }
    // Huber as iteratively reweighted least squares: weight min(1, c / |r|).
    VecX w(r.size());
    for (Eigen::Index j = 0; j < r.size(); ++j) w(j) = std::abs(r(j)) <= c ? 1.0 : c / std::abs(r(j));
    const Eigen::Matrix<double, 7, 7> JtJ = J.transpose() * w.asDiagonal() * J;
    const Eigen::Matrix<double, 7, 1> g = J.transpose() * w.cwiseProduct(r);
    bool improved = false;
    while (lambda < 1e10) {
      Eigen::Matrix<double, 7, 7> A = JtJ;
      A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 7, 1> step = A.ldlt().solve(-g);
      if (!step.allFinite()) break;
      const OrthonormalFundamental candidate = x.Plus(step);
      VecX rc;
      distances(candidate, &rc);
      const double next = cost(rc);
      if (std::isfinite(next) && next < current) {
        const double decrease = (current - next) / current;
        x = candidate;
        r = rc;
        current = next;
        lambda = std::max(1e-12, lambda / 10);
        improved = decrease > 1e-10;
        break;
      }
      lambda *= 10;
    }
    if (!improved) break;
  }
  const Mat3 F = x.InPixels(T1, T2);
  return F / F.norm();
}

Result<Mat3> EstimateFundamentalSampson(const std::vector<Vec2>& x1,
                                        const std::vector<Vec2>& x2) {
  PSFM_CHECK_MSG(x1.size() == x2.size(), x1.size() << " vs " << x2.size() << " points");
  const std::size_t n = x1.size();
  std::vector<Mat3> starts;
  if (const Result<Mat3> eight = EstimateFundamental8Point(x1, x2); eight.ok()) {
    starts.push_back(*eight);
  }
  Mat3 H;
  if (n >= 8 && EstimateHomography2D(x1, x2, &H)) {
    // x2ᵀ [e2]x H x1 = e2 · (H x1 × x2) = 0, conditioned in the second view.
    const Mat3 T2 = HartleyTransform2D(x2);
    const Mat3 Hc = T2 * H;
    Mat3 normal = Mat3::Zero();
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 l = (Hc * x1[j].homogeneous()).cross(T2 * x2[j].homogeneous());
      const double norm = l.norm();
      if (norm > 0.0) normal += (l / norm) * (l / norm).transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Mat3> eigen(normal);
    const Vec3 e2 = eigen.eigenvectors().col(0);
    // F in pixels: x2ᵀ T2ᵀ [e2]x T2 H x1.
    const Mat3 F = T2.transpose() * CrossProductMatrix(e2) * Hc;
    if (F.allFinite() && F.norm() > 0.0) starts.push_back(F / F.norm());
  }
  if (starts.empty()) {
    return Status::Failed("neither the 8-point algorithm nor a homography fits the correspondences");
  }
  Mat3 best;
  double best_median = std::numeric_limits<double>::infinity();
  std::vector<double> d(n);
  for (const Mat3& start : starts) {
    const Mat3 F = RefineFundamentalSampson(start, x1, x2);
    for (std::size_t j = 0; j < n; ++j) d[j] = SampsonSquared(F, x1[j], x2[j]);
    std::nth_element(d.begin(), d.begin() + n / 2, d.end());
    if (d[n / 2] < best_median) {
      best_median = d[n / 2];
      best = F;
    }
  }
  return best;
}

double SampsonSquared(const Mat3& F, const Vec2& x1, const Vec2& x2) {
  const Vec3 a = x1.homogeneous(), b = x2.homogeneous();
  const Vec3 Fa = F * a, Ftb = F.transpose() * b;
  const double e = b.dot(Fa);
  const double d = Fa(0) * Fa(0) + Fa(1) * Fa(1) + Ftb(0) * Ftb(0) + Ftb(1) * Ftb(1);
  if (!(d > 0.0)) return std::numeric_limits<double>::infinity();
  return e * e / d;
}

Vec3 EpipoleInFirstView(const Mat3& F) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullV);
  return svd.matrixV().col(2);
}

Vec3 EpipoleInSecondView(const Mat3& F) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU);
  return svd.matrixU().col(2);
}

Mat3 CrossProductMatrix(const Vec3& v) {
  Mat3 m;
  m << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return m;
}

void CanonicCameras(const Mat3& F, Mat34* P1, Mat34* P2) {
  PSFM_CHECK(P1 != nullptr && P2 != nullptr);
  const Vec3 e2 = EpipoleInSecondView(F);
  *P1 = Mat34::Zero();
  P1->leftCols<3>().setIdentity();
  P2->leftCols<3>() = CrossProductMatrix(e2) * F;
  P2->col(3) = e2;
}

Mat3 FundamentalFromCameras(const Mat34& P1, const Mat34& P2) {
  const Svd svd = ComputeSvd(P1, Eigen::ComputeFullV);
  const Vec4 C1 = svd.V.col(3);
  const Eigen::Matrix<double, 4, 3> pinv =
      P1.transpose() * (P1 * P1.transpose()).inverse();
  const Mat3 F = CrossProductMatrix(P2 * C1) * P2 * pinv;
  return F / F.norm();
}

}  // namespace psfm
