#include "psfm/tracking/patch_alignment.h"

#include <cmath>

#include <Eigen/Dense>

#include "psfm/core/check.h"

namespace psfm::tracking {
namespace {

// Bilinear sample; false outside [0, cols − 1] × [0, rows − 1].
bool Sample(const cv::Mat& image, float x, float y, float* value) {
  if (!(x >= 0 && y >= 0 && x <= image.cols - 1 && y <= image.rows - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2);
  const float fx = x - x0, fy = y - y0;
  const float* r0 = image.ptr<float>(y0);
  const float* r1 = image.ptr<float>(y0 + 1);
  *value = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
  return true;
}

}  // namespace

bool SampleTemplate(const cv::Mat& image, const cv::Point2f& at, int radius, PatchTemplate* patch) {
  PSFM_CHECK_MSG(image.type() == CV_32FC1, "SampleTemplate needs a CV_32F image");
  patch->radius = radius;
  patch->values.clear();
  patch->values.reserve(static_cast<std::size_t>((2 * radius + 1) * (2 * radius + 1)));
  patch->a[0] = 1, patch->a[1] = 0, patch->a[2] = 0, patch->a[3] = 1;
  for (int v = -radius; v <= radius; ++v) {
    for (int u = -radius; u <= radius; ++u) {
      float value = 0;
      if (!Sample(image, at.x + u, at.y + v, &value)) return false;
      patch->values.push_back(value);
    }
  }
  return true;
}

PatchAlignment AlignPatch(const cv::Mat& image, const cv::Mat& gx, const cv::Mat& gy,
                          const PatchTemplate& patch, const cv::Point2f& start, int max_iterations) {
  PatchAlignment result;
  PSFM_CHECK_MSG(image.type() == CV_32FC1 && gx.type() == CV_32FC1 && gy.type() == CV_32FC1 &&
                     gx.size() == image.size() && gy.size() == image.size(),
                 "AlignPatch needs CV_32F images of one size");
  // p = (a11, a12, a21, a22, tx, ty, gain, bias): the template pixel at offset
  // (u, v) is modelled by gain · I(t + A (u, v)) + bias.
  Eigen::Matrix<double, 8, 1> p;
  p << patch.a[0], patch.a[1], patch.a[2], patch.a[3], start.x, start.y, 1.0, 0.0;
  const int r = patch.radius;
  // Offsets in units of the radius keep the normal equations balanced.
  const double s = std::max(1, r);
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
    std::size_t k = 0;
    for (int v = -r; v <= r; ++v) {
      for (int u = -r; u <= r; ++u, ++k) {
        const float x = static_cast<float>(p(4) + p(0) * u + p(1) * v);
        const float y = static_cast<float>(p(5) + p(2) * u + p(3) * v);
        float I = 0, Ix = 0, Iy = 0;
        if (!Sample(image, x, y, &I) || !Sample(gx, x, y, &Ix) || !Sample(gy, x, y, &Iy)) {
          return result;
        }
        const double e = p(6) * I + p(7) - patch.values[k];
        const double jx = p(6) * Ix, jy = p(6) * Iy;
        Eigen::Matrix<double, 8, 1> J;
        J << jx * u / s, jx * v / s, jy * u / s, jy * v / s, jx, jy, I, 1.0;
        H.selfadjointView<Eigen::Lower>().rankUpdate(J);
        g += J * e;
      }
    }
    const Eigen::Matrix<double, 8, 8> full = H.selfadjointView<Eigen::Lower>();
    Eigen::LDLT<Eigen::Matrix<double, 8, 8>> ldlt(full);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return result;
    Eigen::Matrix<double, 8, 1> step = -ldlt.solve(g);
    if (!step.allFinite()) return result;
    step.head<4>() /= s;
    p += step;
    result.iterations = it + 1;
    if (std::hypot(step(4), step(5)) < 1e-3) {
      result.converged = true;
      break;
    }
  }
  if (!result.converged) return result;
  // The correlation of the aligned patch with the template.
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  std::size_t k = 0;
  for (int v = -r; v <= r; ++v) {
    for (int u = -r; u <= r; ++u, ++k) {
      float I = 0;
      if (!Sample(image, static_cast<float>(p(4) + p(0) * u + p(1) * v),
                  static_cast<float>(p(5) + p(2) * u + p(3) * v), &I)) {
        result.converged = false;
        return result;
      }
      const double t = patch.values[k];
      sa += I, sb += t, saa += I * I, sbb += t * t, sab += I * t;
    }
  }
  const double n = static_cast<double>(k);
  const double var_a = saa - sa * sa / n, var_b = sbb - sb * sb / n;
  result.correlation = var_a > 0 && var_b > 0 ? (sab - sa * sb / n) / std::sqrt(var_a * var_b) : 0.0;
  result.at = cv::Point2f(static_cast<float>(p(4)), static_cast<float>(p(5)));
  for (int i = 0; i < 4; ++i) result.a[i] = static_cast<float>(p(i));
  return result;
}

}  // namespace psfm::tracking
