#include "psfm/ba/smooth_two_view_manifold.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "psfm/ba/ortho_manifolds.h"
#include "support/manifold_matchers.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ceres::Vector;

// The set is smooth everywhere, so one tolerance serves every point; a wrong
// Jacobian shows up at 1e-3 and above.
constexpr double kTolerance = 1e-10;
constexpr double kPi = 3.14159265358979323846;

double Gaussian() { return std::normal_distribution<double>()(testing::Rng()); }
double Uniform(double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(testing::Rng());
}
Vector RandomTangent(double scale) {
  Vector v(7);
  for (int i = 0; i < 7; ++i) v(i) = scale * Gaussian();
  return v;
}
Mat3 RandomRotation() {
  const Vec3 axis = Vec3(Gaussian(), Gaussian(), Gaussian()).normalized();
  return Eigen::AngleAxisd(Uniform(0.0, kPi), axis).toRotationMatrix();
}

using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
Vector Entries(const Mat34& M) {
  const RowMajor34 R = M;
  return Eigen::Map<const Vector>(R.data(), 12);
}
Mat34 Camera(const Vector& v) { return Eigen::Map<const RowMajor34>(v.data()); }

// Bartoli's camera [u2 v1ᵀ − σ u1 v2ᵀ | u3]: on the set with ρ = √(1 + σ²).
Vector BartoliCamera(const Mat3& U, const Mat3& V, double sigma) {
  OrthoTwoViewParameters p;
  p.U = U;
  p.V = V;
  p.sigma = sigma;
  return Entries(OrthoTwoViewCamera(p));
}

Vector PlusOf(const SmoothTwoViewManifold& m, const Vector& x, const Vector& delta) {
  Vector y(12);
  EXPECT_TRUE(m.Plus(x.data(), delta.data(), y.data()));
  return y;
}

void ExpectInvariants(const Vector& x, double step) {
  SmoothTwoViewManifold m;
  const Vector delta = RandomTangent(step);
  const Vector y = PlusOf(m, x, RandomTangent(step));
  EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, x, delta, y, kTolerance);
}

TEST(SmoothTwoViewManifold, InvariantsHoldAtRandomPoints) {
  for (int trial = 0; trial < 20; ++trial) {
    ExpectInvariants(BartoliCamera(RandomRotation(), RandomRotation(), Uniform(0.05, 0.95)), 0.1);
  }
}

// Where OrthoTwoViewManifold has its conical point (σ = 1) and where its tilt
// coordinate takes over (σ → 0), this chart is as regular as anywhere else.
TEST(SmoothTwoViewManifold, InvariantsHoldWhereThePaperChartIsSingular) {
  for (double sigma : {1.0, 1.0 - 1e-9, 0.999, 1e-9, 0.0}) {
    for (int trial = 0; trial < 5; ++trial) {
      ExpectInvariants(BartoliCamera(RandomRotation(), RandomRotation(), sigma), 0.1);
    }
  }
  ExpectInvariants(BartoliCamera(Mat3::Identity(), Mat3::Identity(), 1.0), 0.1);
}

// Small steps: Plus rounds to ~1e-16 absolute, so MinusPlus is checked to
// ~1e-16 / ‖δ‖ relative, within kTolerance down to steps of about 1e-5.
TEST(SmoothTwoViewManifold, InvariantsHoldNearTheBasePoint) {
  for (int trial = 0; trial < 5; ++trial) {
    ExpectInvariants(BartoliCamera(RandomRotation(), RandomRotation(), Uniform(0.5, 1.0)), 1e-4);
  }
}

TEST(SmoothTwoViewManifold, PlusJacobianHasFullRankAtTheConicalPoint) {
  SmoothTwoViewManifold m;
  const Vector x = BartoliCamera(RandomRotation(), RandomRotation(), 1.0);
  Eigen::Matrix<double, 12, 7, Eigen::RowMajor> J;
  ASSERT_TRUE(m.PlusJacobian(x.data(), J.data()));
  // Orthonormal columns: no direction of the set is reached at a lower rate.
  EXPECT_LT((J.transpose() * J - Eigen::Matrix<double, 7, 7>::Identity()).norm(), 1e-12);
}

// Plus stays on the set: ‖b‖ = 1, bᵀA = 0 and ‖A‖_F kept, for any step, and
// DecomposeOrthoTwoView reads a σ in [0, 1] from the result.
TEST(SmoothTwoViewManifold, PlusStaysOnTheSet) {
  SmoothTwoViewManifold m;
  for (int trial = 0; trial < 50; ++trial) {
    const double sigma = Uniform(0.0, 1.0);
    const Vector x = BartoliCamera(RandomRotation(), RandomRotation(), sigma);
    const Mat34 M = Camera(PlusOf(m, x, RandomTangent(Uniform(0.0, 2.0))));
    EXPECT_NEAR(M.col(3).norm(), 1.0, 1e-14);
    EXPECT_LT((M.col(3).transpose() * M.leftCols<3>()).norm(), 1e-14);
    EXPECT_NEAR(M.leftCols<3>().norm(), std::sqrt(1.0 + sigma * sigma), 1e-13);
    OrthoTwoViewParameters p;
    ASSERT_TRUE(DecomposeOrthoTwoView(M, &p));
    EXPECT_GE(p.sigma, 0.0);
    EXPECT_LE(p.sigma, 1.0 + 1e-14);
  }
}

// The set holds Bartoli's cameras up to the gauge [A | b] ~ [A / σ_max(A) | b]:
// both read as the same orthonormal representation.
TEST(SmoothTwoViewManifold, HoldsBartolisCamerasUpToTheirNormalization) {
  SmoothTwoViewManifold m;
  const Vector x = BartoliCamera(RandomRotation(), RandomRotation(), 0.6);
  const Mat34 M = Camera(PlusOf(m, x, RandomTangent(0.3)));
  Mat34 bartoli = M;
  bartoli.leftCols<3>() /= M.leftCols<3>().jacobiSvd().singularValues()(0);
  OrthoTwoViewParameters a, b;
  ASSERT_TRUE(DecomposeOrthoTwoView(M, &a));
  ASSERT_TRUE(DecomposeOrthoTwoView(bartoli, &b));
  EXPECT_NEAR(a.sigma, b.sigma, 1e-14);
  EXPECT_LT((OrthoTwoViewCamera(a) - bartoli).norm(), 1e-12);
}

TEST(SmoothTwoViewManifold, RejectsDegenerateAndNonFiniteInput) {
  SmoothTwoViewManifold m;
  const Vector delta = RandomTangent(0.1);
  Vector y(12), d(7);
  Eigen::Matrix<double, 12, 7, Eigen::RowMajor> J;
  Vector no_epipole = BartoliCamera(Mat3::Identity(), Mat3::Identity(), 0.5);
  for (int r = 0; r < 3; ++r) no_epipole(4 * r + 3) = 0.0;
  Vector no_matrix = Vector::Zero(12);
  no_matrix(3) = 1.0;
  Vector nan = BartoliCamera(Mat3::Identity(), Mat3::Identity(), 0.5);
  nan(5) = std::nan("");
  for (const Vector& x : {no_epipole, no_matrix, nan}) {
    EXPECT_FALSE(m.Plus(x.data(), delta.data(), y.data()));
    EXPECT_FALSE(m.PlusJacobian(x.data(), J.data()));
    EXPECT_FALSE(m.Minus(x.data(), x.data(), d.data()));
  }
}

}  // namespace
}  // namespace psfm
