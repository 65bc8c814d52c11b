// Table IV's accumulations in AVX2 + FMA intrinsics (kernels/bilinear_steps.h).
// Compiled with the target attribute per function rather than -mavx2 for the
// file, so that nothing else in it (inline library code) is built for a CPU
// the program may not run on; called only when the CPU reports both features.
#include "psfm/kernels/bilinear_steps.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PSFM_HAVE_AVX2_KERNELS 1
#include <immintrin.h>
#endif

namespace psfm::kernels {

#if PSFM_HAVE_AVX2_KERNELS
namespace {

#define PSFM_AVX2 __attribute__((target("avx2,fma")))

// The 10 distinct products of a 4-vector v, (v0v0 v0v1 v0v2 v0v3 | v1v1 v1v2
// v1v3 v2v2 | v2v3 v3v3 · ·), as three registers; the last two lanes hold
// products nobody reads.
PSFM_AVX2 inline void DistinctProducts(__m256d v, __m256d* a, __m256d* b, __m256d* c) {
  *a = _mm256_mul_pd(_mm256_permute4x64_pd(v, 0x00), v);
  *b = _mm256_mul_pd(_mm256_permute4x64_pd(v, 0x95),   // v1 v1 v1 v2
                     _mm256_permute4x64_pd(v, 0xB9));  // v1 v2 v3 v2
  *c = _mm256_mul_pd(_mm256_permute4x64_pd(v, 0xFE),   // v2 v3 v3 v3
                     _mm256_permute4x64_pd(v, 0xFF));  // v3 v3 v3 v3
}

// Two passes over the frame, three rows of T each: 9 accumulators, 3
// products and a broadcast fit the 16 registers, where all 18 accumulators at
// once would spill to memory on every observation.
PSFM_AVX2 void Avx2CameraNormalProducts(const double* weighted_pp, const std::int32_t* track,
                                    const double* points, std::int64_t count, double* T) {
  for (int half = 0; half < 2; ++half) {
    __m256d acc[3][3];
    for (auto& row : acc) {
      for (auto& a : row) a = _mm256_setzero_pd();
    }
    const double* pp = weighted_pp + 3 * half;
    for (std::int64_t k = 0; k < count; ++k, pp += 6) {
      const __m256d P = _mm256_loadu_pd(points + 4 * static_cast<std::int64_t>(track[k]));
      __m256d PP[3];
      DistinctProducts(P, &PP[0], &PP[1], &PP[2]);
      for (int c = 0; c < 3; ++c) {
        const __m256d s = _mm256_broadcast_sd(pp + c);
        for (int a = 0; a < 3; ++a) acc[c][a] = _mm256_fmadd_pd(s, PP[a], acc[c][a]);
      }
    }
    for (int c = 0; c < 3; ++c) {
      for (int a = 0; a < 3; ++a) _mm256_storeu_pd(T + 12 * (3 * half + c) + 4 * a, acc[c][a]);
    }
  }
  for (int c = 0; c < 6; ++c) T[12 * c + 10] = T[12 * c + 11] = 0.0;
}

PSFM_AVX2 void Avx2PointNormalProducts(const std::int32_t* frame, const double* pw,
                                   const double* cameras, const double* G12, std::int64_t count,
                                   double* D10) {
  __m256d g0 = _mm256_setzero_pd(), g1 = g0, g2 = g0, r0 = g0, r1 = g0, r2 = g0;
  for (std::int64_t t = 0; t < count; ++t) {
    const std::int64_t i = frame[t];
    const double* m = cameras + 12 * i;
    const double* g = G12 + 12 * i;
    const double* q = pw + 4 * t;
    __m256d r = _mm256_mul_pd(_mm256_broadcast_sd(q), _mm256_loadu_pd(m));
    r = _mm256_fmadd_pd(_mm256_broadcast_sd(q + 1), _mm256_loadu_pd(m + 4), r);
    r = _mm256_fmadd_pd(_mm256_broadcast_sd(q + 2), _mm256_loadu_pd(m + 8), r);
    const __m256d w = _mm256_broadcast_sd(q + 3);
    g0 = _mm256_fmadd_pd(w, _mm256_loadu_pd(g), g0);
    g1 = _mm256_fmadd_pd(w, _mm256_loadu_pd(g + 4), g1);
    g2 = _mm256_fmadd_pd(w, _mm256_loadu_pd(g + 8), g2);
    __m256d a, b, c;
    DistinctProducts(r, &a, &b, &c);
    r0 = _mm256_fmadd_pd(w, a, r0);
    r1 = _mm256_fmadd_pd(w, b, r1);
    r2 = _mm256_fmadd_pd(w, c, r2);
  }
  alignas(32) double out[12];
  _mm256_store_pd(out, _mm256_sub_pd(g0, r0));
  _mm256_store_pd(out + 4, _mm256_sub_pd(g1, r1));
  _mm256_store_pd(out + 8, _mm256_sub_pd(g2, r2));
  for (int a = 0; a < 10; ++a) D10[a] = out[a];
}

PSFM_AVX2 double Avx2FrameCost(const std::int32_t* track, const double* pw, const double* m,
                           const double* points, std::int64_t count, const std::int32_t* position,
                           double* energy, double* energy_sum, double* reprojection_sq) {
  // The columns of M (lane 3 zero), so that M P is four multiply-adds.
  __m256d col[4];
  for (int a = 0; a < 4; ++a) col[a] = _mm256_setr_pd(m[a], m[4 + a], m[8 + a], 0.0);
  __m256d cost = _mm256_setzero_pd(), reprojection = _mm256_setzero_pd();
  double total = 0.0;
  for (std::int64_t k = 0; k < count; ++k) {
    const double* P = points + 4 * static_cast<std::int64_t>(track[k]);
    __m256d MP = _mm256_mul_pd(_mm256_broadcast_sd(P), col[0]);
    MP = _mm256_fmadd_pd(_mm256_broadcast_sd(P + 1), col[1], MP);
    MP = _mm256_fmadd_pd(_mm256_broadcast_sd(P + 2), col[2], MP);
    MP = _mm256_fmadd_pd(_mm256_broadcast_sd(P + 3), col[3], MP);
    const __m256d q = _mm256_loadu_pd(pw + 4 * k);
    // p × MP in lanes 0-2 (lane 3: q3 · 0 − q3 · 0 = 0).
    const __m256d q_yzx = _mm256_permute4x64_pd(q, 0xC9), q_zxy = _mm256_permute4x64_pd(q, 0xD2);
    const __m256d m_yzx = _mm256_permute4x64_pd(MP, 0xC9), m_zxy = _mm256_permute4x64_pd(MP, 0xD2);
    const __m256d cross = _mm256_fmsub_pd(q_yzx, m_zxy, _mm256_mul_pd(q_zxy, m_yzx));
    cost = _mm256_fmadd_pd(_mm256_permute4x64_pd(q, 0xFF), _mm256_mul_pd(cross, cross), cost);
    // Lanes 0-1: p_xy (MP)_z − (MP)_xy p_z, over (p_z (MP)_z)² (lanes 2-3 unread).
    const __m256d qz = _mm256_permute4x64_pd(q, 0xAA), mz = _mm256_permute4x64_pd(MP, 0xAA);
    const __m256d d = _mm256_fmsub_pd(q, mz, _mm256_mul_pd(MP, qz));
    const __m256d den = _mm256_mul_pd(qz, mz);
    reprojection = _mm256_add_pd(reprojection, _mm256_div_pd(_mm256_mul_pd(d, d), _mm256_mul_pd(den, den)));
    if (energy) {
      const __m256d e2 = _mm256_mul_pd(MP, MP);
      const __m128d lo = _mm256_castpd256_pd128(e2), hi = _mm256_extractf128_pd(e2, 1);
      const double e = _mm_cvtsd_f64(_mm_add_sd(_mm_add_sd(lo, _mm_unpackhi_pd(lo, lo)), hi));
      energy[position[k]] = e;
      total += e;
    }
  }
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, reprojection);
  *reprojection_sq = lanes[0] + lanes[1];
  _mm256_store_pd(lanes, cost);
  if (energy_sum) *energy_sum = total;
  return (lanes[0] + lanes[1]) + lanes[2];
}

}  // namespace
#endif

