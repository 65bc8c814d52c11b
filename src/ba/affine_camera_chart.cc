#include "psfm/ba/affine_camera_chart.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace psfm {

Vec12 AffineCameraChart::At(const double* delta) const {
  Vec12 m = anchor;
  for (int k = 0; k < tangent_size; ++k) m[free[k]] += delta[k];
  return m;
}

double AffineCameraChart::Stretch(const Vec12& m) const {
  const double anchor_norm = anchor.norm(), m_norm = m.norm();
  double stretch = 1.0;
  for (int i = 0, k = 0; i < 12; ++i) {
    if (k < tangent_size && free[k] == i) {
      ++k;
      continue;
    }
    const double at_anchor = std::abs(anchor[i]) / anchor_norm;
    const double at_m = std::abs(m[i]) / m_norm;
    if (at_anchor == 0.0) continue;
    stretch = at_m > 0.0 ? std::max(stretch, at_anchor / at_m)
                         : std::numeric_limits<double>::infinity();
  }
  return stretch;
}

bool MakeAffineChart(const Vec12& anchor, const Eigen::Matrix<double, 12, Eigen::Dynamic>& orbit,
                     AffineCameraChart* chart) {
  const int D = static_cast<int>(orbit.cols());
  if (D < 1 || D > 5 || !anchor.allFinite() || !orbit.allFinite()) return false;
  // Orbitᵀ = P⁻¹ L U Q⁻¹: the first D columns Q picks carry the best
  // conditioned D x D block of the orbit's directions; holding those entries
  // removes the orbit's freedom.
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(orbit.transpose());
  if (lu.rank() < D) return false;
  const Eigen::VectorXi order = lu.permutationQ().indices();
  std::array<bool, 12> held{};
  for (int i = 0; i < D; ++i) held[order[i]] = true;
  AffineCameraChart c;
  c.anchor = anchor;
  c.tangent_size = 12 - D;
  int k = 0;
  for (int i = 0; i < 12; ++i) {
    if (!held[i]) c.free[k++] = i;
  }
  *chart = c;
  return true;
}

bool MakeViewChart(const Vec12& anchor, AffineCameraChart* chart) {
  if (!(anchor.squaredNorm() > 0.0)) return false;
  return MakeAffineChart(anchor, anchor, chart);
}

bool MakeTwoViewChart(const Vec12& anchor, AffineCameraChart* chart) {
  Eigen::Matrix<double, 12, 5> orbit = Eigen::Matrix<double, 12, 5>::Zero();
  orbit.col(0) = anchor;
  double a = 0.0, b = 0.0;
  for (int r = 0; r < 3; ++r) {
    b += anchor(4 * r + 3) * anchor(4 * r + 3);
    for (int k = 0; k < 3; ++k) {
      a += anchor(4 * r + k) * anchor(4 * r + k);
      orbit(4 * r + k, 1) = anchor(4 * r + k);
      orbit(4 * r + k, 2 + k) = anchor(4 * r + 3);
    }
  }
  if (!(a > 0.0) || !(b > 0.0)) return false;
  return MakeAffineChart(anchor, orbit, chart);
}

}  // namespace psfm
