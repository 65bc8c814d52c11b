// The analytic Jacobians of ProjectiveReprojectionError against central
// differences and against automatic differentiation of the templated twin, at
// random configurations and near the principal plane (small, non-zero depth),
// and the residual against psfm's pixel reprojection error.
#include "psfm/ba/reprojection_cost.h"

#include <cmath>
#include <memory>
#include <random>

#include <ceres/autodiff_cost_function.h>
#include <ceres/numeric_diff_cost_function.h>

#include "psfm/eval/reprojection.h"
#include "psfm/geometry/normalization.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using JacobianM = Eigen::Matrix<double, 2, 12, Eigen::RowMajor>;
using JacobianP = Eigen::Matrix<double, 2, 4, Eigen::RowMajor>;

struct Evaluation {
  bool ok = false;
  Vec2 r;
  JacobianM J_r_m;
  JacobianP J_r_P;
};

Evaluation Evaluate(const ceres::CostFunction& cost, const Vec12& m, const Vec4& P) {
  Evaluation e;
  const double* parameters[2] = {m.data(), P.data()};
  double* jacobians[2] = {e.J_r_m.data(), e.J_r_P.data()};
  e.ok = cost.Evaluate(parameters, e.r.data(), jacobians);
  return e;
}

double Gaussian() {
  static std::normal_distribution<double> n(0.0, 1.0);
  return n(testing::Rng());
}

Vec12 RandomCamera() {
  Vec12 m;
  for (int k = 0; k < 12; ++k) m(k) = Gaussian();
  return m.normalized();
}

Vec4 RandomPoint() {
  Vec4 P;
  for (int k = 0; k < 4; ++k) P(k) = Gaussian();
  return P.normalized();
}

// P moved so that its depth m3·P is depth · |m3| (P stays of unit norm up to
// the correction).
Vec4 PointAtDepth(const Vec12& m, const Vec4& P, double depth) {
  const Vec4 m3 = m.segment<4>(8);
  Vec4 Q = P - (m3.dot(P) / m3.squaredNorm()) * m3;  // on the principal plane
  Q.normalize();
  return Q + depth * m3 / m3.norm();
}

double RelativeDifference(const MatX& a, const MatX& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(a.cwiseAbs().maxCoeff(), 1e-300);
}

struct Twins {
  std::unique_ptr<ceres::CostFunction> analytic, autodiff, numeric;
};

Twins MakeTwins(double x, double y, double scale) {
  Twins t;
  t.analytic = std::make_unique<ProjectiveReprojectionError>(x, y, scale);
  t.autodiff = std::make_unique<ceres::AutoDiffCostFunction<ProjectiveReprojectionFunctor, 2, 12, 4>>(
      new ProjectiveReprojectionFunctor(x, y, scale));
  t.numeric = std::make_unique<
      ceres::NumericDiffCostFunction<ProjectiveReprojectionFunctor, ceres::CENTRAL, 2, 12, 4>>(
      new ProjectiveReprojectionFunctor(x, y, scale));
  return t;
}

TEST(ProjectiveReprojectionError, JacobiansMatchAtRandomConfigurations) {
  for (int trial = 0; trial < 200; ++trial) {
    const Vec12 m = RandomCamera();
    Vec4 P = RandomPoint();
    // Keep the depth away from 0 here; the next test goes near it.
    if (std::abs(m.segment<4>(8).dot(P)) < 0.1 * m.segment<4>(8).norm()) {
      P = PointAtDepth(m, P, 0.3);
    }
    const double scale = std::exp(Gaussian() - 5.0);  // ~1/150: a few hundred pixels
    const double x = Gaussian(), y = Gaussian();
    const Twins t = MakeTwins(x, y, scale);
    const Evaluation a = Evaluate(*t.analytic, m, P);
    const Evaluation d = Evaluate(*t.autodiff, m, P);
    const Evaluation n = Evaluate(*t.numeric, m, P);
    ASSERT_TRUE(a.ok && d.ok && n.ok);
    EXPECT_LE(RelativeDifference(a.r, d.r), 1e-14);
    EXPECT_LE(RelativeDifference(a.J_r_m, d.J_r_m), 1e-13) << "trial " << trial;
    EXPECT_LE(RelativeDifference(a.J_r_P, d.J_r_P), 1e-13) << "trial " << trial;
    EXPECT_LE(RelativeDifference(a.J_r_m, n.J_r_m), 1e-7) << "trial " << trial;
    EXPECT_LE(RelativeDifference(a.J_r_P, n.J_r_P), 1e-7) << "trial " << trial;
  }
}

