// The inner steps of Mahamud et al.'s iterative bilinear algorithm (Table IV,
// §4), as header templates a pipeline can use on its own:
//  - the camera step: per frame i, m_i ← the smallest eigenvector of the 12 × 12
//    Σ_j w_ij (p_ij p_ijᵀ-derived) ⊗ (P_j P_jᵀ) normal matrix of |p_ij × M_i P_j|²;
//  - the point step: per track j, P_j ← the smallest eigenvector of the 4 × 4
//    Σ_i w_ij (M_iᵀ M_i − r rᵀ), r = M_iᵀ p_ij;
//  - the cost E = Σ w |p × M P|² of a frame, with the reprojection errors and
//    the depth energies |M P|² in the same pass.
// The accumulations are a back end's (the data streamed as bilinear_kernels.h
// in src/bilinear lays them out: per observation p = (p0, p1, p2) and w, the
// weighted distinct products of p pᵀ; cameras as row-major 12-vectors, points
// as 4-vectors). Two back ends: PortableBackend<Scalar>, plain C++ for any
// floating-point Scalar, and Avx2Backend (doubles, AVX2 + FMA intrinsics,
// compiled for that target alone in src/kernels/avx2_backend.cc and to be
// called only when Available()). They agree to rounding: they sum in other
// orders. The eigen-steps themselves are linalg/symmetric_eigen.h's certified
// ComputeSmallestEigenpair, in double.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "psfm/linalg/symmetric_eigen.h"

namespace psfm::kernels {

template <typename S>
struct PortableBackend {
  using Scalar = S;
  static constexpr const char* kName = "portable";

  // Σ over a frame's observations of w (p pᵀ) ⊗ (P Pᵀ), as the 6 × 10 distinct
  // products (upper triangles of p pᵀ and P Pᵀ), into T[c * 12 + a] (a < 10;
  // rows padded to 12; T is overwritten).
  static void CameraNormalProducts(const S* weighted_pp, const std::int32_t* track, const S* points,
                                   std::int64_t count, S* T) {
    S acc[6][12] = {};
    for (std::int64_t k = 0; k < count; ++k) {
      const S* P = points + 4 * static_cast<std::int64_t>(track[k]);
      const S PP[12] = {P[0] * P[0], P[0] * P[1], P[0] * P[2], P[0] * P[3],
                        P[1] * P[1], P[1] * P[2], P[1] * P[3], P[2] * P[2],
                        P[2] * P[3], P[3] * P[3], S(0),        S(0)};
      const S* pp = weighted_pp + 6 * k;
      for (int c = 0; c < 6; ++c) {
        for (int a = 0; a < 12; ++a) acc[c][a] += pp[c] * PP[a];
      }
    }
    for (int c = 0; c < 6; ++c) {
      for (int a = 0; a < 12; ++a) T[c * 12 + a] = acc[c][a];
    }
  }

  // Σ over a track's observations of w (G_i − r rᵀ), r = M_iᵀ p, G_i = M_iᵀ M_i,
  // as the 10 distinct entries of the symmetric 4 × 4 (upper triangle, row by
  // row) into D10 (overwritten). G12: the 10 entries of each G_i, padded to 12.
  static void PointNormalProducts(const std::int32_t* frame, const S* pw, const S* cameras,
                                  const S* G12, std::int64_t count, S* D10) {
    S acc[12] = {};
    for (std::int64_t t = 0; t < count; ++t) {
      const std::int64_t i = frame[t];
      const S* m = cameras + 12 * i;
      const S* g = G12 + 12 * i;
      const S* q = pw + 4 * t;
      S r[4];
      for (int a = 0; a < 4; ++a) r[a] = q[0] * m[a] + q[1] * m[4 + a] + q[2] * m[8 + a];
      const S rr[12] = {r[0] * r[0], r[0] * r[1], r[0] * r[2], r[0] * r[3],
                        r[1] * r[1], r[1] * r[2], r[1] * r[3], r[2] * r[2],
                        r[2] * r[3], r[3] * r[3], S(0),        S(0)};
      const S w = q[3];
      for (int a = 0; a < 12; ++a) acc[a] += w * (g[a] - rr[a]);
    }
    for (int a = 0; a < 10; ++a) D10[a] = acc[a];
  }

