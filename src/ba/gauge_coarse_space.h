// psfm's Schur LM (schur_levenberg_marquardt.h), third of its three jobs:
// the gauge coarse space of the preconditioner. The 16 directions
// M_i ↦ M_i E (once, or per segment of frames) as the columns of Z, and
// (Zᵀ S Z)⁺ summed in O(observations) from the linearization
// (SchurResiduals) and the damped system (ReducedCameraSystem); CG's
// preconditioner is ReducedCameraSystem::PreconditionBlocks plus
// AddCorrection. Private to src/ba.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "reduced_camera_system.h"
#include "schur_residuals.h"

namespace psfm::ba_internal::schur {

template <int B>
class GaugeCoarseSpace {
 public:
  using MatBx16 = Eigen::Matrix<double, B, 16>;

  GaugeCoarseSpace(const SchurResiduals<B>& residuals, const ReducedCameraSystem<B>& system)
      : residuals_(residuals),
        system_(system),
        problem_(residuals.problem()),
        terms_(*residuals.problem().terms),
        F_(static_cast<int>(residuals.problem().cameras->size())),
        N_(static_cast<int>(residuals.problem().points->cols())),
        layout_(residuals.layout()),
        linear_(residuals.linearization()) {}

  int size() const { return B * F_; }

  // The coarse basis Z (16 columns: M_i ↦ M_i E_ab, scale removed, in the
  // scaled coordinates) and the pseudo-inverse of Zᵀ S Z at the current damping.
  void Build() {
    if (layout_.segments > 1) {
      BuildSegmentedCoarseSpace();
      return;
    }
    const CameraBlocks& m = *problem_.cameras;
    const Points4& P = *problem_.points;
    Z_.setZero(size(), 16);
    for (FrameIndex f = 0; f < F_; ++f) {
      if (layout_.kind[f] == CameraKind::kConstant) continue;
      Z_.template block<B, 16>(B * f, 0) = CameraCoarseRows(f, m[f]);
    }
    Mat16 E = Mat16::Zero();
    for (FrameIndex f = 0; f < F_; ++f) {
      if (layout_.kind[f] == CameraKind::kConstant) continue;
      const MatBx16 Zf = Z_.template block<B, 16>(B * f, 0);
      E.noalias() += Zf.transpose() * system_.U_damping()[f].asDiagonal() * Zf;
      const Eigen::Matrix<double, 1, 16> n = linear_.norm_jacobian[f].transpose() * Zf;
      E.noalias() += n.transpose() * n;
    }
    // Observations of kOther cameras: their rows of J_c Z, per point.
    std::vector<int> special(N_, -1);
    std::vector<Mat16, Eigen::aligned_allocator<Mat16>> special_H;
    std::vector<Mat3x16, Eigen::aligned_allocator<Mat3x16>> special_A;
    for (std::size_t k = 0; k < terms_.size(); ++k) {
      const ReprojectionTerm& t = terms_[k];
      if (layout_.kind[t.frame] != CameraKind::kOther) continue;
      if (special[t.track] < 0) {
        special[t.track] = static_cast<int>(special_H.size());
        special_H.push_back(Mat16::Zero());
        special_A.push_back(Mat3x16::Zero());
      }
      const Eigen::Matrix<double, 2, 16> JZ = linear_.Jc[k] * Z_.template block<B, 16>(B * t.frame, 0);
      special_H[special[t.track]].noalias() += JZ.transpose() * JZ;
      special_A[special[t.track]].noalias() += linear_.Jp[k].transpose() * JZ;
    }
    for (TrackIndex t = 0; t < N_; ++t) {
      if (!layout_.moving_point[t]) continue;
      const Vec4 p = P.col(t);
      // Σ (J_P ⊗ pᵀ)ᵀ (J_P ⊗ pᵀ) = G ⊗ p pᵀ and Σ J_pᵀ (J_P ⊗ pᵀ) = (Sᵀ Bᵀ G) ⊗ pᵀ.
      const Mat4 ppT = p * p.transpose();
      const Mat3x4 C = linear_.point_scale[t].asDiagonal() * linear_.basis[t].transpose() * linear_.G[t];
      Mat16 H;
      Mat3x16 A;
      for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4; ++b) {
          A.col(4 * a + b) = C.col(a) * p(b);
          for (int c = 0; c < 4; ++c) {
            for (int d = 0; d < 4; ++d) H(4 * a + b, 4 * c + d) = linear_.G[t](a, c) * ppT(b, d);
          }
        }
      }
      if (special[t] >= 0) {
        H += special_H[special[t]];
        A += special_A[special[t]];
      }
      E.noalias() += H - A.transpose() * system_.V_inverse()[t] * A;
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

