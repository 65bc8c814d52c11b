#include "psfm/geometry/optimal_triangulation.h"

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "psfm/geometry/triangulation.h"

namespace psfm {
namespace {

// Polynomials as coefficient arrays, lowest degree first.
using Poly = std::vector<double>;

Poly Multiply(const Poly& a, const Poly& b) {
  Poly c(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}
Poly Add(Poly a, const Poly& b, double scale = 1.0) {
  if (a.size() < b.size()) a.resize(b.size(), 0.0);
  for (std::size_t i = 0; i < b.size(); ++i) a[i] += scale * b[i];
  return a;
}

// Real parts of the roots, from the eigenvalues of the companion matrix (the
// leading coefficients that vanish relative to the rest are dropped first).
// Real parts of complex roots are kept as candidates too: with rounding, a
// double real root can come out as a complex pair, and evaluating the cost at
// a few extra points is harmless.
std::vector<double> RootCandidates(Poly p) {
  double scale = 0.0;
  for (double c : p) scale = std::max(scale, std::abs(c));
  while (p.size() > 1 && std::abs(p.back()) <= 1e-14 * scale) p.pop_back();
  const int n = static_cast<int>(p.size()) - 1;
  std::vector<double> roots;
  if (n < 1) return roots;
  MatX companion = MatX::Zero(n, n);
  for (int i = 1; i < n; ++i) companion(i, i - 1) = 1.0;
  for (int i = 0; i < n; ++i) companion(i, n - 1) = -p[i] / p[n];
  Eigen::EigenSolver<MatX> eig(companion, false);
  if (eig.info() != Eigen::Success) return roots;
  for (int i = 0; i < n; ++i) {
    const double r = eig.eigenvalues()(i).real();
    if (std::isfinite(r)) roots.push_back(r);
  }
  return roots;
}

// The closest point to the origin on the line (a, b, c): a x + b y + c = 0.
Vec3 ClosestToOrigin(const Vec3& l) { return Vec3(-l(0) * l(2), -l(1) * l(2), l(0) * l(0) + l(1) * l(1)); }

}  // namespace

Result<CorrectedCorrespondence> CorrectCorrespondence(const Mat3& F_in, const Vec2& x1, const Vec2& x2) {
  if (!F_in.allFinite() || !x1.allFinite() || !x2.allFinite()) {
    return Status::Failed("optimal triangulation: non-finite input");
  }
  Eigen::JacobiSVD<Mat3> svd(F_in, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 s = svd.singularValues();
  if (!(s(1) > 1e-12 * s(0))) return Status::Failed("optimal triangulation: F has rank < 2");
  // Move both measured points to the origin: the polynomial below measures
  // distances from there.
  Mat3 T1 = Mat3::Identity(), T2 = Mat3::Identity();
  T1.col(2).head<2>() = -x1;
  T2.col(2).head<2>() = -x2;
  Mat3 T1inv = Mat3::Identity(), T2inv = Mat3::Identity();
  T1inv.col(2).head<2>() = x1;
  T2inv.col(2).head<2>() = x2;
  // The exact rank-2 part (rounding in the caller's F would make the epipoles inexact).
  const Mat3 F2 = svd.matrixU() * Vec3(s(0), s(1), 0.0).asDiagonal() * svd.matrixV().transpose();
  Mat3 F = T2inv.transpose() * F2 * T1inv;
  // Epipoles e1 (F e1 = 0), e2 (Fᵀ e2 = 0) of the translated F, scaled so that
  // e_x² + e_y² = 1; a measured point at its epipole has e_x = e_y = 0.
  Eigen::JacobiSVD<Mat3> svdF(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 e1 = svdF.matrixV().col(2), e2 = svdF.matrixU().col(2);
  const double n1 = std::hypot(e1(0), e1(1)), n2 = std::hypot(e2(0), e2(1));
  if (!(n1 > 1e-12 * std::abs(e1(2))) || !(n2 > 1e-12 * std::abs(e2(2)))) {
    return Status::Failed("optimal triangulation: a measured point lies at its epipole");
  }
  e1 /= n1;
  e2 /= n2;
  // Rotations taking the epipoles to (1, 0, f) and (1, 0, f').
  Mat3 R1, R2;
  R1 << e1(0), e1(1), 0, -e1(1), e1(0), 0, 0, 0, 1;
  R2 << e2(0), e2(1), 0, -e2(1), e2(0), 0, 0, 0, 1;
  F = R2 * F * R1.transpose();
  const double f1 = e1(2), f2 = e2(2);
  const double a = F(1, 1), b = F(1, 2), c = F(2, 1), d = F(2, 2);
  // Over the pencil of epipolar lines through e1 parametrized by t, the cost
  // s(t) = t² / (1 + f1² t²) + (c t + d)² / ((a t + b)² + f2² (c t + d)²);
  // its stationary points are the roots of
  // g(t) = t ((a t + b)² + f2² (c t + d)²)² − (a d − b c) (1 + f1² t²)² (a t + b) (c t + d).
  const Poly at_b = {b, a}, ct_d = {d, c};
  const Poly q = Add(Multiply(at_b, at_b), Multiply(ct_d, ct_d), f2 * f2);
  const Poly one_f = {1.0, 0.0, f1 * f1};
  const Poly g = Add(Multiply(Poly{0.0, 1.0}, Multiply(q, q)),
                     Multiply(Multiply(Multiply(one_f, one_f), at_b), ct_d), -(a * d - b * c));
  auto cost = [&](double t) {
    const double u = a * t + b, v = c * t + d;
    return t * t / (1.0 + f1 * f1 * t * t) + v * v / (u * u + f2 * f2 * v * v);
  };
  // t = ∞ (the line through e1 and the origin's direction (0, 1, 0)): the limit of s.
  double best_t = std::numeric_limits<double>::infinity();
  double best = 1.0 / (f1 * f1) + c * c / (a * a + f2 * f2 * c * c);
  if (!std::isfinite(best)) best = std::numeric_limits<double>::infinity();
  for (double t : RootCandidates(g)) {
    const double value = cost(t);
    if (value < best) {
      best = value;
      best_t = t;
    }
  }
  Vec3 l1, l2;
  if (std::isfinite(best_t)) {
    l1 = Vec3(best_t * f1, 1.0, -best_t);
    l2 = Vec3(-f2 * (c * best_t + d), a * best_t + b, c * best_t + d);
  } else {
    l1 = Vec3(f1, 0.0, -1.0);
    l2 = Vec3(-f2 * c, a, c);
  }
  Vec3 y1 = ClosestToOrigin(l1), y2 = ClosestToOrigin(l2);
  y1 = T1inv * R1.transpose() * y1;
  y2 = T2inv * R2.transpose() * y2;
  if (!(std::abs(y1(2)) > 0.0) || !(std::abs(y2(2)) > 0.0)) {
    return Status::Failed("optimal triangulation: the corrected point is at infinity");
  }
  CorrectedCorrespondence out;
  out.x1 = y1.hnormalized();
  out.x2 = y2.hnormalized();
  out.squared_error = (out.x1 - x1).squaredNorm() + (out.x2 - x2).squaredNorm();
  if (!out.x1.allFinite() || !out.x2.allFinite()) {
    return Status::Failed("optimal triangulation: the corrected point is not finite");
  }
  return out;
}

Result<Vec4> TriangulateOptimalTwoView(const Mat3& F, const Mat34& P1, const Mat34& P2,
                                       const Vec2& x1, const Vec2& x2) {
  Result<CorrectedCorrespondence> corrected = CorrectCorrespondence(F, x1, x2);
  if (!corrected.ok()) return corrected.status();
  return TriangulateLinear({P1, P2}, {corrected->x1, corrected->x2});
}

}  // namespace psfm
