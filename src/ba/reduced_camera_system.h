// psfm's Schur LM (schur_levenberg_marquardt.h), second of its three jobs:
// the reduced camera system. From one linearization (SchurResiduals), the
// LM damping, the implicit Schur complement S = U − W V⁻¹ Wᵀ (points
// eliminated, never assembled: CG multiplies by it), its right-hand side,
// the points' back-substitution and the model's decrease. Private to src/ba.
#pragma once

#include <algorithm>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include "schur_residuals.h"

namespace psfm::ba_internal::schur {

constexpr double kMinDiagonal = 1e-6;  // Ceres' min_lm_diagonal and max_lm_diagonal
constexpr double kMaxDiagonal = 1e32;

template <int B>
class ReducedCameraSystem {
 public:
  using MatB = typename SchurLinearization<B>::MatB;
  using VecB = typename SchurLinearization<B>::VecB;

  explicit ReducedCameraSystem(const SchurResiduals<B>& residuals)
      : problem_(residuals.problem()),
        terms_(*residuals.problem().terms),
        F_(static_cast<int>(residuals.problem().cameras->size())),
        N_(static_cast<int>(residuals.problem().points->cols())),
        layout_(residuals.layout()),
        linear_(residuals.linearization()) {
    U_.resize(F_);
    U_inverse_.resize(F_);
    V_inverse_.resize(N_);
  }

  int size() const { return B * F_; }

  // Damping λ diag(JᵀJ) (clamped) on the free slots; the padded slots get an
  // identity so that they decouple and stay zero.
  void SetDamping(double lambda) {
    U_damping_.resize(F_);
    for (FrameIndex f = 0; f < F_; ++f) {
      const int K = static_cast<int>(problem_.free_entries[f].size());
      MatB U = linear_.U0[f];
      U_damping_[f].setZero();
      for (int e = 0; e < B; ++e) {
        // The camera's free entries, and its lens unless the camera is held
        // (the first ORTHO or PARFREE one keeps its lens free too).
        if (e < K || (e >= 12 && layout_.lens_moves[f])) {
          U_damping_[f](e) = lambda * std::clamp(linear_.U0[f](e, e), kMinDiagonal, kMaxDiagonal);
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
      if (!layout_.moving_point[t]) continue;
      Mat3 V = linear_.V0[t];
      for (int e = 0; e < 3; ++e) V(e, e) += lambda * std::clamp(linear_.V0[t](e, e), kMinDiagonal, kMaxDiagonal);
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
      s[t.track].noalias() += linear_.Jp[k].transpose() * (linear_.Jc[k] * x.template segment<B>(B * t.frame));
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (layout_.moving_point[t]) s[t] = V_inverse_[t] * s[t];
    }
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      y->template segment<B>(B * t.frame).noalias() -= linear_.Jc[k].transpose() * (linear_.Jp[k] * s[t.track]);
    }
  }

  VectorXd Rhs() const {
    VectorXd b(size());
    for (FrameIndex f = 0; f < F_; ++f) b.template segment<B>(B * f) = -linear_.gc[f];
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      b.template segment<B>(B * t.frame).noalias() +=
          linear_.Jc[k].transpose() * (linear_.Jp[k] * (V_inverse_[t.track] * linear_.gp[t.track]));
    }
    return b;
  }

  // dp = V⁻¹ (−g_p − Wᵀ dc).
  void BackSubstitute(const VectorXd& dc, std::vector<Vec3>* dp) const {
    dp->assign(N_, Vec3::Zero());
    for (TrackIndex t = 0; t < N_; ++t) (*dp)[t] = -linear_.gp[t];
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      (*dp)[t.track].noalias() -= linear_.Jp[k].transpose() * (linear_.Jc[k] * dc.template segment<B>(B * t.frame));
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      (*dp)[t] = layout_.moving_point[t] ? Vec3(V_inverse_[t] * (*dp)[t]) : Vec3::Zero();
    }
  }

  // The decrease of the Gauss–Newton model, −(gᵀδ + ½ δᵀ JᵀJ δ).
  double ModelCostChange(const VectorXd& dc, const std::vector<Vec3>& dp) const {
    double gd = 0.0, quadratic = 0.0;
    for (FrameIndex f = 0; f < F_; ++f) {
      gd += linear_.gc[f].dot(dc.template segment<B>(B * f));
      const double n = linear_.norm_jacobian[f].dot(dc.template segment<B>(B * f));
      quadratic += n * n;
    }
    for (TrackIndex t = 0; t < N_; ++t) gd += linear_.gp[t].dot(dp[t]);
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      quadratic += (linear_.Jc[k] * dc.template segment<B>(B * t.frame) + linear_.Jp[k] * dp[t.track]).squaredNorm();
    }
    return -(gd + 0.5 * quadratic);
  }

  // The block Jacobi part of the preconditioner: z = U⁻¹ r, a camera at a time.
  void PreconditionBlocks(const VectorXd& r, VectorXd* z) const {
    z->resize(size());
    for (FrameIndex f = 0; f < F_; ++f) z->template segment<B>(B * f).noalias() = U_inverse_[f] * r.template segment<B>(B * f);
  }

  // The damping of the last SetDamping and the points' inverse blocks, for
  // the coarse space.
  const AlignedVector<VecB>& U_damping() const { return U_damping_; }
  const AlignedVector<Mat3>& V_inverse() const { return V_inverse_; }

 private:
  const SchurLmProblem& problem_;
  const std::vector<ReprojectionTerm>& terms_;
  const int F_, N_;
  const SchurLayout& layout_;
  const SchurLinearization<B>& linear_;

  AlignedVector<MatB> U_, U_inverse_;
  AlignedVector<VecB> U_damping_;
  AlignedVector<Mat3> V_inverse_;
  mutable std::vector<Vec3> scratch_;
};

}  // namespace psfm::ba_internal::schur
