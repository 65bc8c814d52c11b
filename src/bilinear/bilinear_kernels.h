// The inner loops of the bilinear method, over plain arrays laid out for them:
// per observation a few dozen multiply-adds against data the loop streams, so
// their speed is that of the arithmetic only if the data arrive in order and
// the arithmetic is vectorized.
//
// Layout (built once per run by BilinearProblem):
//  - frame order (observations of a frame contiguous, as in Tracks): the track
//    index, (p0, p1, p2, w) and the weighted products w (p pᵀ) upper triangle;
//  - track order (observations of a track contiguous): the frame index and
//    (p0, p1, p2, w), a copy so that the point step streams instead of
//    gathering from all over the frame-ordered arrays;
//  - cameras as row-major 12-vectors, points as 4-vectors, contiguous.
//
// The kernels themselves are kernels/bilinear_steps.h's back ends, portable
// C++ and AVX2 + FMA intrinsics (src/kernels/avx2_backend.cc, compiled for
// that target alone and called only on a CPU that has it); this table picks
// one at run time. Plain doubles cross the boundary, never Eigen types, whose
// layout assumptions would differ between the two. The implementations agree
// to rounding (they sum in other orders); on one machine the choice is fixed,
// so results do not depend on the thread count.
#pragma once

#include <cstdint>

namespace psfm {
namespace bilinear_kernels {

struct Kernels {
  // Σ over a frame's observations of w (p pᵀ) ⊗ (P Pᵀ), as the 6 × 10 distinct
  // products (upper triangles of p pᵀ and P Pᵀ), into T[c * 12 + a] (a < 10;
  // rows padded to 12; T is overwritten).
  void (*camera_normal_products)(const double* weighted_pp, const std::int32_t* track,
                                 const double* points, std::int64_t count, double* T);
  // Σ over a track's observations of w (G_i − r rᵀ), r = M_iᵀ p, G_i = M_iᵀ M_i,
  // as the 10 distinct entries of the symmetric 4 × 4 (upper triangle, row by
  // row) into D10 (overwritten). G12: the 10 entries of each G_i, padded to 12.
  void (*point_normal_products)(const std::int32_t* frame, const double* pw, const double* cameras,
                                const double* G12, std::int64_t count, double* D10);
  // A frame's share of E, Σ w |p × M P|²; in *reprojection_sq the sum of the
  // squared reprojection errors in the frame's normalized coordinates,
  // |p_xy / p_z − (M P)_xy / (M P)_z|² (infinite for a point on the principal
  // plane); and, when `energy` is not null, |M P|² of each observation written
  // to energy[position[k]] (its slot in track order), with their sum in
  // *energy_sum.
  double (*frame_cost)(const std::int32_t* track, const double* pw, const double* m,
                       const double* points, std::int64_t count, const std::int32_t* position,
                       double* energy, double* energy_sum, double* reprojection_sq);
  const char* name;
};

const Kernels& PortableKernels();
// Null when the build or the CPU lacks AVX2 and FMA.
const Kernels* Avx2Kernels();
// AVX2 where the CPU has it, unless the environment says PSFM_SIMD=portable
// (read at each call: for tests and for comparing the two).
const Kernels& SelectKernels();

}  // namespace bilinear_kernels
}  // namespace psfm