  // z += Z (Zᵀ S Z)⁺ Zᵀ r once Build ran (nothing before).
  void AddCorrection(const VectorXd& r, VectorXd* z) const {
    if (use_coarse_ && layout_.segments > 1) {
      const std::vector<int>& segment = problem_.coarse_segment;
      VectorXd c = VectorXd::Zero(16 * layout_.segments);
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
    if (layout_.segments == 1) return Z_;
    Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(size(), 16 * layout_.segments);
    for (FrameIndex f = 0; f < F_; ++f) {
      Z.template block<B, 16>(B * f, 16 * problem_.coarse_segment[f]) = Zf_[f];
    }
    return Z;
  }
  Eigen::MatrixXd coarse() const {
    if (layout_.segments == 1) return coarse_;
    Eigen::MatrixXd E = segmented_coarse_;
    E.diagonal().array() -= 1e-10 * E.diagonal().cwiseAbs().maxCoeff() / (1.0 + 1e-10);
    return E;
  }

 private:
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
    const int S = layout_.segments;
    Zf_.assign(F_, MatBx16::Zero());
    for (FrameIndex f = 0; f < F_; ++f) {
      if (layout_.kind[f] != CameraKind::kConstant) Zf_[f] = CameraCoarseRows(f, m[f]);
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
      if (layout_.kind[f] == CameraKind::kConstant) continue;
      const MatBx16& Z = Zf_[f];
      Mat16 block = Z.transpose() * system_.U_damping()[f].asDiagonal() * Z;
      const Eigen::Matrix<double, 1, 16> n = linear_.norm_jacobian[f].transpose() * Z;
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
      if (!layout_.moving_point[t]) continue;
      parts.clear();
      auto part = [&](int s) -> Part& {
        for (Part& q : parts) {
          if (q.segment == s) return q;
        }
        parts.push_back({s, Mat4::Zero(), Mat16::Zero(), Mat3x16::Zero()});
        return parts.back();
      };
      for (std::int64_t i = layout_.point_terms_begin[t]; i < layout_.point_terms_begin[t + 1]; ++i) {
        const std::int64_t k = layout_.point_terms[static_cast<std::size_t>(i)];
        const FrameIndex f = terms_[static_cast<std::size_t>(k)].frame;
        if (layout_.kind[f] == CameraKind::kScaleHeld) {
          part(segment[f]).G.noalias() += linear_.JP[k].transpose() * linear_.JP[k];
        } else if (layout_.kind[f] == CameraKind::kOther) {
          const Eigen::Matrix<double, 2, 16> JZ = linear_.Jc[k] * Zf_[f];
          Part& q = part(segment[f]);
          q.H.noalias() += JZ.transpose() * JZ;
          q.A.noalias() += linear_.Jp[k].transpose() * JZ;
        }
      }
      const Vec4 p = P.col(t);
      const Mat4 ppT = p * p.transpose();
      for (Part& q : parts) {
        const Mat3x4 C = linear_.point_scale[t].asDiagonal() * linear_.basis[t].transpose() * q.G;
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
        const Eigen::Matrix<double, 3, 16> VA = system_.V_inverse()[t] * parts[i].A;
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

  void GroupTermsByPoint() const { residuals_.GroupTermsByPoint(); }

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
        if (layout_.kind[f] == CameraKind::kScaleHeld) {
          d -= layout_.held[f] >= 0 ? Vec12(d(layout_.held[f]) / m(layout_.held[f]) * m)
                             : Vec12(d.dot(m) / m.squaredNorm() * m);
        }
        for (std::size_t e = 0; e < free.size(); ++e) {
          const auto i = static_cast<Eigen::Index>(e);
          rows(i, 4 * a + b) = d(free[e]) / linear_.camera_scale[f](i);
        }
      }
    }
    return rows;
  }

  const SchurResiduals<B>& residuals_;
  const ReducedCameraSystem<B>& system_;
  const SchurLmProblem& problem_;
  const std::vector<ReprojectionTerm>& terms_;
  const int F_, N_;
  const SchurLayout& layout_;
  const SchurLinearization<B>& linear_;

  AlignedVector<MatBx16> Zf_;  // segmented: each camera's 16 coarse columns
  Eigen::SparseMatrix<double> segmented_coarse_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> segmented_solver_;
  Eigen::MatrixXd Z_;
  Mat16 coarse_ = Mat16::Zero();
  Mat16 coarse_inverse_ = Mat16::Zero();
  bool use_coarse_ = false;
};

}  // namespace psfm::ba_internal::schur
