#include "schur_levenberg_marquardt.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "psfm/ba/ceres_loss.h"
#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"

namespace psfm::ba_internal {
namespace {

using Mat2x12 = Eigen::Matrix<double, 2, 12>;
using Mat2x3 = Eigen::Matrix<double, 2, 3>;
using Mat2x4 = Eigen::Matrix<double, 2, 4>;
using Mat4x3 = Eigen::Matrix<double, 4, 3>;
using Mat12 = Eigen::Matrix<double, 12, 12>;
using Mat12x16 = Eigen::Matrix<double, 12, 16>;
using Mat16 = Eigen::Matrix<double, 16, 16>;
using Mat3x16 = Eigen::Matrix<double, 3, 16>;
using Mat3x4 = Eigen::Matrix<double, 3, 4>;
using Eigen::VectorXd;

constexpr double kMinDiagonal = 1e-6;  // Ceres' min_lm_diagonal and max_lm_diagonal
constexpr double kMaxDiagonal = 1e32;
constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kMinTrustRegionRadius = 1e-32;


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
Mat4x3 TangentBasis(const Vec4& P) {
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
Projection Project(const Vec12& c, const Vec4& p) {
  const double u = c.segment<4>(0).dot(p), v = c.segment<4>(4).dot(p), w = c.segment<4>(8).dot(p);
  return {u / w, v / w, w};
}

// The Jacobian of (x, y) in p, times `factor` (1 / (w · scale) and a loss weight).
Mat2x4 PointJacobian(const Vec12& c, const Projection& q, double factor) {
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

// The damped normal equations of one LM step, cameras padded to 12 slots,
// then (B = 14) the two of their lens's k1, k2.
template <int B>
class SchurSystem {
  static constexpr int kLensSlots = B - 12;  // at slots 12 and 13
  using MatB = Eigen::Matrix<double, B, B>;
  using VecB = Eigen::Matrix<double, B, 1>;
  using Mat2xB = Eigen::Matrix<double, 2, B>;
  using MatBx16 = Eigen::Matrix<double, B, 16>;

 public:
  explicit SchurSystem(const SchurLmProblem& problem)
      : problem_(problem),
        terms_(*problem.terms),
        F_(static_cast<int>(problem.cameras->size())),
        N_(static_cast<int>(problem.points->cols())),
        loss_{problem.loss, problem.loss_scale} {
    kind_.resize(F_);
    held_.assign(F_, -1);
    for (FrameIndex f = 0; f < F_; ++f) {
      const std::vector<int>& free = problem.free_entries[f];
      const int K = static_cast<int>(free.size());
      kind_[f] = K == 0 ? CameraKind::kConstant
                 : K >= 11 ? CameraKind::kScaleHeld
                           : CameraKind::kOther;
      if (K == 11) {
        for (int e = 0, k = 0; e < 12; ++e) {
          if (k < K && free[k] == e) {
            ++k;
          } else {
            held_[f] = e;
          }
        }
      }
      has_held_entries_ = has_held_entries_ || K < 12;
    }
    moving_point_.assign(N_, 0);
    observed_.assign(F_, 0);
    for (const ReprojectionTerm& t : terms_) {
      moving_point_[t.track] = 1;
      observed_[t.frame] = 1;
    }
    if (kLensSlots > 0) {
      PSFM_CHECK(problem.lens_k != nullptr && static_cast<int>(problem.lens_k->size()) == F_ &&
                 static_cast<int>(problem.lens_centre.size()) == F_);
    }
    lens_moves_.assign(F_, 0);
    for (FrameIndex f = 0; f < F_ && kLensSlots > 0; ++f) {
      lens_moves_[f] = observed_[f] && (problem.lens_held.empty() || !problem.lens_held[f]);
    }
    if (!problem.coarse_segment.empty()) {
      PSFM_CHECK(static_cast<int>(problem.coarse_segment.size()) == F_);
      segments_ = 1 + *std::max_element(problem.coarse_segment.begin(), problem.coarse_segment.end());
    }
  }

  bool has_held_entries() const { return has_held_entries_; }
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
    if (Jc_.size() != terms_.size()) Allocate();
    LinearizeAllocated();
  }

 private:
  void Allocate() {
    Jc_.resize(terms_.size());
    Jp_.resize(terms_.size());
    r_.resize(terms_.size());
    U0_.resize(F_);
    U_.resize(F_);
    U_inverse_.resize(F_);
    gc_.resize(F_);
    V0_.resize(N_);
    V_inverse_.resize(N_);
    gp_.resize(N_);
    G_.resize(N_);
    B_.resize(N_);
    JP_.resize(terms_.size());
  }

  void LinearizeAllocated() {
    const CameraBlocks& m = *problem_.cameras;
    const Points4& P = *problem_.points;
    const std::vector<double>& scale = *problem_.scale;
    for (TrackIndex t = 0; t < N_; ++t) {
      if (moving_point_[t]) B_[t] = TangentBasis(P.col(t));
    }
    // Unscaled Jacobians first (the scaling needs their column norms once).
    AlignedVector<Mat2x4>& JP = JP_;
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
      Mat2xB& Jc = Jc_[k];
      Jc.setZero();
      for (std::size_t e = 0; e < free.size(); ++e) Jc.col(e) = J_m.col(free[e]);
      if constexpr (kLensSlots > 0) {
        Jc.template rightCols<2>() = (weight / scale[t.frame]) * lens.dk;
      }
      Jp_[k] = JP[k] * B_[t.track];
      r_[k] = r;
    }
    if (!scaled_) {
      camera_scale_.assign(F_, VecB::Zero());
      point_scale_.assign(N_, Vec3::Zero());
      for (std::size_t k = 0; k < terms_.size(); ++k) {
        camera_scale_[terms_[k].frame] += Jc_[k].colwise().squaredNorm().transpose();
        point_scale_[terms_[k].track] += Jp_[k].colwise().squaredNorm().transpose();
      }
      for (FrameIndex f = 0; f < F_; ++f) {
        const double w = NormWeight(f);
        if (w != 0.0) {
          for (std::size_t e = 0; e < problem_.free_entries[f].size(); ++e) {
            const double j = 2.0 * w * m[f](problem_.free_entries[f][e]);
            camera_scale_[f](static_cast<Eigen::Index>(e)) += j * j;
          }
        }
        for (int e = 0; e < B; ++e) {
          camera_scale_[f](e) = 1.0 / (1.0 + std::sqrt(camera_scale_[f](e)));
        }
      }
      for (Vec3& s : point_scale_) {
        for (int e = 0; e < 3; ++e) s(e) = 1.0 / (1.0 + std::sqrt(s(e)));
      }
      scaled_ = true;
    }
    for (FrameIndex f = 0; f < F_; ++f) {
      U0_[f].setZero();
      gc_[f].setZero();
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      V0_[t].setZero();
      gp_[t].setZero();
      G_[t].setZero();
    }
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const FrameIndex f = terms_[k].frame;
      const TrackIndex t = terms_[k].track;
      Jc_[k] = Jc_[k] * camera_scale_[f].asDiagonal();
      Jp_[k] = Jp_[k] * point_scale_[t].asDiagonal();
      U0_[f].noalias() += Jc_[k].transpose() * Jc_[k];
      gc_[f].noalias() += Jc_[k].transpose() * r_[k];
      V0_[t].noalias() += Jp_[k].transpose() * Jp_[k];
      gp_[t].noalias() += Jp_[k].transpose() * r_[k];
      if (kind_[f] == CameraKind::kScaleHeld) G_[t].noalias() += JP[k].transpose() * JP[k];
    }
    norm_jacobian_.assign(F_, VecB::Zero());
    norm_residual_.assign(F_, 0.0);
    for (FrameIndex f = 0; f < F_; ++f) {
      const double w = NormWeight(f);
      if (w == 0.0) continue;
      const std::vector<int>& free = problem_.free_entries[f];
      for (std::size_t e = 0; e < free.size(); ++e) {
        norm_jacobian_[f](static_cast<Eigen::Index>(e)) =
            2.0 * w * m[f](free[e]) * camera_scale_[f](static_cast<Eigen::Index>(e));
      }
      norm_residual_[f] = w * (m[f].squaredNorm() - 1.0);
      U0_[f].noalias() += norm_jacobian_[f] * norm_jacobian_[f].transpose();
      gc_[f] += norm_residual_[f] * norm_jacobian_[f];
    }
  }