bool Avx2Backend::Available() {
#if PSFM_HAVE_AVX2_KERNELS
  static const bool supported = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return supported;
#else
  return false;
#endif
}

#if PSFM_HAVE_AVX2_KERNELS
void Avx2Backend::CameraNormalProducts(const double* weighted_pp, const std::int32_t* track,
                                       const double* points, std::int64_t count, double* T) {
  Avx2CameraNormalProducts(weighted_pp, track, points, count, T);
}

void Avx2Backend::PointNormalProducts(const std::int32_t* frame, const double* pw,
                                      const double* cameras, const double* G12, std::int64_t count,
                                      double* D10) {
  Avx2PointNormalProducts(frame, pw, cameras, G12, count, D10);
}

double Avx2Backend::FrameCost(const std::int32_t* track, const double* pw, const double* m,
                              const double* points, std::int64_t count,
                              const std::int32_t* position, double* energy, double* energy_sum,
                              double* reprojection_sq) {
  return Avx2FrameCost(track, pw, m, points, count, position, energy, energy_sum, reprojection_sq);
}
#else
// Without the intrinsics: never Available(), so never called.
void Avx2Backend::CameraNormalProducts(const double*, const std::int32_t*, const double*,
                                       std::int64_t, double*) {}
void Avx2Backend::PointNormalProducts(const std::int32_t*, const double*, const double*,
                                      const double*, std::int64_t, double*) {}
double Avx2Backend::FrameCost(const std::int32_t*, const double*, const double*, const double*,
                              std::int64_t, const std::int32_t*, double*, double*, double*) {
  return 0.0;
}
#endif

}  // namespace psfm::kernels
