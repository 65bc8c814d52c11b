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

#include "psfm/ba/affine_camera_chart.h"
#include "psfm/core/types.h"

namespace psfm {

// The residual and its analytic Jacobians (2 x 12 in m, 2 x 4 in P,
// row-major; either may be null): the one implementation both cost functions
// below share. False when the point lies exactly on the camera's principal
// plane or anything is not finite: the residual does not exist there.
inline bool EvaluateProjectiveReprojection(const double* m, const double* P, double x, double y,
                                           double inverse_scale, double* residuals,
                                           double* jacobian_m, double* jacobian_P) {
  const double u = m[0] * P[0] + m[1] * P[1] + m[2] * P[2] + m[3] * P[3];
  const double v = m[4] * P[0] + m[5] * P[1] + m[6] * P[2] + m[7] * P[3];
  const double w = m[8] * P[0] + m[9] * P[1] + m[10] * P[2] + m[11] * P[3];
  if (w == 0.0) return false;
  const double inverse_w = 1.0 / w;
  const double px = u * inverse_w, py = v * inverse_w;
  residuals[0] = (px - x) * inverse_scale;
  residuals[1] = (py - y) * inverse_scale;
  if (!std::isfinite(residuals[0]) || !std::isfinite(residuals[1])) return false;
  // d(u/w) = (du − (u/w) dw) / w, and likewise for v; g folds 1/w and 1/s.
  const double g = inverse_w * inverse_scale;
  if (jacobian_m != nullptr) {
    double* J = jacobian_m;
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
  if (jacobian_P != nullptr) {
    double* J = jacobian_P;
    for (int k = 0; k < 4; ++k) {
      J[k] = g * (m[k] - px * m[8 + k]);
      J[4 + k] = g * (m[4 + k] - py * m[8 + k]);
    }
  }
  return true;
}

// Analytic Jacobians: what RunBundleAdjustment uses (no Jet arithmetic in the
// inner loop).
class ProjectiveReprojectionError final : public ceres::SizedCostFunction<2, 12, 4> {
 public:
  // (x, y): the observation in normalized coordinates; scale: the frame's s
  // (normalized = s · pixels + t), > 0.
  ProjectiveReprojectionError(double x, double y, double scale)
      : x_(x), y_(y), inverse_scale_(1.0 / scale) {}

  // Returns false (Ceres then rejects the step, or fails at the start) when the
  // residual does not exist (EvaluateProjectiveReprojection).
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return EvaluateProjectiveReprojection(parameters[0], parameters[1], x_, y_, inverse_scale_,
                                          residuals, jacobians ? jacobians[0] : nullptr,
                                          jacobians ? jacobians[1] : nullptr);
  }

  double x() const { return x_; }
  double y() const { return y_; }
  double scale() const { return 1.0 / inverse_scale_; }

 private:
  double x_, y_;
  double inverse_scale_;
};

// The same residual with the camera in an affine chart (affine_camera_chart.h):
// parameter blocks δ (K = chart.tangent_size) and P (4); the camera is
// chart.At(δ). The chart must outlive the cost function and stay unchanged.
template <int K>
class ChartedReprojectionError final : public ceres::SizedCostFunction<2, K, 4> {
 public:
  ChartedReprojectionError(double x, double y, double scale, const AffineCameraChart* chart)
      : x_(x), y_(y), inverse_scale_(1.0 / scale), chart_(chart) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    double m[12];
    chart_->template At<K>(parameters[0], m);
    double jacobian_m[24];
    const bool wants_camera = jacobians != nullptr && jacobians[0] != nullptr;
    if (!EvaluateProjectiveReprojection(m, parameters[1], x_, y_, inverse_scale_,
                                        residuals, wants_camera ? jacobian_m : nullptr,
                                        jacobians ? jacobians[1] : nullptr)) {
      return false;
    }
    if (wants_camera) chart_->template Restrict<K>(jacobian_m, jacobians[0]);
    return true;
  }

 private:
  double x_, y_;
  double inverse_scale_;
  const AffineCameraChart* chart_;
};