 public:
  // The max-norm of the gradient in the unscaled tangent coordinates.
  double GradientMaxNorm() const {
    double g = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      for (std::size_t e = 0; e < problem_.free_entries[f].size(); ++e) {
        const auto i = static_cast<Eigen::Index>(e);
        g = std::max(g, std::abs(gc_[f](i) / camera_scale_[f](i)));
      }
      if (lens_moves_[f]) {
        for (int i = 12; i < B; ++i) g = std::max(g, std::abs(gc_[f](i) / camera_scale_[f](i)));
      }
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (moving_point_[t]) g = std::max(g, (gp_[t].array() / point_scale_[t].array()).abs().maxCoeff());
    }
    return g;
  }

  // Damping λ diag(JᵀJ) (clamped) on the free slots; the padded slots get an
  // identity so that they decouple and stay zero.
  void SetDamping(double lambda) {
    U_damping_.resize(F_);
    for (FrameIndex f = 0; f < F_; ++f) {
      const int K = static_cast<int>(problem_.free_entries[f].size());
      MatB U = U0_[f];
      U_damping_[f].setZero();
      for (int e = 0; e < B; ++e) {
        // The camera's free entries, and its lens unless the camera is held
        // (the first ORTHO or PARFREE one keeps its lens free too).
        if (e < K || (e >= 12 && lens_moves_[f])) {
          U_damping_[f](e) = lambda * std::clamp(U0_[f](e, e), kMinDiagonal, kMaxDiagonal);
          U(e, e) += U_damping_[f](e);
        } else {
          U.row(e).setZero();
          U.col(e).setZero();
          U(e, e) = 1.0;
        }
      }
      U_[f] = U;  // kept for the product
      Eigen::LLT<MatB> llt(U);
      U_inverse_[f] = llt.info() == Eigen::Success ? MatB(llt.solve(MatB::Identity()))
                                                   : MatB(MatB::Identity());
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (!moving_point_[t]) continue;
      Mat3 V = V0_[t];
      for (int e = 0; e < 3; ++e) V(e, e) += lambda * std::clamp(V0_[t](e, e), kMinDiagonal, kMaxDiagonal);
      V_inverse_[t] = V.inverse();
    }
  }

