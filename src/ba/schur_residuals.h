// psfm's Schur LM (schur_levenberg_marquardt.h), first of its three jobs:
// the residuals. The cost at an iterate, the Jacobians, gradient and
// undamped blocks of one linearization with Ceres' Jacobi column scaling,
// the embedded point iterations, and the scaled step applied to an iterate.
// ReducedCameraSystem (reduced_camera_system.h) solves the damped normal
// equations they define; GaugeCoarseSpace (gauge_coarse_space.h)
// preconditions them. Private to src/ba: included by
// schur_levenberg_marquardt.cc alone.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "psfm/ba/ceres_loss.h"
#include "psfm/core/check.h"
#include "psfm/core/types.h"
#include "schur_levenberg_marquardt.h"

namespace psfm::ba_internal::schur {

using Mat2x12 = Eigen::Matrix<double, 2, 12>;
using Mat2x3 = Eigen::Matrix<double, 2, 3>;
using Mat2x4 = Eigen::Matrix<double, 2, 4>;
using Mat4x3 = Eigen::Matrix<double, 4, 3>;
using Mat16 = Eigen::Matrix<double, 16, 16>;
using Mat3x16 = Eigen::Matrix<double, 3, 16>;
using Mat3x4 = Eigen::Matrix<double, 3, 4>;
using Eigen::VectorXd;

// ρ(s) and ρ'(s) of the robust loss on s = ‖r‖², by Ceres' own loss
// functions (ba/ceres_loss.h): both back ends minimize the same cost.
class Loss {
 public:
  Loss(RobustLoss kind, double a) : loss_(MakeCeresLoss(kind, a)) {}
  double Rho(double s) const { return Evaluate(s)[0]; }
  double Derivative(double s) const { return Evaluate(s)[1]; }

 private:
  std::array<double, 3> Evaluate(double s) const {
    std::array<double, 3> rho = {s, 1.0, 0.0};  // least squares
    if (loss_ != nullptr) loss_->Evaluate(s, rho.data());
    return rho;
  }
  std::shared_ptr<const ceres::LossFunction> loss_;
};

// An orthonormal basis of the tangent space of the unit sphere at P: the
// columns of the Householder reflection taking P to ±e_a other than a.
inline Mat4x3 TangentBasis(const Vec4& P) {
  int a = 0;
  P.cwiseAbs().maxCoeff(&a);
  Vec4 h = P;
  h(a) += P(a) >= 0.0 ? 1.0 : -1.0;
  const Mat4 H = Mat4::Identity() - (2.0 / h.squaredNorm()) * h * h.transpose();
  Mat4x3 B;
  for (int c = 0, k = 0; c < 4; ++c) {
    if (c != a) B.col(k++) = H.col(c);
  }
  return B;
}

// The image (x, y) of the point p by the camera rows c, and its depth w.
struct Projection {
  double x, y, w;
};
inline Projection Project(const Vec12& c, const Vec4& p) {
  const double u = c.segment<4>(0).dot(p), v = c.segment<4>(4).dot(p), w = c.segment<4>(8).dot(p);
  return {u / w, v / w, w};
}

// The Jacobian of (x, y) in p, times `factor` (1 / (w · scale) and a loss weight).
inline Mat2x4 PointJacobian(const Vec12& c, const Projection& q, double factor) {
  Mat2x4 J;
  J.row(0) = factor * (c.segment<4>(0) - q.x * c.segment<4>(8)).transpose();
  J.row(1) = factor * (c.segment<4>(4) - q.y * c.segment<4>(8)).transpose();
  return J;
}

enum class CameraKind {
  kConstant,  // no free entry
  kScaleHeld,  // 12 free, or 11 with one entry held: only the scale is fixed, J_m vec(M E) = J_P E P
  kOther,     // more held (ORTHO's two-view camera): coarse rows summed explicitly
};

// The (k1, k2) of every frame.
using LensBlocks = std::vector<std::array<double, 2>>;

// Which cameras, lenses and points of a SchurLmProblem move.
struct SchurLayout {
  std::vector<CameraKind> kind;  // per camera
  std::vector<int> held;         // per camera with 11 free entries: the held one (-1: none)
  bool has_held_entries = false;
  std::vector<char> moving_point;
  std::vector<char> observed;    // frames with terms
  std::vector<char> lens_moves;  // frames whose lens slots move (B = 14, observed, not held)
  int segments = 1;
  // The terms of each point, contiguous (SchurResiduals::GroupTermsByPoint,
  // on demand): point_terms[point_terms_begin[t] … point_terms_begin[t + 1]).
  mutable std::vector<std::int64_t> point_terms_begin, point_terms;
};

// One linearization of the residuals, Jacobi-scaled (the scaling taken from
// the first): what ReducedCameraSystem and GaugeCoarseSpace read.
template <int B>
struct SchurLinearization {
  using MatB = Eigen::Matrix<double, B, B>;
  using VecB = Eigen::Matrix<double, B, 1>;
  using Mat2xB = Eigen::Matrix<double, 2, B>;