// The residual of a lens with radial distortion (core/lens.h): the projection
// distorted by the frame's (k1, k2) about its centre before it is compared with
// the observation, all in the frame's normalized coordinates. The similarity
// p_n = s (x − t) moves the centre to c_n = s (c − t) and the unit to s · unit,
// which leaves ρ and so k1, k2 as they are in pixels; the residual is again
// divided by s.
//
// Parameter blocks: the camera (K = 12: its entries; K = 7 or 11: the
// coordinates of an affine chart, which must then outlive the cost function),
// the point P (4) and k = (k1, k2) (2), one block per frame or one shared.
template <int K>
class DistortedReprojectionError final : public ceres::SizedCostFunction<2, K, 4, 2> {
 public:
  // (x, y): the observation in normalized coordinates; centre, unit: the
  // lens's in the same coordinates; chart: null for K = 12.
  DistortedReprojectionError(double x, double y, double scale, const Vec2& centre, double unit,
                             const AffineCameraChart* chart)
      : x_(x), y_(y), inverse_scale_(1.0 / scale), cx_(centre.x()), cy_(centre.y()),
        inverse_unit2_(1.0 / (unit * unit)), chart_(chart) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    double charted[12];
    const double* m = parameters[0];
    if constexpr (K != 12) {
      chart_->template At<K>(parameters[0], charted);
      m = charted;
    }
    const bool wants_camera = jacobians != nullptr && jacobians[0] != nullptr;
    const bool wants_point = jacobians != nullptr && jacobians[1] != nullptr;
    // The undistorted projection u and its Jacobians (no observation, unit scale).
    double u[2], du_dm[24], du_dP[8];
    if (!EvaluateProjectiveReprojection(m, parameters[1], 0.0, 0.0, 1.0, u,
                                        wants_camera ? du_dm : nullptr,
                                        wants_point ? du_dP : nullptr)) {
      return false;
    }
    const double k1 = parameters[2][0], k2 = parameters[2][1];
    const double dx = u[0] - cx_, dy = u[1] - cy_;
    const double rho2 = (dx * dx + dy * dy) * inverse_unit2_;
    const double factor = 1.0 + rho2 * (k1 + k2 * rho2);
    residuals[0] = (cx_ + dx * factor - x_) * inverse_scale_;
    residuals[1] = (cy_ + dy * factor - y_) * inverse_scale_;
    if (!std::isfinite(residuals[0]) || !std::isfinite(residuals[1])) return false;
    if (jacobians == nullptr) return true;
    // ∂x_d/∂u = f I + δ gᵀ with g = ∂f/∂u = 2 (k1 + 2 k2 ρ²) δ / unit², and
    // the 1/s of the residual folded in.
    const double slope = 2.0 * (k1 + 2.0 * k2 * rho2) * inverse_unit2_;
    const double a = inverse_scale_ * factor;
    const double J00 = a + inverse_scale_ * slope * dx * dx;
    const double J01 = inverse_scale_ * slope * dx * dy;
    const double J11 = a + inverse_scale_ * slope * dy * dy;
    auto chain = [&](const double* d, int columns, double* out) {
      for (int c = 0; c < columns; ++c) {
        const double d0 = d[c], d1 = d[columns + c];
        out[c] = J00 * d0 + J01 * d1;
        out[columns + c] = J01 * d0 + J11 * d1;
      }
    };
    if (wants_camera) {
      if constexpr (K == 12) {
        chain(du_dm, 12, jacobians[0]);
      } else {
        double dr_dm[24];
        chain(du_dm, 12, dr_dm);
        chart_->template Restrict<K>(dr_dm, jacobians[0]);
      }
    }
    if (wants_point) chain(du_dP, 4, jacobians[1]);
    if (jacobians[2] != nullptr) {
      jacobians[2][0] = inverse_scale_ * dx * rho2;
      jacobians[2][1] = inverse_scale_ * dx * rho2 * rho2;
      jacobians[2][2] = inverse_scale_ * dy * rho2;
      jacobians[2][3] = inverse_scale_ * dy * rho2 * rho2;
    }
    return true;
  }

 private:
  double x_, y_;
  double inverse_scale_;
  double cx_, cy_, inverse_unit2_;
  const AffineCameraChart* chart_;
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
