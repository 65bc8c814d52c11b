#include "bilinear_kernels.h"

#include <cstdlib>
#include <cstring>

namespace psfm {
namespace bilinear_kernels {
namespace {

void CameraNormalProducts(const double* weighted_pp, const std::int32_t* track,
                          const double* points, std::int64_t count, double* T) {
  double acc[6][12] = {};
  for (std::int64_t k = 0; k < count; ++k) {
    const double* P = points + 4 * static_cast<std::int64_t>(track[k]);
    const double PP[12] = {P[0] * P[0], P[0] * P[1], P[0] * P[2], P[0] * P[3],
                           P[1] * P[1], P[1] * P[2], P[1] * P[3], P[2] * P[2],
                           P[2] * P[3], P[3] * P[3], 0.0,         0.0};
    const double* pp = weighted_pp + 6 * k;
    for (int c = 0; c < 6; ++c) {
      for (int a = 0; a < 12; ++a) acc[c][a] += pp[c] * PP[a];
    }
  }
  for (int c = 0; c < 6; ++c) {
    for (int a = 0; a < 12; ++a) T[c * 12 + a] = acc[c][a];
  }
}

void PointNormalProducts(const std::int32_t* frame, const double* pw, const double* cameras,
                         const double* G12, std::int64_t count, double* D10) {
  double acc[12] = {};
  for (std::int64_t t = 0; t < count; ++t) {
    const std::int64_t i = frame[t];
    const double* m = cameras + 12 * i;
    const double* g = G12 + 12 * i;
    const double* q = pw + 4 * t;
    double r[4];
    for (int a = 0; a < 4; ++a) r[a] = q[0] * m[a] + q[1] * m[4 + a] + q[2] * m[8 + a];
    const double rr[12] = {r[0] * r[0], r[0] * r[1], r[0] * r[2], r[0] * r[3],
                           r[1] * r[1], r[1] * r[2], r[1] * r[3], r[2] * r[2],
                           r[2] * r[3], r[3] * r[3], 0.0,         0.0};
    const double w = q[3];
    for (int a = 0; a < 12; ++a) acc[a] += w * (g[a] - rr[a]);
  }
  for (int a = 0; a < 10; ++a) D10[a] = acc[a];
}

double FrameCost(const std::int32_t* track, const double* pw, const double* m,
                 const double* points, std::int64_t count, const std::int32_t* position,
                 double* energy, double* energy_sum, double* reprojection_sq) {
  double cost = 0.0, total = 0.0, reprojection = 0.0;
  for (std::int64_t k = 0; k < count; ++k) {
    const double* P = points + 4 * static_cast<std::int64_t>(track[k]);
    const double* q = pw + 4 * k;
    double MP[3];
    for (int r = 0; r < 3; ++r) {
      MP[r] = m[4 * r] * P[0] + m[4 * r + 1] * P[1] + m[4 * r + 2] * P[2] + m[4 * r + 3] * P[3];
    }
    const double c0 = q[1] * MP[2] - q[2] * MP[1];
    const double c1 = q[2] * MP[0] - q[0] * MP[2];
    const double c2 = q[0] * MP[1] - q[1] * MP[0];
    cost += q[3] * (c0 * c0 + c1 * c1 + c2 * c2);
    // (p_xy (MP)_z − (MP)_xy p_z) / (p_z (MP)_z): one division, not two.
    const double dx = q[0] * MP[2] - MP[0] * q[2], dy = q[1] * MP[2] - MP[1] * q[2];
    const double den = q[2] * MP[2];
    reprojection += (dx * dx + dy * dy) / (den * den);
    if (energy) {
      const double e = MP[0] * MP[0] + MP[1] * MP[1] + MP[2] * MP[2];
      energy[position[k]] = e;
      total += e;
    }
  }
  if (energy_sum) *energy_sum = total;
  *reprojection_sq = reprojection;
  return cost;
}

}  // namespace

const Kernels& PortableKernels() {
  static const Kernels kernels{&CameraNormalProducts, &PointNormalProducts, &FrameCost, "portable"};
  return kernels;
}

const Kernels& SelectKernels() {
  const char* simd = std::getenv("PSFM_SIMD");
  if (simd && std::strcmp(simd, "portable") == 0) return PortableKernels();
  const Kernels* avx2 = Avx2Kernels();
  return avx2 ? *avx2 : PortableKernels();
}

}  // namespace bilinear_kernels
}  // namespace psfm