TEST(ProjectiveReprojectionError, JacobiansMatchNearThePrincipalPlane) {
  for (int trial = 0; trial < 100; ++trial) {
    const Vec12 m = RandomCamera();
    const Twins t = MakeTwins(0.3, -0.2, 0.01);
    for (double depth : {1e-2, 1e-3, -1e-3}) {
      const Vec4 P = PointAtDepth(m, RandomPoint(), depth);
      const Evaluation a = Evaluate(*t.analytic, m, P);
      const Evaluation n = Evaluate(*t.numeric, m, P);
      ASSERT_TRUE(a.ok && n.ok);
      // Central differences err by O((h / depth)²) relative, h ~ 1e-6.
      const double tolerance = 1e-7 * (1e-2 / std::abs(depth)) * (1e-2 / std::abs(depth));
      EXPECT_LE(RelativeDifference(a.J_r_m, n.J_r_m), tolerance) << "depth " << depth;
      EXPECT_LE(RelativeDifference(a.J_r_P, n.J_r_P), tolerance) << "depth " << depth;
    }
    // Automatic differentiation is exact: it follows much closer.
    for (double depth : {1e-4, 1e-6, -1e-8}) {
      const Vec4 P = PointAtDepth(m, RandomPoint(), depth);
      const Evaluation a = Evaluate(*t.analytic, m, P);
      const Evaluation d = Evaluate(*t.autodiff, m, P);
      ASSERT_TRUE(a.ok && d.ok);
      EXPECT_LE(RelativeDifference(a.r, d.r), 1e-12) << "depth " << depth;
      EXPECT_LE(RelativeDifference(a.J_r_m, d.J_r_m), 1e-12) << "depth " << depth;
      EXPECT_LE(RelativeDifference(a.J_r_P, d.J_r_P), 1e-12) << "depth " << depth;
    }
  }
}

TEST(ProjectiveReprojectionError, FailsOnThePrincipalPlaneAndForNonFiniteInput) {
  // A depth that is exactly zero in floating point: m3 = e1, P(0) = 0.
  Vec12 m = RandomCamera();
  m.segment<4>(8) << 1.0, 0.0, 0.0, 0.0;
  Vec4 P = RandomPoint();
  P(0) = 0.0;
  const ProjectiveReprojectionError cost(0.1, 0.2, 0.5);
  EXPECT_FALSE(Evaluate(cost, m, P).ok);
  Vec4 P_nan = RandomPoint();
  P_nan(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(Evaluate(cost, m, P_nan).ok);
}

// The residual is the pixel reprojection error of psfm's own evaluation, with
// the camera and observation taken to the frame's Hartley coordinates.
TEST(ProjectiveReprojectionError, ResidualIsThePixelReprojectionError) {
  std::vector<Observation> obs;
  std::uniform_real_distribution<double> pixel(0.0, 800.0);
  for (TrackIndex t = 0; t < 20; ++t) obs.push_back({pixel(testing::Rng()), pixel(testing::Rng()), 0, t});
  const Tracks tracks(1, 20, obs);
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  const double scale = normalization.transform(0)(0, 0);
  ASSERT_NE(scale, 1.0);
  Mat34 M_px;
  M_px << 800, 0, 400, 10, 0, 800, 300, -20, 0, 0, 1, 5;
  const Mat34 M_n = normalization.NormalizeCamera(0, M_px);
  Vec12 m;
  for (int r = 0; r < 3; ++r) m.segment<4>(4 * r) = M_n.row(r).transpose();
  for (const Observation& o : tracks.observations()) {
    const Vec4 P(Gaussian(), Gaussian(), Gaussian(), 1.0);
    const Vec2 p_n = normalization.NormalizePoint(0, Vec2(o.x, o.y));
    const ProjectiveReprojectionError cost(p_n.x(), p_n.y(), scale);
    const Evaluation e = Evaluate(cost, m, P);
    ASSERT_TRUE(e.ok);
    const Vec2 expected = ReprojectionResidual(o, M_px, P);
    EXPECT_NEAR((e.r - expected).norm(), 0.0, 1e-9 * expected.norm());
  }
}

}  // namespace
}  // namespace psfm