  bool scaled = false;
  AlignedVector<VecB> camera_scale;
  AlignedVector<Vec3> point_scale;
  AlignedVector<Mat2xB> Jc;
  AlignedVector<Mat2x3> Jp;
  AlignedVector<Mat2x4> JP;  // unscaled, in the homogeneous point
  AlignedVector<Vec2> r;
  AlignedVector<MatB> U0;
  AlignedVector<VecB> gc, norm_jacobian;
  std::vector<double> norm_residual;
  AlignedVector<Mat3> V0;
  AlignedVector<Vec3> gp;
  AlignedVector<Mat4> G;
  AlignedVector<Mat4x3> basis;  // of the unit sphere's tangent space at each point
};

// The residuals of a SchurLmProblem and their linearization, cameras padded
// to 12 slots, then (B = 14) the two of their lens's k1, k2.
template <int B>
class SchurResiduals {
 public:
  static constexpr int kLensSlots = B - 12;  // at slots 12 and 13
  using VecB = typename SchurLinearization<B>::VecB;
  using Mat2xB = typename SchurLinearization<B>::Mat2xB;

  explicit SchurResiduals(const SchurLmProblem& problem)
      : problem_(problem),
        terms_(*problem.terms),
        F_(static_cast<int>(problem.cameras->size())),
        N_(static_cast<int>(problem.points->cols())),
        loss_{problem.loss, problem.loss_scale} {
    layout_.kind.resize(F_);
    layout_.held.assign(F_, -1);
    for (FrameIndex f = 0; f < F_; ++f) {
      const std::vector<int>& free = problem.free_entries[f];
      const int K = static_cast<int>(free.size());
      layout_.kind[f] = K == 0 ? CameraKind::kConstant
                 : K >= 11 ? CameraKind::kScaleHeld
                           : CameraKind::kOther;
      if (K == 11) {
        for (int e = 0, k = 0; e < 12; ++e) {
          if (k < K && free[k] == e) {
            ++k;
          } else {
            layout_.held[f] = e;
          }
        }
      }
      layout_.has_held_entries = layout_.has_held_entries || K < 12;
    }
    layout_.moving_point.assign(N_, 0);
    layout_.observed.assign(F_, 0);
    for (const ReprojectionTerm& t : terms_) {
      layout_.moving_point[t.track] = 1;
      layout_.observed[t.frame] = 1;
    }
    if (kLensSlots > 0) {
      PSFM_CHECK(problem.lens_k != nullptr && static_cast<int>(problem.lens_k->size()) == F_ &&
                 static_cast<int>(problem.lens_centre.size()) == F_);
    }
    layout_.lens_moves.assign(F_, 0);
    for (FrameIndex f = 0; f < F_ && kLensSlots > 0; ++f) {
      layout_.lens_moves[f] = layout_.observed[f] && (problem.lens_held.empty() || !problem.lens_held[f]);
    }
    if (!problem.coarse_segment.empty()) {
      PSFM_CHECK(static_cast<int>(problem.coarse_segment.size()) == F_);
      layout_.segments = 1 + *std::max_element(problem.coarse_segment.begin(), problem.coarse_segment.end());
    }
  }