  // A frame's share of E, Σ w |p × M P|²; in *reprojection_sq the sum of the
  // squared reprojection errors in the frame's normalized coordinates,
  // |p_xy / p_z − (M P)_xy / (M P)_z|² (infinite for a point on the principal
  // plane); and, when `energy` is not null, |M P|² of each observation written
  // to energy[position[k]] (its slot in track order), with their sum in
  // *energy_sum.
  static S FrameCost(const std::int32_t* track, const S* pw, const S* m, const S* points,
                     std::int64_t count, const std::int32_t* position, S* energy, S* energy_sum,
                     S* reprojection_sq) {
    S cost = 0, total = 0, reprojection = 0;
    for (std::int64_t k = 0; k < count; ++k) {
      const S* P = points + 4 * static_cast<std::int64_t>(track[k]);
      const S* q = pw + 4 * k;
      S MP[3];
      for (int r = 0; r < 3; ++r) {
        MP[r] = m[4 * r] * P[0] + m[4 * r + 1] * P[1] + m[4 * r + 2] * P[2] + m[4 * r + 3] * P[3];
      }
      const S c0 = q[1] * MP[2] - q[2] * MP[1];
      const S c1 = q[2] * MP[0] - q[0] * MP[2];
      const S c2 = q[0] * MP[1] - q[1] * MP[0];
      cost += q[3] * (c0 * c0 + c1 * c1 + c2 * c2);
      // (p_xy (MP)_z − (MP)_xy p_z) / (p_z (MP)_z): one division, not two.
      const S dx = q[0] * MP[2] - MP[0] * q[2], dy = q[1] * MP[2] - MP[1] * q[2];
      const S den = q[2] * MP[2];
      reprojection += (dx * dx + dy * dy) / (den * den);
      if (energy) {
        const S e = MP[0] * MP[0] + MP[1] * MP[1] + MP[2] * MP[2];
        energy[position[k]] = e;
        total += e;
      }
    }
    if (energy_sum) *energy_sum = total;
    *reprojection_sq = reprojection;
    return cost;
  }
};

// The same three in AVX2 + FMA, doubles. Available(): the build and the CPU
// have both; calling the others otherwise is undefined.
struct Avx2Backend {
  using Scalar = double;
  static constexpr const char* kName = "avx2";
  static bool Available();
  static void CameraNormalProducts(const double* weighted_pp, const std::int32_t* track,
                                   const double* points, std::int64_t count, double* T);
  static void PointNormalProducts(const std::int32_t* frame, const double* pw, const double* cameras,
                                  const double* G12, std::int64_t count, double* D10);
  static double FrameCost(const std::int32_t* track, const double* pw, const double* m,
                          const double* points, std::int64_t count, const std::int32_t* position,
                          double* energy, double* energy_sum, double* reprojection_sq);
};

// The camera step's 12 × 12 normal matrix from CameraNormalProducts' T: block
// (r, c) of 4 × 4 is δ_rc Σ_a T_aa − T_rc over the pairs of rows of p pᵀ, the
// quadratic form of |p × M P|² in the row-major m.
template <typename S>
Eigen::Matrix<S, 12, 12> CameraNormalMatrix(const S* T) {
  static constexpr int kPair[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
  static constexpr int kSym[4][4] = {{0, 1, 2, 3}, {1, 4, 5, 6}, {2, 5, 7, 8}, {3, 6, 8, 9}};
  S trace[10];
  for (int a = 0; a < 10; ++a) trace[a] = T[0 * 12 + a] + T[3 * 12 + a] + T[5 * 12 + a];
  Eigen::Matrix<S, 12, 12> A;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      const S* Tpc = T + 12 * kPair[r][c];
      for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4; ++b) {
          const int ab = kSym[a][b];
          A(4 * r + a, 4 * c + b) = (r == c ? trace[ab] : S(0)) - Tpc[ab];
        }
      }
    }
  }
  return A;
}

// The point step's 4 × 4 normal matrix from PointNormalProducts' D10.
template <typename S>
Eigen::Matrix<S, 4, 4> PointNormalMatrix(const S* D10) {
  Eigen::Matrix<S, 4, 4> D;
  D << D10[0], D10[1], D10[2], D10[3], D10[1], D10[4], D10[5], D10[6], D10[2], D10[5], D10[7],
      D10[8], D10[3], D10[6], D10[8], D10[9];
  return D;
}

// Table IV's camera step for one frame: its count observations' data, the
// points, the current camera as the warm start (or null).
template <typename Backend, typename S = typename Backend::Scalar>
SmallestEigenpair<12> CameraStep(const S* weighted_pp, const std::int32_t* track, const S* points,
                                 std::int64_t count, const Eigen::Matrix<double, 12, 1>* warm) {
  alignas(64) S T[6 * 12];
  Backend::CameraNormalProducts(weighted_pp, track, points, count, T);
  return ComputeSmallestEigenpair<12>(CameraNormalMatrix(T).template cast<double>().eval(), warm);
}

// Table IV's point step for one track: its count observations' data, the
// cameras and their Gram matrices (G12), the current point as the warm start.
template <typename Backend, typename S = typename Backend::Scalar>
SmallestEigenpair<4> PointStep(const std::int32_t* frame, const S* pw, const S* cameras,
                               const S* G12, std::int64_t count,
                               const Eigen::Matrix<double, 4, 1>* warm) {
  S D10[10];
  Backend::PointNormalProducts(frame, pw, cameras, G12, count, D10);
  return ComputeSmallestEigenpair<4>(PointNormalMatrix(D10).template cast<double>().eval(), warm);
}

}  // namespace psfm::kernels