  // y = S x, S = U − W V⁻¹ Wᵀ.
  void Multiply(const VectorXd& x, VectorXd* y) const {
    y->resize(size());
    for (FrameIndex f = 0; f < F_; ++f) y->template segment<B>(B * f).noalias() = U_[f] * x.template segment<B>(B * f);
    std::vector<Vec3>& s = scratch_;
    s.assign(N_, Vec3::Zero());
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      s[t.track].noalias() += Jp_[k].transpose() * (Jc_[k] * x.template segment<B>(B * t.frame));
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (moving_point_[t]) s[t] = V_inverse_[t] * s[t];
    }
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      y->template segment<B>(B * t.frame).noalias() -= Jc_[k].transpose() * (Jp_[k] * s[t.track]);
    }
  }

  VectorXd Rhs() const {
    VectorXd b(size());
    for (FrameIndex f = 0; f < F_; ++f) b.template segment<B>(B * f) = -gc_[f];
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      b.template segment<B>(B * t.frame).noalias() +=
          Jc_[k].transpose() * (Jp_[k] * (V_inverse_[t.track] * gp_[t.track]));
    }
    return b;
  }

  // dp = V⁻¹ (−g_p − Wᵀ dc).
  void BackSubstitute(const VectorXd& dc, std::vector<Vec3>* dp) const {
    dp->assign(N_, Vec3::Zero());
    for (TrackIndex t = 0; t < N_; ++t) (*dp)[t] = -gp_[t];
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      (*dp)[t.track].noalias() -= Jp_[k].transpose() * (Jc_[k] * dc.template segment<B>(B * t.frame));
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      (*dp)[t] = moving_point_[t] ? Vec3(V_inverse_[t] * (*dp)[t]) : Vec3::Zero();
    }
  }

  // The decrease of the Gauss–Newton model, −(gᵀδ + ½ δᵀ JᵀJ δ).
  double ModelCostChange(const VectorXd& dc, const std::vector<Vec3>& dp) const {
    double gd = 0.0, quadratic = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      gd += gc_[f].dot(dc.template segment<B>(B * f));
      const double n = norm_jacobian_[f].dot(dc.template segment<B>(B * f));
      quadratic += n * n;
    }
    for (TrackIndex t = 0; t < N_; ++t) gd += gp_[t].dot(dp[t]);
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      quadratic += (Jc_[k] * dc.template segment<B>(B * t.frame) + Jp_[k] * dp[t.track]).squaredNorm();
    }
    return -(gd + 0.5 * quadratic);
  }

  // The terms of each point, contiguous (point_terms_ from point_terms_begin_[t]).
  void GroupTermsByPoint() const {
    if (!point_terms_begin_.empty()) return;
    point_terms_begin_.assign(N_ + 1, 0);
    for (const ReprojectionTerm& t : terms_) ++point_terms_begin_[t.track + 1];
    for (TrackIndex t = 0; t < N_; ++t) point_terms_begin_[t + 1] += point_terms_begin_[t];
    point_terms_.resize(terms_.size());
    std::vector<std::int64_t> next(point_terms_begin_.begin(), point_terms_begin_.end() - 1);
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      point_terms_[next[terms_[k].track]++] = static_cast<std::int64_t>(k);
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
      for (std::int64_t i = point_terms_begin_[track]; i < point_terms_begin_[track + 1]; ++i) {
        const ReprojectionTerm& t = terms_[point_terms_[i]];
        Projection q = Project(m[t.frame], X);
        Distort(t.frame, k, &q, nullptr);
        const double dx = (q.x - t.x) / scale[t.frame], dy = (q.y - t.y) / scale[t.frame];
        sum += loss_.Rho(dx * dx + dy * dy);
      }
      return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
    };
    for (TrackIndex track = 0; track < N_; ++track) {
      if (!moving_point_[track]) continue;
      Vec4 X = P->col(track);
      double cost = point_cost(track, X);
      for (int it = 0; it < iterations; ++it) {
        const Mat4x3 basis = TangentBasis(X);
        Mat3 H = Mat3::Zero();
        Vec3 g = Vec3::Zero();
        for (std::int64_t i = point_terms_begin_[track]; i < point_terms_begin_[track + 1]; ++i) {
          const ReprojectionTerm& t = terms_[point_terms_[i]];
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
        const double d = camera_scale_[f](i) * dc(B * f + i);
        (*m)[f](free[e]) += d;
        squared += d * d;
      }
      for (int i = 12; i < B && lens_moves_[f]; ++i) {
        const double d = camera_scale_[f](i) * dc(B * f + i);
        (*k)[f][static_cast<std::size_t>(i - 12)] += d;
        squared += d * d;
      }
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (!moving_point_[t]) continue;
      const Vec3 d = point_scale_[t].cwiseProduct(dp[t]);
      squared += d.squaredNorm();
      P->col(t) = (P->col(t) + B_[t] * d).normalized();
    }
    *step_norm = std::sqrt(squared);
  }

  double StateNorm() const {
    double squared = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      if (!problem_.free_entries[f].empty()) squared += (*problem_.cameras)[f].squaredNorm();
    }
    for (TrackIndex t = 0; t < N_; ++t) squared += moving_point_[t] ? 1.0 : 0.0;
    if (kLensSlots > 0) {
      for (const std::array<double, 2>& k : *problem_.lens_k) squared += k[0] * k[0] + k[1] * k[1];
    }
    return std::sqrt(squared);
  }

  // The coarse basis Z (16 columns: M_i ↦ M_i E_ab, scale removed, in the
  // scaled coordinates) and the pseudo-inverse of Zᵀ S Z at the current damping.
  void BuildCoarseSpace() {
    if (segments_ > 1) {
      BuildSegmentedCoarseSpace();
      return;
    }
    const CameraBlocks& m = *problem_.cameras;
    const Points4& P = *problem_.points;
    Z_.setZero(size(), 16);
    for (FrameIndex f = 0; f < F_; ++f) {
      if (kind_[f] == CameraKind::kConstant) continue;
      Z_.template block<B, 16>(B * f, 0) = CameraCoarseRows(f, m[f]);
    }
    Mat16 E = Mat16::Zero();
    for (FrameIndex f = 0; f < F_; ++f) {
      if (kind_[f] == CameraKind::kConstant) continue;
      const MatBx16 Zf = Z_.template block<B, 16>(B * f, 0);
      E.noalias() += Zf.transpose() * U_damping_[f].asDiagonal() * Zf;
      const Eigen::Matrix<double, 1, 16> n = norm_jacobian_[f].transpose() * Zf;
      E.noalias() += n.transpose() * n;
    }
    // Observations of kOther cameras: their rows of J_c Z, per point.
    std::vector<int> special(N_, -1);
    std::vector<Mat16, Eigen::aligned_allocator<Mat16>> special_H;
    std::vector<Mat3x16, Eigen::aligned_allocator<Mat3x16>> special_A;
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      if (kind_[t.frame] != CameraKind::kOther) continue;
      if (special[t.track] < 0) {
        special[t.track] = static_cast<int>(special_H.size());
        special_H.push_back(Mat16::Zero());
        special_A.push_back(Mat3x16::Zero());
      }
      const Eigen::Matrix<double, 2, 16> JZ = Jc_[k] * Z_.template block<B, 16>(B * t.frame, 0);
      special_H[special[t.track]].noalias() += JZ.transpose() * JZ;
      special_A[special[t.track]].noalias() += Jp_[k].transpose() * JZ;
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (!moving_point_[t]) continue;
      const Vec4 p = P.col(t);
      // Σ (J_P ⊗ pᵀ)ᵀ (J_P ⊗ pᵀ) = G ⊗ p pᵀ and Σ J_pᵀ (J_P ⊗ pᵀ) = (Sᵀ Bᵀ G) ⊗ pᵀ.
      const Mat4 ppT = p * p.transpose();
      const Mat3x4 C = point_scale_[t].asDiagonal() * B_[t].transpose() * G_[t];
      Mat16 H;
      Mat3x16 A;
      for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4; ++b) {
          A.col(4 * a + b) = C.col(a) * p(b);
          for (int c = 0; c < 4; ++c) {
            for (int d = 0; d < 4; ++d) H(4 * a + b, 4 * c + d) = G_[t](a, c) * ppT(b, d);
          }
        }
      }
      if (special[t] >= 0) {
        H += special_H[special[t]];
        A += special_A[special[t]];
      }
      E.noalias() += H - A.transpose() * V_inverse_[t] * A;
    }
    coarse_ = E;
    const Eigen::SelfAdjointEigenSolver<Mat16> eigen(0.5 * (E + E.transpose()));
    const double largest = eigen.eigenvalues().cwiseAbs().maxCoeff();
    Eigen::Matrix<double, 16, 1> inverse = Eigen::Matrix<double, 16, 1>::Zero();
    for (int i = 0; i < 16; ++i) {
      const double e = eigen.eigenvalues()(i);
      if (e > 1e-12 * largest) inverse(i) = 1.0 / e;
    }
    coarse_inverse_ = eigen.eigenvectors() * inverse.asDiagonal() * eigen.eigenvectors().transpose();
    use_coarse_ = largest > 0.0 && std::isfinite(largest);
  }

  // The coarse space with one copy of the 16 gauge directions per segment of
  // frames (problem.coarse_segment): M_i ↦ M_i E_s for the cameras of segment
  // s. A loop of hundreds of frames bends by a different change of frame
  // along the sequence, which one global E cannot undo and block Jacobi
  // assembles slowly; per segment, CG gets it in one shot. Zᵀ S Z is summed
  // as for one segment, a point's 4 × 4 sums split by the segments of its
  // views (a point couples the segments it is seen in: Zᵀ S Z is sparse,
  // block-banded along the sequence, plus the loop's closing blocks), and
  // factored by sparse LDLᵀ with a ridge of 1e-10 of its largest diagonal
  // entry (each segment's E = I is a null direction of Z: the scale).
  void BuildSegmentedCoarseSpace() {
    const CameraBlocks& m = *problem_.cameras;
    const Points4& P = *problem_.points;
    const std::vector<int>& segment = problem_.coarse_segment;
    const int S = segments_;
    Zf_.assign(F_, MatBx16::Zero());
    for (FrameIndex f = 0; f < F_; ++f) {
      if (kind_[f] != CameraKind::kConstant) Zf_[f] = CameraCoarseRows(f, m[f]);
    }
    AlignedVector<Mat16> diagonal(static_cast<std::size_t>(S), Mat16::Zero());
    std::unordered_map<std::int64_t, Mat16, std::hash<std::int64_t>, std::equal_to<std::int64_t>,
                       Eigen::aligned_allocator<std::pair<const std::int64_t, Mat16>>>
        off_diagonal;  // key s · S + s', s < s'
    auto add = [&](int a, int b, const Mat16& block) {
      if (a == b) {
        diagonal[a] += block;
      } else if (a < b) {
        auto it = off_diagonal.find(static_cast<std::int64_t>(a) * S + b);
        if (it == off_diagonal.end()) {
          off_diagonal.emplace(static_cast<std::int64_t>(a) * S + b, block);
        } else {
          it->second += block;
        }
      }
    };
    for (FrameIndex f = 0; f < F_; ++f) {
      if (kind_[f] == CameraKind::kConstant) continue;
      const MatBx16& Z = Zf_[f];
      Mat16 block = Z.transpose() * U_damping_[f].asDiagonal() * Z;
      const Eigen::Matrix<double, 1, 16> n = norm_jacobian_[f].transpose() * Z;
      block.noalias() += n.transpose() * n;
      diagonal[segment[f]] += block;
    }
    // Per point, its 4 × 4 sums by segment (kScaleHeld views), and the
    // explicit rows of kOther views.
    GroupTermsByPoint();
    struct Part {
      int segment;
      Mat4 G;
      Mat16 H;
      Mat3x16 A;
    };
    std::vector<Part, Eigen::aligned_allocator<Part>> parts;
    for (TrackIndex t = 0; t < N_; ++t) {
      if (!moving_point_[t]) continue;
      parts.clear();
      auto part = [&](int s) -> Part& {
        for (Part& q : parts) {
          if (q.segment == s) return q;
        }
        parts.push_back({s, Mat4::Zero(), Mat16::Zero(), Mat3x16::Zero()});
        return parts.back();
      };
      for (std::int64_t i = point_terms_begin_[t]; i < point_terms_begin_[t + 1]; ++i) {
        const std::int64_t k = point_terms_[static_cast<std::size_t>(i)];
        const FrameIndex f = terms_[static_cast<std::size_t>(k)].frame;
        if (kind_[f] == CameraKind::kScaleHeld) {
          part(segment[f]).G.noalias() += JP_[k].transpose() * JP_[k];
        } else if (kind_[f] == CameraKind::kOther) {
          const Eigen::Matrix<double, 2, 16> JZ = Jc_[k] * Zf_[f];
          Part& q = part(segment[f]);
          q.H.noalias() += JZ.transpose() * JZ;
          q.A.noalias() += Jp_[k].transpose() * JZ;
        }
      }
      const Vec4 p = P.col(t);
      const Mat4 ppT = p * p.transpose();
      for (Part& q : parts) {
        const Mat3x4 C = point_scale_[t].asDiagonal() * B_[t].transpose() * q.G;
        for (int a = 0; a < 4; ++a) {
          for (int b = 0; b < 4; ++b) {
            q.A.col(4 * a + b) += C.col(a) * p(b);
            for (int c = 0; c < 4; ++c) {
              for (int d = 0; d < 4; ++d) q.H(4 * a + b, 4 * c + d) += q.G(a, c) * ppT(b, d);
            }
          }
        }
      }
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const Eigen::Matrix<double, 3, 16> VA = V_inverse_[t] * parts[i].A;
        diagonal[parts[i].segment] += parts[i].H - parts[i].A.transpose() * VA;
        for (std::size_t j = 0; j < parts.size(); ++j) {
          if (j == i) continue;
          add(parts[j].segment, parts[i].segment, -parts[j].A.transpose() * VA);
        }
      }
    }
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(static_cast<std::size_t>(S + 2 * off_diagonal.size()) * 256);
    double largest = 0.0;
    for (int s = 0; s < S; ++s) largest = std::max(largest, diagonal[s].diagonal().cwiseAbs().maxCoeff());
    const double ridge = 1e-10 * largest;
    for (int s = 0; s < S; ++s) {
      for (int a = 0; a < 16; ++a) {
        for (int b = 0; b < 16; ++b) {
          const double v = 0.5 * (diagonal[s](a, b) + diagonal[s](b, a)) + (a == b ? ridge : 0.0);
          entries.emplace_back(16 * s + a, 16 * s + b, v);
        }
      }
    }
    for (const auto& [key, block] : off_diagonal) {
      const int a = static_cast<int>(key / S), b = static_cast<int>(key % S);
      for (int i = 0; i < 16; ++i) {
        for (int j = 0; j < 16; ++j) {
          entries.emplace_back(16 * a + i, 16 * b + j, block(i, j));
          entries.emplace_back(16 * b + j, 16 * a + i, block(i, j));
        }
      }
    }
    segmented_coarse_.resize(16 * S, 16 * S);
    segmented_coarse_.setFromTriplets(entries.begin(), entries.end());
    segmented_solver_.compute(segmented_coarse_);
    use_coarse_ = largest > 0.0 && std::isfinite(largest) && segmented_solver_.info() == Eigen::Success;
  }

  // z = B⁻¹ r (+ Z (Zᵀ S Z)⁺ Zᵀ r with the coarse space).
  void Precondition(const VectorXd& r, VectorXd* z) const {
    z->resize(size());
    for (FrameIndex f = 0; f < F_; ++f) z->template segment<B>(B * f).noalias() = U_inverse_[f] * r.template segment<B>(B * f);
    if (use_coarse_ && segments_ > 1) {
      const std::vector<int>& segment = problem_.coarse_segment;
      VectorXd c = VectorXd::Zero(16 * segments_);
      for (FrameIndex f = 0; f < F_; ++f) {
        c.segment<16>(16 * segment[f]).noalias() += Zf_[f].transpose() * r.template segment<B>(B * f);
      }
      const VectorXd y = segmented_solver_.solve(c);
      for (FrameIndex f = 0; f < F_; ++f) {
        z->template segment<B>(B * f).noalias() += Zf_[f] * y.segment<16>(16 * segment[f]);
      }
      return;
    }
    if (use_coarse_) {
      const Eigen::Matrix<double, 16, 1> c = coarse_inverse_ * (Z_.transpose() * r);
      z->noalias() += Z_ * c;
    }
  }

  // For tests: Z (12 F × 16 segments) and Zᵀ S Z by the formula, dense.
  Eigen::MatrixXd Z() const {
    if (segments_ == 1) return Z_;
    Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(size(), 16 * segments_);
    for (FrameIndex f = 0; f < F_; ++f) {
      Z.template block<B, 16>(B * f, 16 * problem_.coarse_segment[f]) = Zf_[f];
    }
    return Z;
  }
  Eigen::MatrixXd coarse() const {
    if (segments_ == 1) return coarse_;
    Eigen::MatrixXd E = segmented_coarse_;
    E.diagonal().array() -= 1e-10 * E.diagonal().cwiseAbs().maxCoeff() / (1.0 + 1e-10);
    return E;
  }

 private:
  double NormWeight(FrameIndex f) const {
    return problem_.norm_weight.empty() ? 0.0 : problem_.norm_weight[f];
  }

  // Camera f's 12 x 16 block of Z: vec(M E_ab) with the camera's own scale
  // removed the way its chart fixes it, restricted to the free entries, in
  // scaled coordinates.
  // The lens slots' rows are zero: the gauge does not move the lens.
  MatBx16 CameraCoarseRows(FrameIndex f, const Vec12& m) const {
    const std::vector<int>& free = problem_.free_entries[f];
    MatBx16 rows = MatBx16::Zero();
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        Vec12 d = Vec12::Zero();
        for (int r = 0; r < 3; ++r) d(4 * r + b) = m(4 * r + a);
        if (kind_[f] == CameraKind::kScaleHeld) {
          d -= held_[f] >= 0 ? Vec12(d(held_[f]) / m(held_[f]) * m)
                             : Vec12(d.dot(m) / m.squaredNorm() * m);
        }
        for (std::size_t e = 0; e < free.size(); ++e) {
          const auto i = static_cast<Eigen::Index>(e);
          rows(i, 4 * a + b) = d(free[e]) / camera_scale_[f](i);
        }
      }
    }
    return rows;
  }

  const SchurLmProblem& problem_;
  const std::vector<ReprojectionTerm>& terms_;
  const int F_, N_;
  const Loss loss_;
  std::vector<CameraKind> kind_;
  std::vector<int> held_;
  bool has_held_entries_ = false;
  std::vector<char> moving_point_;
  std::vector<char> observed_;    // frames with terms
  std::vector<char> lens_moves_;  // frames whose lens slots move (B = 14, observed, not held)

  bool scaled_ = false;
  AlignedVector<VecB> camera_scale_;
  AlignedVector<Vec3> point_scale_;

  AlignedVector<Mat2xB> Jc_;
  AlignedVector<Mat2x3> Jp_;
  AlignedVector<Mat2x4> JP_;  // unscaled, in the homogeneous point
  AlignedVector<Vec2> r_;
  AlignedVector<MatB> U0_, U_, U_inverse_;
  AlignedVector<VecB> gc_, U_damping_, norm_jacobian_;
  std::vector<double> norm_residual_;
  AlignedVector<Mat3> V0_, V_inverse_;
  AlignedVector<Vec3> gp_;
  AlignedVector<Mat4> G_;
  AlignedVector<Mat4x3> B_;

  int segments_ = 1;
  AlignedVector<MatBx16> Zf_;  // segmented: each camera's 16 coarse columns
  mutable std::vector<std::int64_t> point_terms_begin_, point_terms_;
  Eigen::SparseMatrix<double> segmented_coarse_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> segmented_solver_;
  Eigen::MatrixXd Z_;
  Mat16 coarse_ = Mat16::Zero();
  Mat16 coarse_inverse_ = Mat16::Zero();
  bool use_coarse_ = false;
  mutable std::vector<Vec3> scratch_;
};