  bool has_held_entries() const { return layout_.has_held_entries; }
  int size() const { return B * F_; }

  // The projection q of frame f seen through its lens (k), in place, with
  // ∂x_d/∂x_u (symmetric: J00, J01, J11) and ∂x_d/∂k when asked. Pinhole
  // problems leave q and give the identity.
  struct LensJacobian {
    double J00 = 1.0, J01 = 0.0, J11 = 1.0;
    Eigen::Matrix2d dk = Eigen::Matrix2d::Zero();
  };
  void Distort(FrameIndex f, const LensBlocks* k, Projection* q, LensJacobian* J) const {
    if (problem_.lens_centre.empty()) return;
    const std::array<double, 2>& kf = (*k)[f];
    const Vec2& c = problem_.lens_centre[f];
    const double inverse_unit2 = problem_.lens_inverse_unit2[f];
    const double dx = q->x - c.x(), dy = q->y - c.y();
    const double rho2 = (dx * dx + dy * dy) * inverse_unit2;
    const double factor = 1.0 + rho2 * (kf[0] + kf[1] * rho2);
    q->x = c.x() + dx * factor;
    q->y = c.y() + dy * factor;
    if (J == nullptr) return;
    const double slope = 2.0 * (kf[0] + 2.0 * kf[1] * rho2) * inverse_unit2;
    J->J00 = factor + slope * dx * dx;
    J->J01 = slope * dx * dy;
    J->J11 = factor + slope * dy * dy;
    J->dk << dx * rho2, dx * rho2 * rho2, dy * rho2, dy * rho2 * rho2;
  }
  template <int C>
  static Eigen::Matrix<double, 2, C> Chain(const LensJacobian& J, const Eigen::Matrix<double, 2, C>& d) {
    Eigen::Matrix<double, 2, C> out;
    out.row(0) = J.J00 * d.row(0) + J.J01 * d.row(1);
    out.row(1) = J.J01 * d.row(0) + J.J11 * d.row(1);
    return out;
  }

  // ½ Σ ρ(‖r‖²) + ½ Σ (norm residual)², false when not finite.
  bool Cost(const CameraBlocks& m, const Points4& P, const LensBlocks* k, double* cost) const {
    const std::vector<double>& scale = *problem_.scale;
    double sum = 0.0;
    for (const ReprojectionTerm& t : terms_) {
      Projection q = Project(m[t.frame], P.col(t.track));
      Distort(t.frame, k, &q, nullptr);
      const double dx = (q.x - t.x) / scale[t.frame], dy = (q.y - t.y) / scale[t.frame];
      sum += loss_.Rho(dx * dx + dy * dy);
    }
    for (FrameIndex f = 0; f < F_; ++f) {
      const double w = NormWeight(f);
      if (w == 0.0) continue;
      const double r = w * (m[f].squaredNorm() - 1.0);
      sum += r * r;
    }
    *cost = 0.5 * sum;
    return std::isfinite(*cost);
  }

  // Jacobians, gradient and undamped blocks at the problem's iterate. The
  // Jacobi column scaling is taken from the first call (as Ceres does).
  void Linearize() {
    if (linear_.Jc.size() != terms_.size()) Allocate();
    LinearizeAllocated();
  }

  // The max-norm of the gradient in the unscaled tangent coordinates.
  double GradientMaxNorm() const {
    double g = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      for (std::size_t e = 0; e < problem_.free_entries[f].size(); ++e) {
        const auto i = static_cast<Eigen::Index>(e);
        g = std::max(g, std::abs(linear_.gc[f](i) / linear_.camera_scale[f](i)));
      }
      if (layout_.lens_moves[f]) {
        for (int i = 12; i < B; ++i) g = std::max(g, std::abs(linear_.gc[f](i) / linear_.camera_scale[f](i)));
      }
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (layout_.moving_point[t]) g = std::max(g, (linear_.gp[t].array() / linear_.point_scale[t].array()).abs().maxCoeff());
    }
    return g;
  }

