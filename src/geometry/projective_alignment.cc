#include "psfm/geometry/projective_alignment.h"

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/core/format.h"
#include "psfm/core/row_major.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/transfer_error.h"
#include "psfm/linalg/svd.h"

namespace psfm {

namespace {

// Below this fraction of the largest singular value, the second smallest one of
// a DLT system says the solution is not unique.
constexpr double kRankTolerance = 1e-9;

using Vec16 = Eigen::Matrix<double, 16, 1>;
using Mat16 = Eigen::Matrix<double, 16, 16>;

// Levenberg-Marquardt on the 16 entries of H (conditioned coordinates). The
// scale of H is a gauge the cost does not see (J h = 0): the damping keeps the
// normal equations regular, and h is renormalized after every step.
Mat4 RefineAlignment(const Mat4& H0, const std::vector<Vec4>& p, const std::vector<Vec3>& q,
                     const PointAlignmentOptions& options) {
  Vec16 h = RowMajorVector(H0).normalized();
  double cost = SumSquaredTransferError<3>(FromRowMajor<4, 4>(h), p, q);
  if (!std::isfinite(cost)) return H0;
  double lambda = 1e-6;
  for (int iteration = 0; iteration < options.max_refinement_iterations && cost > 0.0; ++iteration) {
    Mat16 JtJ = Mat16::Zero();
    Vec16 Jtr = Vec16::Zero();
    const Mat4 H = FromRowMajor<4, 4>(h);
    for (std::size_t j = 0; j < p.size(); ++j) {
      const Vec4 a = H * p[j];
      const Vec3 y = a.head<3>() / a(3);
      const Vec3 r = y - q[j];
      // d y_i / d(row i of H) = p^T / a_3;  d y_i / d(row 3 of H) = -y_i p^T / a_3.
      Eigen::Matrix<double, 3, 16> J = Eigen::Matrix<double, 3, 16>::Zero();
      const Eigen::RowVector4d pt = p[j].transpose() / a(3);
      for (int i = 0; i < 3; ++i) {
        J.block<1, 4>(i, 4 * i) = pt;
        J.block<1, 4>(i, 12) = -y(i) * pt;
      }
      JtJ.noalias() += J.transpose() * J;
      Jtr.noalias() += J.transpose() * r;
    }
    bool accepted = false;
    for (int attempt = 0; attempt < 20 && !accepted; ++attempt) {
      Mat16 A = JtJ;
      A.diagonal() += lambda * (JtJ.diagonal().array() + 1e-12 * JtJ.diagonal().maxCoeff()).matrix();
      const Vec16 step = A.ldlt().solve(-Jtr);
      const Vec16 candidate = (h + step).normalized();
      const double candidate_cost = SumSquaredTransferError<3>(FromRowMajor<4, 4>(candidate), p, q);
      if (candidate.allFinite() && candidate_cost < cost) {
        const double decrease = (cost - candidate_cost) / cost;
        h = candidate;
        cost = candidate_cost;
        lambda = std::max(lambda / 10.0, 1e-12);
        accepted = true;
        if (decrease < options.relative_cost_tolerance) return FromRowMajor<4, 4>(h);
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) break;
  }
  return FromRowMajor<4, 4>(h);
}

}  // namespace

Result<Mat4> AlignPointsProjective(const Points4& from, const Points3& to,
                                   const PointAlignmentOptions& options) {
  PSFM_CHECK_MSG(from.cols() == to.cols(),
                 from.cols() << " points to align with " << to.cols() << " points");
  std::vector<Vec4> p;
  std::vector<Vec3> q;
  for (Eigen::Index j = 0; j < from.cols(); ++j) {
    if (!from.col(j).allFinite() || !to.col(j).allFinite() || from.col(j).isZero(0.0)) continue;
    p.push_back(from.col(j));
    q.push_back(to.col(j));
  }
  const std::size_t n = p.size();
  if (n < 5) {
    return Status::Failed("projective alignment needs at least 5 finite correspondences, got " +
                          std::to_string(n));
  }

  const Result<Mat4> conditioning = SpanningConditioning3D(
      p, kRankTolerance, "projective alignment: the " + std::to_string(n) + " points to align",
      "the transformation");
  if (!conditioning.ok()) return conditioning.status();
  const Mat4& T_from = *conditioning;
  const Mat4 T_to = HartleyTransform3D(q);
  const double s_to = T_to(0, 0);
  for (std::size_t j = 0; j < n; ++j) {
    p[j] = (T_from * p[j]).normalized();
    q[j] = s_to * q[j] + T_to.block<3, 1>(0, 3);
  }

  // (h_i·p) - q_i (h_3·p) = 0 for i = 0, 1, 2.
  Eigen::Matrix<double, Eigen::Dynamic, 16> A(3 * static_cast<Eigen::Index>(n), 16);
  A.setZero();
  for (std::size_t j = 0; j < n; ++j) {
    for (int i = 0; i < 3; ++i) {
      const Eigen::Index r = 3 * static_cast<Eigen::Index>(j) + i;
      A.block<1, 4>(r, 4 * i) = p[j].transpose();
      A.block<1, 4>(r, 12) = -q[j](i) * p[j].transpose();
    }
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (!(sigma(14) > kRankTolerance * sigma(0))) {
    return Status::Failed("projective alignment: degenerate configuration of " +
                          std::to_string(n) +
                          " points (σ15/σ1 = " + SignificantDigits(sigma(14) / sigma(0)) + ")");
  }
  Mat4 H = FromRowMajor<4, 4>(svd.V.col(15));
  if (options.max_refinement_iterations > 0) H = RefineAlignment(H, p, q, options);

  // q' = T_to q and p' ~ T_from p: H = T_to^{-1} H' T_from.
  Mat4 T_to_inverse = Mat4::Identity();
  T_to_inverse.topLeftCorner<3, 3>() /= s_to;
  T_to_inverse.block<3, 1>(0, 3) = -T_to.block<3, 1>(0, 3) / s_to;
  H = T_to_inverse * H * T_from;
  H /= H.norm();
  if (!H.allFinite()) return Status::Failed("projective alignment: non-finite transformation");
  return H;
}

Result<Mat4> AlignCamerasProjective(const Cameras& from, const Cameras& to) {
  PSFM_CHECK_MSG(from.size() == to.size(),
                 from.size() << " cameras to align with " << to.size() << " cameras");
  const std::size_t n = from.size();
  if (n < 2) {
    return Status::Failed("camera alignment needs at least 2 cameras, got " + std::to_string(n));
  }
  // vec(to_i H) = K_i vec(H) must be parallel to b = vec(from_i) / |from_i|:
  // (I - b b^T) K_i vec(H) = 0. Column-major vec: vec(A X) = (I_4 ⊗ A) vec(X).
  Eigen::Matrix<double, Eigen::Dynamic, 16> A(12 * static_cast<Eigen::Index>(n), 16);
  for (std::size_t i = 0; i < n; ++i) {
    const double nf = from[i].norm(), nt = to[i].norm();
    if (!(nf > 0.0) || !(nt > 0.0) || !std::isfinite(nf) || !std::isfinite(nt)) {
      return Status::Failed("camera alignment: camera " + std::to_string(i) +
                            " is zero or not finite");
    }
    const Mat34 F = from[i] / nf, T = to[i] / nt;
    Vec12 b;
    for (int c = 0; c < 4; ++c) b.segment<3>(3 * c) = F.col(c);
    Eigen::Matrix<double, 12, 16> K = Eigen::Matrix<double, 12, 16>::Zero();
    for (int c = 0; c < 4; ++c) K.block<3, 4>(3 * c, 4 * c) = T;
    A.block<12, 16>(12 * static_cast<Eigen::Index>(i), 0) =
        (Mat12::Identity() - b * b.transpose()) * K;
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (!(sigma(14) > kRankTolerance * sigma(0))) {
    return Status::Failed("camera alignment: degenerate configuration of " + std::to_string(n) +
                          " cameras (σ15/σ1 = " + SignificantDigits(sigma(14) / sigma(0)) + ")");
  }
  const Vec16 h = svd.V.col(15);
  Mat4 H;
  for (int c = 0; c < 4; ++c) H.col(c) = h.segment<4>(4 * c);  // column-major vec
  return Mat4(H / H.norm());
}

// Below this σ ratio the common points do not determine the homography.
constexpr double kHomography3DTolerance = 1e-9;

Result<Mat4> EstimateHomography3D(const std::vector<Vec4>& from, const std::vector<Vec4>& to) {
  PSFM_CHECK(from.size() == to.size());
  const std::size_t n = from.size();
  if (n < 5) {
    return Status::Failed("a homography of P^3 needs at least 5 common points, got " +
                          std::to_string(n));
  }
  double spread_from = 0.0, spread_to = 0.0;
  const Mat4 T_from = ProjectiveConditioning3D(from, &spread_from);
  const Mat4 T_to = ProjectiveConditioning3D(to, &spread_to);
  if (spread_from < kHomography3DTolerance || spread_to < kHomography3DTolerance) {
    return Status::Failed("the " + std::to_string(n) +
                          " common points are coplanar: they do not determine a homography of "
                          "P^3");
  }
  static constexpr int kPairs[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  Eigen::Matrix<double, Eigen::Dynamic, 16> A(6 * static_cast<Eigen::Index>(n), 16);
  A.setZero();
  for (std::size_t j = 0; j < n; ++j) {
    const Vec4 a = (T_from * from[j]).normalized();
    const Vec4 b = (T_to * to[j]).normalized();
    if (!a.allFinite() || !b.allFinite()) {
      return Status::Failed("homography of P^3: point " + std::to_string(j) +
                            " is zero or not finite");
    }
    for (int e = 0; e < 6; ++e) {
      const int i = kPairs[e][0], k = kPairs[e][1];
      // b_i (H a)_k - b_k (H a)_i = 0.
      const Eigen::Index r = 6 * static_cast<Eigen::Index>(j) + e;
      A.block<1, 4>(r, 4 * k) += b(i) * a.transpose();
      A.block<1, 4>(r, 4 * i) -= b(k) * a.transpose();
    }
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (!(sigma(14) > kHomography3DTolerance * sigma(0))) {
    return Status::Failed("homography of P^3: the " + std::to_string(n) +
                          " common points do not determine it (degenerate configuration)");
  }
  const Eigen::Matrix<double, 16, 1> h = svd.V.col(15);
  Mat4 H = FromRowMajor<4, 4>(h);
  H = T_to.fullPivLu().solve(H * T_from);
  const double norm = H.norm();
  if (!(norm > 0.0) || !H.allFinite()) {
    return Status::Failed("homography of P^3: non-finite result");
  }
  return Mat4(H / norm);
}

}  // namespace psfm