// Preconditioned CG on S x = b from x = 0, stopped by the Nash–Sofer test on
// Q(x) = ½ xᵀ S x − bᵀ x. Returns the iterations.
template <int B>
int ConjugateGradients(const SchurSystem<B>& system, const VectorXd& b, double eta,
                       int max_iterations, VectorXd* x) {
  x->setZero(b.size());
  VectorXd r = b, z, p, q;
  system.Precondition(r, &z);
  p = z;
  double rz = r.dot(z);
  double Q0 = 0.0;
  int i = 0;
  while (i < max_iterations) {
    ++i;
    system.Multiply(p, &q);
    const double pq = p.dot(q);
    if (!(pq > 0.0) || !std::isfinite(pq)) break;
    const double alpha = rz / pq;
    x->noalias() += alpha * p;
    r.noalias() -= alpha * q;
    const double Q1 = -0.5 * x->dot(b + r);
    if (Q1 < 0.0 && i * (Q1 - Q0) / Q1 < eta) break;
    Q0 = Q1;
    system.Precondition(r, &z);
    const double rz_next = r.dot(z);
    if (!(rz_next > 0.0)) break;
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  return i;
}

}  // namespace

namespace {

template <int B>
SchurLmSummary Solve(const SchurLmOptions& options, SchurLmProblem* problem) {
  SchurLmSummary summary;
  SchurSystem<B> system(*problem);
  CameraBlocks& m = *problem->cameras;
  Points4& P = *problem->points;
  // The lenses the residuals see (none for a pinhole problem); moved with B = 14.
  LensBlocks no_lenses;
  LensBlocks& k = problem->lens_k != nullptr ? *problem->lens_k : no_lenses;

  double cost = 0.0;
  auto timed = SteadyNow();
  if (!system.Cost(m, P, &k, &cost)) {
    summary.message = "the cost is not finite at the start";
    return summary;
  }
  summary.residual_time_s += SecondsSince(timed);
  summary.initial_cost = summary.final_cost = cost;
  timed = SteadyNow();
  system.Linearize();
  summary.jacobian_time_s += SecondsSince(timed);
  if (system.GradientMaxNorm() <= options.gradient_tolerance) {
    summary.termination = Termination::kConverged;
    summary.message = "gradient tolerance reached at the start";
    return summary;
  }
  // Per segment, the gauge directions are not null directions of S even
  // when every camera is free (only their sum over the segments is).
  const bool coarse = options.coarse_space &&
                      (system.has_held_entries() || !problem->coarse_segment.empty());
  summary.used_coarse_space = coarse;

  double radius = options.initial_trust_region_radius;
  double decrease_factor = 2.0;
  CameraBlocks candidate_m;
  Points4 candidate_P;
  LensBlocks candidate_k;
  VectorXd dc;
  std::vector<Vec3> dp;
  summary.termination = Termination::kMaxIterations;
  summary.message = "maximum number of iterations reached";
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    summary.iterations = iteration;
    timed = SteadyNow();
    system.SetDamping(1.0 / radius);
    if (coarse) system.BuildCoarseSpace();
    const VectorXd b = system.Rhs();
    summary.linear_solver_iterations +=
        ConjugateGradients(system, b, options.eta, options.max_cg_iterations, &dc);
    system.BackSubstitute(dc, &dp);
    const double model_change = system.ModelCostChange(dc, dp);
    summary.linear_solver_time_s += SecondsSince(timed);

    candidate_m = m;
    candidate_P = P;
    candidate_k = k;
    double step_norm = 0.0;
    system.Step(dc, dp, &candidate_m, &candidate_P, &candidate_k, &step_norm);
    bool done = false;
    if (step_norm <= options.parameter_tolerance * (system.StateNorm() + options.parameter_tolerance)) {
      summary.termination = Termination::kConverged;
      summary.message = "parameter tolerance reached";
      done = true;
    } else {
      double candidate_cost = 0.0;
      timed = SteadyNow();
      if (options.point_iterations > 0) {
        system.RefinePoints(candidate_m, &candidate_k, &candidate_P, options.point_iterations);
      }
      const bool finite = system.Cost(candidate_m, candidate_P, &candidate_k, &candidate_cost);
      summary.residual_time_s += SecondsSince(timed);
      const double rho = finite && model_change > 0.0 ? (cost - candidate_cost) / model_change
                                                      : -std::numeric_limits<double>::infinity();
      if (rho > kMinRelativeDecrease) {
        ++summary.successful_steps;
        const double decrease = cost - candidate_cost;
        std::swap(m, candidate_m);
        std::swap(P, candidate_P);
        std::swap(k, candidate_k);
        const double previous = cost;
        cost = candidate_cost;
        radius = std::min(options.max_trust_region_radius,
                          radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)));
        decrease_factor = 2.0;
        if (decrease <= options.function_tolerance * previous) {
          summary.termination = Termination::kConverged;
          summary.message = "function tolerance reached";
          done = true;
        } else {
          timed = SteadyNow();
          system.Linearize();
          summary.jacobian_time_s += SecondsSince(timed);
          if (system.GradientMaxNorm() <= options.gradient_tolerance) {
            summary.termination = Termination::kConverged;
            summary.message = "gradient tolerance reached";
            done = true;
          }
        }
      } else {
        ++summary.unsuccessful_steps;
        if (finite && std::abs(cost - candidate_cost) <= options.function_tolerance * cost) {
          summary.termination = Termination::kConverged;
          summary.message = "function tolerance reached";
          done = true;
        }
        radius /= decrease_factor;
        decrease_factor *= 2.0;
        if (radius < kMinTrustRegionRadius) {
          summary.termination = Termination::kConverged;
          summary.message = "minimum trust region radius reached";
          done = true;
        }
      }
    }
    summary.final_cost = cost;
    if (options.callback && !options.callback(iteration, cost)) {
      if (!done) {
        summary.termination = Termination::kUserStopped;
        summary.message = "stopped by the callback";
      }
      break;
    }
    if (done) break;
  }
  return summary;
}

