// The residual of projective bundle adjustment: the reprojection error of one
// observation in PIXELS, computed from a camera and an observation expressed in
// the Hartley-normalized coordinates of the observation's frame.
//
// Normalization is isotropic per frame (geometry/normalization.h): a pixel
// point x maps to s (x − c). Projection commutes with that similarity, so
//   π(T M P) − T x = s (π(M P) − x),
// and the pixel residual is (π(M_n P) − p_n) / s with M_n = T M and p_n = T x.
// Dividing by s keeps every residual (and hence the cost, the robust loss scale
// and the tolerances) in pixels while the parameters live in well conditioned
// coordinates.
//
// Parameter blocks: the camera m (12, the ROWS of M_n stacked, docs/conventions.md)
// and the homogeneous point P (4). π(M P) = (m1·P, m2·P) / (m3·P).
#pragma once

#include <cmath>

#include <ceres/sized_cost_function.h>

#include "psfm/core/types.h"

namespace psfm {

// Analytic Jacobians: what RunBundleAdjustment uses (no Jet arithmetic in the
// inner loop).
class ProjectiveReprojectionError final : public ceres::SizedCostFunction<2, 12, 4> {
 public:
  // (x, y): the observation in normalized coordinates; scale: the frame's s
  // (normalized = s · pixels + t), > 0.
  ProjectiveReprojectionError(double x, double y, double scale)
      : x_(x), y_(y), inverse_scale_(1.0 / scale) {}

  // Returns false (Ceres then rejects the step, or fails at the start) when the
  // point lies exactly on the camera's principal plane, or when anything is
  // not finite: the residual does not exist there.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* m = parameters[0];
    const double* P = parameters[1];
    const double u = m[0] * P[0] + m[1] * P[1] + m[2] * P[2] + m[3] * P[3];
    const double v = m[4] * P[0] + m[5] * P[1] + m[6] * P[2] + m[7] * P[3];
    const double w = m[8] * P[0] + m[9] * P[1] + m[10] * P[2] + m[11] * P[3];
    if (w == 0.0) return false;
    const double inverse_w = 1.0 / w;
    const double px = u * inverse_w, py = v * inverse_w;
    residuals[0] = (px - x_) * inverse_scale_;
    residuals[1] = (py - y_) * inverse_scale_;
    if (!std::isfinite(residuals[0]) || !std::isfinite(residuals[1])) return false;
    if (jacobians == nullptr) return true;
    // d(u/w) = (du − (u/w) dw) / w, and likewise for v; g folds 1/w and 1/s.
    const double g = inverse_w * inverse_scale_;
    if (jacobians[0] != nullptr) {
      double* J = jacobians[0];  // 2 x 12, row-major
      for (int k = 0; k < 4; ++k) {
        const double gP = g * P[k];
        J[k] = gP;
        J[4 + k] = 0.0;
        J[8 + k] = -px * gP;
        J[12 + k] = 0.0;
        J[16 + k] = gP;
        J[20 + k] = -py * gP;
      }
    }
    if (jacobians[1] != nullptr) {
      double* J = jacobians[1];  // 2 x 4, row-major
      for (int k = 0; k < 4; ++k) {
        J[k] = g * (m[k] - px * m[8 + k]);
        J[4 + k] = g * (m[4 + k] - py * m[8 + k]);
      }
    }
    return true;
  }

  double x() const { return x_; }
  double y() const { return y_; }
  double scale() const { return 1.0 / inverse_scale_; }

 private:
  double x_, y_;
  double inverse_scale_;
};

// The same residual as a templated functor, for ceres::AutoDiffCostFunction<
// ProjectiveReprojectionFunctor, 2, 12, 4>: the reference the analytic
// Jacobians are tested against.
struct ProjectiveReprojectionFunctor {
  ProjectiveReprojectionFunctor(double x, double y, double scale)
      : x(x), y(y), inverse_scale(1.0 / scale) {}

  template <typename T>
  bool operator()(const T* m, const T* P, T* residuals) const {
    const T u = m[0] * P[0] + m[1] * P[1] + m[2] * P[2] + m[3] * P[3];
    const T v = m[4] * P[0] + m[5] * P[1] + m[6] * P[2] + m[7] * P[3];
    const T w = m[8] * P[0] + m[9] * P[1] + m[10] * P[2] + m[11] * P[3];
    if (w == T(0.0)) return false;
    residuals[0] = (u / w - x) * inverse_scale;
    residuals[1] = (v / w - y) * inverse_scale;
    return true;
  }

  double x, y;
  double inverse_scale;
};

}  // namespace psfm