  // The terms of each point, contiguous (layout_.point_terms from layout_.point_terms_begin[t]).
  void GroupTermsByPoint() const {
    if (!layout_.point_terms_begin.empty()) return;
    layout_.point_terms_begin.assign(N_ + 1, 0);
    for (const ReprojectionTerm& t : terms_) ++layout_.point_terms_begin[t.track + 1];
    for (TrackIndex t = 0; t < N_; ++t) layout_.point_terms_begin[t + 1] += layout_.point_terms_begin[t];
    layout_.point_terms.resize(terms_.size());
    std::vector<std::int64_t> next(layout_.point_terms_begin.begin(), layout_.point_terms_begin.end() - 1);
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      layout_.point_terms[next[terms_[k].track]++] = static_cast<std::int64_t>(k);
    }
  }

  // Embedded point iterations (Jeong, Nistér, Steedly, Szeliski and Kweon,
  // "Pushing the envelope of modern methods for bundle adjustment", 2012):
  // each moving point refined alone for the cameras m, by Gauss–Newton steps
  // on its 3 tangent coordinates, a step kept only when it lowers the point's
  // own cost. The joint step moves cameras and points to first order only;
  // along a long sequence's smooth bending that leaves the points far from
  // their best place for the new cameras.
  void RefinePoints(const CameraBlocks& m, const LensBlocks* k, Points4* P, int iterations) const {
    GroupTermsByPoint();
    const std::vector<double>& scale = *problem_.scale;
    auto point_cost = [&](TrackIndex track, const Vec4& X) {
      double sum = 0.0;
      for (std::int64_t i = layout_.point_terms_begin[track]; i < layout_.point_terms_begin[track + 1]; ++i) {
        const ReprojectionTerm& t = terms_[layout_.point_terms[i]];
        Projection q = Project(m[t.frame], X);
        Distort(t.frame, k, &q, nullptr);
        const double dx = (q.x - t.x) / scale[t.frame], dy = (q.y - t.y) / scale[t.frame];
        sum += loss_.Rho(dx * dx + dy * dy);
      }
      return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
    };
    for (TrackIndex track = 0; track < N_; ++track) {
      if (!layout_.moving_point[track]) continue;
      Vec4 X = P->col(track);
      double cost = point_cost(track, X);
      for (int it = 0; it < iterations; ++it) {
        const Mat4x3 basis = TangentBasis(X);
        Mat3 H = Mat3::Zero();
        Vec3 g = Vec3::Zero();
        for (std::int64_t i = layout_.point_terms_begin[track]; i < layout_.point_terms_begin[track + 1]; ++i) {
          const ReprojectionTerm& t = terms_[layout_.point_terms[i]];
          const Vec12& c = m[t.frame];
          const Projection q = Project(c, X);
          Projection d = q;
          LensJacobian lens;
          Distort(t.frame, k, &d, &lens);
          const Vec2 r((d.x - t.x) / scale[t.frame], (d.y - t.y) / scale[t.frame]);
          const double weight = std::sqrt(loss_.Derivative(r.squaredNorm()));
          const Mat2x3 J =
              Chain(lens, PointJacobian(c, q, (1.0 / (q.w * scale[t.frame])) * weight)) * basis;
          H.noalias() += J.transpose() * J;
          g.noalias() += J.transpose() * (weight * r);
        }
        const Eigen::LDLT<Mat3> ldlt(H);
        if (ldlt.info() != Eigen::Success) break;
        const Vec3 d = -ldlt.solve(g);
        if (!d.allFinite()) break;
        const Vec4 candidate = (X + basis * d).normalized();
        const double candidate_cost = point_cost(track, candidate);
        if (!(candidate_cost < cost)) break;
        X = candidate;
        cost = candidate_cost;
      }
      P->col(track) = X;
    }
  }

  // The iterate moved by the (scaled) step; *step_norm is the unscaled norm.
  void Step(const VectorXd& dc, const std::vector<Vec3>& dp, CameraBlocks* m, Points4* P,
            LensBlocks* k, double* step_norm) const {
    double squared = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      const std::vector<int>& free = problem_.free_entries[f];
      for (std::size_t e = 0; e < free.size(); ++e) {
        const auto i = static_cast<Eigen::Index>(e);
        const double d = linear_.camera_scale[f](i) * dc(B * f + i);
        (*m)[f](free[e]) += d;
        squared += d * d;
      }
      for (int i = 12; i < B && layout_.lens_moves[f]; ++i) {
        const double d = linear_.camera_scale[f](i) * dc(B * f + i);
        (*k)[f][static_cast<std::size_t>(i - 12)] += d;
        squared += d * d;
      }
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (!layout_.moving_point[t]) continue;
      const Vec3 d = linear_.point_scale[t].cwiseProduct(dp[t]);
      squared += d.squaredNorm();
      P->col(t) = (P->col(t) + linear_.basis[t] * d).normalized();
    }
    *step_norm = std::sqrt(squared);
  }

  double StateNorm() const {
    double squared = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      if (!problem_.free_entries[f].empty()) squared += (*problem_.cameras)[f].squaredNorm();
    }
    for (TrackIndex t = 0; t < N_; ++t) squared += layout_.moving_point[t] ? 1.0 : 0.0;
    if (kLensSlots > 0) {
      for (const std::array<double, 2>& k : *problem_.lens_k) squared += k[0] * k[0] + k[1] * k[1];
    }
    return std::sqrt(squared);
  }

  // What the other two jobs read (the linearization once Linearize ran).
  const SchurLmProblem& problem() const { return problem_; }
  const SchurLayout& layout() const { return layout_; }
  const SchurLinearization<B>& linearization() const { return linear_; }

 private:
  void Allocate() {
    linear_.Jc.resize(terms_.size());
    linear_.Jp.resize(terms_.size());
    linear_.r.resize(terms_.size());
    linear_.U0.resize(F_);
    linear_.gc.resize(F_);
    linear_.V0.resize(N_);
    linear_.gp.resize(N_);
    linear_.G.resize(N_);
    linear_.basis.resize(N_);
    linear_.JP.resize(terms_.size());
  }

  void LinearizeAllocated() {
    const CameraBlocks& m = *problem_.cameras;
    const Points4& P = *problem_.points;
    const std::vector<double>& scale = *problem_.scale;
    for (TrackIndex t = 0; t < N_; ++t) {
      if (layout_.moving_point[t]) linear_.basis[t] = TangentBasis(P.col(t));
    }
    // Unscaled Jacobians first (the scaling needs their column norms once).
    AlignedVector<Mat2x4>& JP = linear_.JP;
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      const Vec12& c = m[t.frame];
      const Vec4 p = P.col(t.track);
      const Projection q = Project(c, p);
      Projection d = q;
      LensJacobian lens;
      Distort(t.frame, problem_.lens_k, &d, &lens);
      const double g = 1.0 / (q.w * scale[t.frame]);
      const double x = q.x, y = q.y;
      Vec2 r((d.x - t.x) / scale[t.frame], (d.y - t.y) / scale[t.frame]);
      const double weight = std::sqrt(loss_.Derivative(r.squaredNorm()));
      r *= weight;
      const double gw = g * weight;
      Mat2x12 J_m = Mat2x12::Zero();
      J_m.block<1, 4>(0, 0) = gw * p.transpose();
      J_m.block<1, 4>(0, 8) = -gw * x * p.transpose();
      J_m.block<1, 4>(1, 4) = gw * p.transpose();
      J_m.block<1, 4>(1, 8) = -gw * y * p.transpose();
      JP[k] = PointJacobian(c, q, gw);
      if (!problem_.lens_centre.empty()) {
        J_m = Chain(lens, J_m);
        JP[k] = Chain(lens, JP[k]);
      }
      const std::vector<int>& free = problem_.free_entries[t.frame];
      Mat2xB& Jc = linear_.Jc[k];
      Jc.setZero();
      for (std::size_t e = 0; e < free.size(); ++e) Jc.col(e) = J_m.col(free[e]);
      if constexpr (kLensSlots > 0) {
        Jc.template rightCols<2>() = (weight / scale[t.frame]) * lens.dk;
      }
      linear_.Jp[k] = JP[k] * linear_.basis[t.track];
      linear_.r[k] = r;
    }
    if (!linear_.scaled) {
      linear_.camera_scale.assign(F_, VecB::Zero());
      linear_.point_scale.assign(N_, Vec3::Zero());
      for (std::size_t k = 0; k < terms_.size(); ++k) {
        linear_.camera_scale[terms_[k].frame] += linear_.Jc[k].colwise().squaredNorm().transpose();
        linear_.point_scale[terms_[k].track] += linear_.Jp[k].colwise().squaredNorm().transpose();
      }
      for (FrameIndex f = 0; f < F_; ++f) {
        const double w = NormWeight(f);
        if (w != 0.0) {
          for (std::size_t e = 0; e < problem_.free_entries[f].size(); ++e) {
            const double j = 2.0 * w * m[f](problem_.free_entries[f][e]);
            linear_.camera_scale[f](static_cast<Eigen::Index>(e)) += j * j;
          }
        }
        for (int e = 0; e < B; ++e) {
          linear_.camera_scale[f](e) = 1.0 / (1.0 + std::sqrt(linear_.camera_scale[f](e)));
        }
      }
      for (Vec3& s : linear_.point_scale) {
        for (int e = 0; e < 3; ++e) s(e) = 1.0 / (1.0 + std::sqrt(s(e)));
      }
      linear_.scaled = true;
    }
    for (FrameIndex f = 0; f < F_; ++f) {
      linear_.U0[f].setZero();
      linear_.gc[f].setZero();
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      linear_.V0[t].setZero();
      linear_.gp[t].setZero();
      linear_.G[t].setZero();
    }
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const FrameIndex f = terms_[k].frame;
      const TrackIndex t = terms_[k].track;
      linear_.Jc[k] = linear_.Jc[k] * linear_.camera_scale[f].asDiagonal();
      linear_.Jp[k] = linear_.Jp[k] * linear_.point_scale[t].asDiagonal();
      linear_.U0[f].noalias() += linear_.Jc[k].transpose() * linear_.Jc[k];
      linear_.gc[f].noalias() += linear_.Jc[k].transpose() * linear_.r[k];
      linear_.V0[t].noalias() += linear_.Jp[k].transpose() * linear_.Jp[k];
      linear_.gp[t].noalias() += linear_.Jp[k].transpose() * linear_.r[k];
      if (layout_.kind[f] == CameraKind::kScaleHeld) linear_.G[t].noalias() += JP[k].transpose() * JP[k];
    }
    linear_.norm_jacobian.assign(F_, VecB::Zero());
    linear_.norm_residual.assign(F_, 0.0);
    for (FrameIndex f = 0; f < F_; ++f) {
      const double w = NormWeight(f);
      if (w == 0.0) continue;
      const std::vector<int>& free = problem_.free_entries[f];
      for (std::size_t e = 0; e < free.size(); ++e) {
        linear_.norm_jacobian[f](static_cast<Eigen::Index>(e)) =
            2.0 * w * m[f](free[e]) * linear_.camera_scale[f](static_cast<Eigen::Index>(e));
      }
      linear_.norm_residual[f] = w * (m[f].squaredNorm() - 1.0);
      linear_.U0[f].noalias() += linear_.norm_jacobian[f] * linear_.norm_jacobian[f].transpose();
      linear_.gc[f] += linear_.norm_residual[f] * linear_.norm_jacobian[f];
    }
  }

  double NormWeight(FrameIndex f) const {
    return problem_.norm_weight.empty() ? 0.0 : problem_.norm_weight[f];
  }

  const SchurLmProblem& problem_;
  const std::vector<ReprojectionTerm>& terms_;
  const int F_, N_;
  const Loss loss_;
  SchurLayout layout_;
  SchurLinearization<B> linear_;
};

}  // namespace psfm::ba_internal::schur