template <int B>
ReducedCameraSystemForTest ReducedCameraSystem(const SchurLmProblem& problem, double lambda) {
  SchurSystem<B> system(problem);
  system.Linearize();
  system.SetDamping(lambda);
  system.BuildCoarseSpace();
  ReducedCameraSystemForTest out;
  const int n = system.size();
  out.S.resize(n, n);
  VectorXd e = VectorXd::Zero(n), y;
  for (int i = 0; i < n; ++i) {
    e(i) = 1.0;
    system.Multiply(e, &y);
    out.S.col(i) = y;
    e(i) = 0.0;
  }
  out.Z = system.Z();
  out.coarse = system.coarse();
  out.rhs = system.Rhs();
  return out;
}

}  // namespace

// Cameras whose lens moves get two more entries in their block.
SchurLmSummary SolveSchurLevenbergMarquardt(const SchurLmOptions& options, SchurLmProblem* problem) {
  PSFM_CHECK(problem != nullptr && problem->cameras != nullptr && problem->points != nullptr &&
             problem->terms != nullptr && problem->scale != nullptr);
  PSFM_CHECK(problem->free_entries.size() == problem->cameras->size());
  PSFM_CHECK(problem->lens_centre.empty() || problem->lens_k != nullptr);
  return problem->lens_free ? Solve<14>(options, problem) : Solve<12>(options, problem);
}

bool EvaluateCost(const SchurLmProblem& problem, double* cost) {
  return SchurSystem<12>(problem).Cost(*problem.cameras, *problem.points, problem.lens_k, cost);
}

ReducedCameraSystemForTest BuildReducedCameraSystemForTest(const SchurLmProblem& problem,
                                                           double lambda) {
  return problem.lens_free ? ReducedCameraSystem<14>(problem, lambda)
                           : ReducedCameraSystem<12>(problem, lambda);
}

}  // namespace psfm::ba_internal
