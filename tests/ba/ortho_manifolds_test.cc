#include "psfm/ba/ortho_manifolds.h"

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/linalg/svd.h"
#include "psfm/synthetic/scenes.h"
#include "support/manifold_matchers.h"
#include "support/test_support.h"

namespace psfm {
namespace {

using ceres::Vector;

// Away from the conical points every invariant holds to ~1e-12 (measured over
// many draws); 1e-10 leaves a margin without hiding a wrong Jacobian, which
// shows up at 1e-3 and above.
constexpr double kTolerance = 1e-10;
constexpr double kPi = 3.14159265358979323846;

double Gaussian() { return std::normal_distribution<double>()(testing::Rng()); }
double Uniform(double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(testing::Rng());
}
Vec3 RandomVec3(double scale) { return scale * Vec3(Gaussian(), Gaussian(), Gaussian()); }
Vector RandomTangent(int size, double scale) {
  Vector v(size);
  for (int i = 0; i < size; ++i) v(i) = scale * Gaussian();
  return v;
}

Mat3 Rotation(const Vec3& w) {
  const double t = w.norm();
  if (t == 0.0) return Mat3::Identity();
  return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}
Mat3 RandomRotation() { return Rotation(RandomVec3(1.0).normalized() * Uniform(0.0, kPi)); }

Vector Entries(const Mat34& M) {
  Vector v(12);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) v(4 * r + c) = M(r, c);
  return v;
}
Mat34 Camera(const Vector& v) {
  Mat34 M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v(4 * r + c);
  return M;
}

Vector TwoView(const Mat3& U, const Mat3& V, double sigma) {
  OrthoTwoViewParameters p;
  p.U = U;
  p.V = V;
  p.sigma = sigma;
  return Entries(OrthoTwoViewCamera(p));
}
Vector FurtherView(const Mat3& U, const Mat3& V, double sigma1, double sigma2, const Vec3& s) {
  OrthoViewParameters p;
  p.U = U;
  p.V = V;
  p.sigma1 = sigma1;
  p.sigma2 = sigma2;
  p.s = s;
  return Entries(OrthoViewCamera(p));
}

Vector PlusOf(const ceres::Manifold& m, const Vector& x, const Vector& delta) {
  Vector y(m.AmbientSize());
  EXPECT_TRUE(m.Plus(x.data(), delta.data(), y.data()));
  return y;
}

void ExpectInvariants(const ceres::Manifold& manifold, const Vector& x, const Vector& delta,
                      const Vector& y, double tolerance) {
  EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, tolerance);
}

// ‖b‖ = 1, bᵀA = 0, σ_max(A) = 1: the set of OrthoTwoViewManifold.
void ExpectOnTwoViewSet(const Vector& v, double tolerance) {
  const Mat34 M = Camera(v);
  const Vec3 s = M.leftCols<3>().jacobiSvd().singularValues();
  EXPECT_NEAR(M.col(3).norm(), 1.0, tolerance);
  EXPECT_LT((M.col(3).transpose() * M.leftCols<3>()).norm(), tolerance);
  EXPECT_NEAR(s(0), 1.0, tolerance);
  EXPECT_LT(s(2), tolerance);
}

Eigen::MatrixXd PlusJacobianOf(const ceres::Manifold& m, const Vector& x) {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(m.AmbientSize(),
                                                                           m.TangentSize());
  EXPECT_TRUE(m.PlusJacobian(x.data(), J.data()));
  return J;
}
Eigen::MatrixXd MinusJacobianOf(const ceres::Manifold& m, const Vector& x) {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(m.TangentSize(),
                                                                           m.AmbientSize());
  EXPECT_TRUE(m.MinusJacobian(x.data(), J.data()));
  return J;
}

// Central differences with a fixed small step, for the points where the step
// of the Ridders check in manifold_test_utils.h (1e-4 · 2⁵ at first) would
// already reach the conical point.
Eigen::MatrixXd CentralPlusJacobian(const ceres::Manifold& m, const Vector& x, double h) {
  Eigen::MatrixXd J(m.AmbientSize(), m.TangentSize());
  for (int k = 0; k < m.TangentSize(); ++k) {
    Vector d = Vector::Zero(m.TangentSize());
    d(k) = h;
    J.col(k) = (PlusOf(m, x, d) - PlusOf(m, x, -d)) / (2 * h);
  }
  return J;
}
Eigen::MatrixXd CentralMinusJacobian(const ceres::Manifold& m, const Vector& x, double h) {
  Eigen::MatrixXd J(m.TangentSize(), m.AmbientSize());
  for (int i = 0; i < m.AmbientSize(); ++i) {
    Vector yp = x, ym = x;
    yp(i) += h;
    ym(i) -= h;
    Vector dp(m.TangentSize()), dm(m.TangentSize());
    EXPECT_TRUE(m.Minus(yp.data(), x.data(), dp.data()));
    EXPECT_TRUE(m.Minus(ym.data(), x.data(), dm.data()));
    J.col(i) = (dp - dm) / (2 * h);
  }
  return J;
}

double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

int Rank(const Eigen::MatrixXd& J) {
  const Eigen::VectorXd s = ComputeSvd(J).singular_values;
  int rank = 0;
  for (int i = 0; i < s.size(); ++i) rank += s(i) > 1e-10 * s(0);
  return rank;
}

// Within `gap` of a conical point (σ = 1, σ1 = 1) the chart's condition
// number is about 1/gap and the higher derivatives of Minus grow faster, so
// the Ridders check of HasCorrectMinusJacobianAt (first step 3.2e-3, relative
// tolerance shared by all the matchers) stops being a test of the Jacobian.
// The same invariants, one by one: MinusPlus to an absolute ~1e-16/gap, the
// Jacobians against central differences with steps well below the gap.
void ExpectInvariantsNearConicalPoint(const ceres::Manifold& m, const Vector& x, double gap) {
  const Vector delta = RandomTangent(m.TangentSize(), gap / 100);
  EXPECT_THAT(m, XPlusZeroIsXAt(x, kTolerance));
  EXPECT_THAT(m, XMinusXIsZeroAt(x, kTolerance));
  EXPECT_THAT(m, MinusPlusIsIdentityAt(x, delta, 1e-13 / gap / delta.norm()));
  EXPECT_THAT(m, PlusMinusIsIdentityAt(x, PlusOf(m, x, delta), kTolerance));
  EXPECT_THAT(m, MinusPlusJacobianIsIdentityAt(x, kTolerance));
  EXPECT_THAT(m, HasCorrectRightMultiplyByPlusJacobianAt(x, kTolerance));
  EXPECT_LT(RelativeDifference(PlusJacobianOf(m, x), CentralPlusJacobian(m, x, 1e-6)), 1e-8);
  EXPECT_LT(RelativeDifference(MinusJacobianOf(m, x), CentralMinusJacobian(m, x, gap * 1e-4)),
            1e-6);
}

// ---- two views --------------------------------------------------------------

TEST(OrthoTwoViewManifold, InvariantsHoldAtIdentityLikePoints) {
  OrthoTwoViewManifold m;
  for (double sigma : {0.5, 0.2, 0.9}) {
    SCOPED_TRACE(sigma);
    const Vector x = TwoView(Mat3::Identity(), Mat3::Identity(), sigma);
    ExpectInvariants(m, x, RandomTangent(7, 1e-2), PlusOf(m, x, RandomTangent(7, 0.1)), kTolerance);
  }
}

TEST(OrthoTwoViewManifold, InvariantsHoldNearIdentity) {
  OrthoTwoViewManifold m;
  for (int trial = 0; trial < 5; ++trial) {
    const Vector x = TwoView(Rotation(RandomVec3(1e-3)), Rotation(RandomVec3(1e-3)), 0.5);
    ExpectInvariants(m, x, RandomTangent(7, 1e-3), PlusOf(m, x, RandomTangent(7, 1e-2)),
                     kTolerance);
  }
}

TEST(OrthoTwoViewManifold, InvariantsHoldAtRandomPoints) {
  OrthoTwoViewManifold m;
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(trial);
    const Vector x = TwoView(RandomRotation(), RandomRotation(), Uniform(0.05, 0.95));
    // y anywhere on the set: Minus inverts Plus globally, not just near x.
    const Vector y = TwoView(RandomRotation(), RandomRotation(), Uniform(0.05, 0.95));
    ExpectInvariants(m, x, RandomTangent(7, 1e-2), y, kTolerance);
  }
}

TEST(OrthoTwoViewManifold, InvariantsHoldWithSigmaNearZero) {
  // The additive tilt y1 keeps the chart regular down to σ = 0 (with the
  // paper's rotation of V about v1 the Jacobian column would be σ-small).
  OrthoTwoViewManifold m;
  for (double sigma : {1e-3, 1e-8, 0.0}) {
    SCOPED_TRACE(sigma);
    const Vector x = TwoView(RandomRotation(), RandomRotation(), sigma);
    ExpectInvariants(m, x, RandomTangent(7, 1e-2), PlusOf(m, x, RandomTangent(7, 0.1)), kTolerance);
  }
}

TEST(OrthoTwoViewManifold, InvariantsHoldWithSigmaNearOne) {
  // 1 − σ is the distance to the conical point σ = 1; steps stay well inside.
  OrthoTwoViewManifold m;
  const double gap = 0.1;
  const Vector x = TwoView(RandomRotation(), RandomRotation(), 1.0 - gap);
  ExpectInvariants(m, x, RandomTangent(7, gap / 10), PlusOf(m, x, RandomTangent(7, gap / 10)),
                   kTolerance);
}

TEST(OrthoTwoViewManifold, InvariantsHoldCloserToTheConicalPoint) {
  OrthoTwoViewManifold m;
  for (double gap : {1e-2, 1e-3, 1e-4}) {
    SCOPED_TRACE(gap);
    ExpectInvariantsNearConicalPoint(m, TwoView(RandomRotation(), RandomRotation(), 1.0 - gap),
                                     gap);
  }
}

TEST(OrthoTwoViewManifold, AtTheConicalPointIsFiniteWithRankSix) {
  // σ = 1: rotating U and V together about their third axes leaves P' fixed,
  // and σ_max is not differentiable there, so no chart of this set is regular.
  OrthoTwoViewManifold m;
  const Vector x = TwoView(RandomRotation(), RandomRotation(), 1.0);
  const Eigen::MatrixXd J = PlusJacobianOf(m, x);
  EXPECT_TRUE(J.allFinite());
  EXPECT_EQ(Rank(J), 6);
  EXPECT_TRUE(MinusJacobianOf(m, x).allFinite());
  const Vector delta = RandomTangent(7, 1e-3);
  const Vector y = PlusOf(m, x, delta);
  EXPECT_TRUE(y.allFinite());
  ExpectOnTwoViewSet(y, 1e-12);
  Vector back(7);
  ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
  EXPECT_TRUE(back.allFinite());
  EXPECT_LT((PlusOf(m, x, back) - y).norm(), 1e-12);
}

TEST(OrthoTwoViewManifold, PlusJacobianMatchesCentralDifferences) {
  OrthoTwoViewManifold m;
  for (int trial = 0; trial < 10; ++trial) {
    const Vector x = TwoView(RandomRotation(), RandomRotation(), Uniform(0.05, 0.95));
    EXPECT_LT(RelativeDifference(PlusJacobianOf(m, x), CentralPlusJacobian(m, x, 1e-6)), 1e-8);
  }
}

TEST(OrthoTwoViewManifold, PlusStaysOnTheSetWithSigmaInZeroOne) {
  OrthoTwoViewManifold m;
  for (int trial = 0; trial < 50; ++trial) {
    const Vector x = TwoView(RandomRotation(), RandomRotation(), Uniform(0.0, 1.0));
    const Vector y = PlusOf(m, x, RandomTangent(7, 1.0));
    ExpectOnTwoViewSet(y, 1e-12);
    OrthoTwoViewParameters p;
    ASSERT_TRUE(DecomposeOrthoTwoView(Camera(y), &p));
    EXPECT_GE(p.sigma, 0.0);
    EXPECT_LE(p.sigma, 1.0 + 1e-12);
  }
}

TEST(OrthoTwoViewManifold, SignRuleKeepsTheMatrix) {
  // σ + δσ < 0: the output is the chart's matrix itself; reading it back
  // gives σ > 0 with v2, v3 negated.
  OrthoTwoViewManifold m;
  const Vector x = TwoView(Mat3::Identity(), Mat3::Identity(), 0.1);
  Vector delta = Vector::Zero(7);
  delta(6) = -0.3;
  const Vector y = PlusOf(m, x, delta);
  EXPECT_LT((y - TwoView(Mat3::Identity(), Mat3::Identity(), -0.2)).norm(), 1e-15);
  OrthoTwoViewParameters p;
  ASSERT_TRUE(DecomposeOrthoTwoView(Camera(y), &p));
  EXPECT_NEAR(p.sigma, 0.2, 1e-15);
  EXPECT_LT((p.V - Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-15);
}

TEST(OrthoTwoViewManifold, SwapRuleKeepsTheFundamentalMatrix) {
  // σ + δσ = 1.2: A is divided by 1.2 and b kept, i.e. [A | 1.2 b] / 1.2: the
  // same fundamental matrix in a frame with the last coordinate scaled by 1.2.
  OrthoTwoViewManifold m;
  const Vector x = TwoView(Mat3::Identity(), Mat3::Identity(), 0.9);
  Vector delta = Vector::Zero(7);
  delta(6) = 0.3;
  const Mat34 chart = Camera(TwoView(Mat3::Identity(), Mat3::Identity(), 1.2));
  const Mat34 y = Camera(PlusOf(m, x, delta));
  ExpectOnTwoViewSet(Entries(y), 1e-15);
  Mat34 expected = chart;
  expected.col(3) *= 1.2;
  EXPECT_LT((y - expected / 1.2).norm(), 1e-15);
  const auto F = [](const Mat34& M) -> Mat3 {
    const Vec3 b = M.col(3);
    Mat3 bx;
    bx << 0, -b(2), b(1), b(2), 0, -b(0), -b(1), b(0), 0;
    return bx * M.leftCols<3>();
  };
  EXPECT_THAT(F(y), testing::EqualsUpToScale(F(chart), 1e-15));
  OrthoTwoViewParameters p;
  ASSERT_TRUE(DecomposeOrthoTwoView(y, &p));
  EXPECT_NEAR(p.sigma, 1.0 / 1.2, 1e-15);
}

TEST(OrthoTwoViewManifold, RejectsNonFiniteAndDegenerateInput) {
  OrthoTwoViewManifold m;
  const Vector x = TwoView(RandomRotation(), RandomRotation(), 0.5);
  Vector bad = x;
  bad(5) = std::numeric_limits<double>::quiet_NaN();
  Vector out(12), tangent(7);
  const Vector zero = Vector::Zero(7);
  EXPECT_FALSE(m.Plus(bad.data(), zero.data(), out.data()));
  EXPECT_FALSE(m.Minus(bad.data(), x.data(), tangent.data()));
  EXPECT_FALSE(m.Minus(x.data(), bad.data(), tangent.data()));
  const Vector null = Vector::Zero(12);
  EXPECT_FALSE(m.Plus(null.data(), zero.data(), out.data()));
}

TEST(DecomposeOrthoTwoView, InvertsTheCameraWithItsSignConventions) {
  for (int trial = 0; trial < 20; ++trial) {
    const double sigma = Uniform(0.0, 1.0);
    const Mat34 M = Camera(TwoView(RandomRotation(), RandomRotation(), sigma));
    OrthoTwoViewParameters p;
    ASSERT_TRUE(DecomposeOrthoTwoView(M, &p));
    EXPECT_NEAR(p.U.determinant(), 1.0, 1e-12);
    EXPECT_NEAR(p.V.determinant(), 1.0, 1e-12);
    EXPECT_LT((p.U.transpose() * p.U - Mat3::Identity()).norm(), 1e-12);
    EXPECT_LT((p.V.transpose() * p.V - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(p.sigma, sigma, 1e-12);
    EXPECT_LT((p.U.col(2) - M.col(3)).norm(), 1e-12);
    EXPECT_LT((OrthoTwoViewCamera(p) - M).norm(), 1e-12);
  }
}

// ---- further views --------------------------------------------------------------

TEST(OrthoViewManifold, InvariantsHoldAtIdentityLikePoints) {
  // U = V = I; H = I itself is a conical point (see AtTheRidge below).
  OrthoViewManifold m;
  for (const Vec3& sigmas : {Vec3(0.5, 0.3, 0), Vec3(0.8, -0.4, 0), Vec3(0.9, 0.0, 0)}) {
    SCOPED_TRACE(sigmas.transpose());
    const Vector x =
        FurtherView(Mat3::Identity(), Mat3::Identity(), sigmas(0), sigmas(1), Vec3::Zero());
    ExpectInvariants(m, x, RandomTangent(11, 1e-2), PlusOf(m, x, RandomTangent(11, 0.1)),
                     kTolerance);
  }
}

TEST(OrthoViewManifold, InvariantsHoldNearIdentity) {
  // H within 1e-2 of diag(1, 1 − g, 1 − 2g), i.e. about g away from the ridge
  // σ1 = 1 that H = I lies on.
  OrthoViewManifold m;
  const auto near_identity = [](double gap) {
    return FurtherView(Rotation(RandomVec3(1e-2)), Rotation(RandomVec3(1e-2)), 1.0 - gap,
                       1.0 - 2 * gap, RandomVec3(1e-2));
  };
  const Vector x = near_identity(0.1);
  ExpectInvariants(m, x, RandomTangent(11, 1e-2), PlusOf(m, x, RandomTangent(11, 1e-2)),
                   kTolerance);
  for (double gap : {1e-2, 1e-3}) {
    SCOPED_TRACE(gap);
    ExpectInvariantsNearConicalPoint(m, near_identity(gap), gap);
  }
}

TEST(OrthoViewManifold, InvariantsHoldAtRandomPoints) {
  OrthoViewManifold m;
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(trial);
    const double sigma1 = Uniform(0.1, 0.95);
    const Vector x = FurtherView(RandomRotation(), RandomRotation(), sigma1,
                                 Uniform(-1.0, 1.0) * sigma1, RandomVec3(1.0));
    const double other1 = Uniform(0.1, 0.95);
    const Vector y = FurtherView(RandomRotation(), RandomRotation(), other1,
                                 Uniform(-1.0, 1.0) * other1, RandomVec3(1.0));
    ExpectInvariants(m, x, RandomTangent(11, 1e-2), y, kTolerance);
  }
}

TEST(OrthoViewManifold, InvariantsHoldWithEqualOrVanishingSigmas) {
  // σ1 = σ2, σ1 = −σ2 (the paper's chart is singular at both), σ2 = 0 (H of
  // rank 2), and σ1 = σ2 small.
  OrthoViewManifold m;
  for (const Vec3& sigmas : {Vec3(0.6, 0.6, 0), Vec3(0.6, -0.6, 0), Vec3(0.6, 0.0, 0),
                             Vec3(0.05, 0.05, 0), Vec3(0.7, 1e-9, 0)}) {
    SCOPED_TRACE(sigmas.transpose());
    const Vector x =
        FurtherView(RandomRotation(), RandomRotation(), sigmas(0), sigmas(1), RandomVec3(1.0));
    ExpectInvariants(m, x, RandomTangent(11, 1e-3), PlusOf(m, x, RandomTangent(11, 0.1)),
                     kTolerance);
  }
}

TEST(OrthoViewManifold, InvariantsHoldWithSigma1NearOne) {
  OrthoViewManifold m;
  const double gap = 0.1;
  const Vector x = FurtherView(RandomRotation(), RandomRotation(), 1.0 - gap, 0.5, RandomVec3(1.0));
  ExpectInvariants(m, x, RandomTangent(11, gap / 10), PlusOf(m, x, RandomTangent(11, gap / 10)),
                   kTolerance);
}

TEST(OrthoViewManifold, InvariantsHoldCloserToTheRidge) {
  OrthoViewManifold m;
  for (double gap : {1e-2, 1e-3, 1e-4}) {
    SCOPED_TRACE(gap);
    ExpectInvariantsNearConicalPoint(
        m, FurtherView(RandomRotation(), RandomRotation(), 1.0 - gap, 0.5, RandomVec3(1.0)), gap);
    ExpectInvariantsNearConicalPoint(
        m, FurtherView(RandomRotation(), RandomRotation(), 1.0 - gap, 1.0 - gap, RandomVec3(1.0)),
        gap);
  }
}

TEST(OrthoViewManifold, AtTheRidgeIsFiniteAndRankDeficient) {
  // σ1 = 1: σ_max(H) = 1 has a conical point there, and the rotations of U
  // and V about their third axes cancel (rank 10); at H = I those about the
  // second axes cancel too (rank 9).
  OrthoViewManifold m;
  const std::vector<std::pair<Vector, int>> cases = {
      {FurtherView(RandomRotation(), RandomRotation(), 1.0, 0.3, RandomVec3(1.0)), 10},
      {FurtherView(Mat3::Identity(), Mat3::Identity(), 1.0, 1.0, Vec3::Zero()), 9}};
  for (const auto& [x, rank] : cases) {
    const Eigen::MatrixXd J = PlusJacobianOf(m, x);
    EXPECT_TRUE(J.allFinite());
    EXPECT_EQ(Rank(J), rank);
    EXPECT_TRUE(MinusJacobianOf(m, x).allFinite());
    const Vector y = PlusOf(m, x, RandomTangent(11, 1e-3));
    EXPECT_TRUE(y.allFinite());
    EXPECT_NEAR(Camera(y).leftCols<3>().jacobiSvd().singularValues()(0), 1.0, 1e-12);
    Vector back(11);
    ASSERT_TRUE(m.Minus(y.data(), x.data(), back.data()));
    EXPECT_LT((PlusOf(m, x, back) - y).norm(), 1e-12);
  }
}

TEST(OrthoViewManifold, PlusJacobianMatchesCentralDifferences) {
  OrthoViewManifold m;
  for (int trial = 0; trial < 10; ++trial) {
    const double sigma1 = Uniform(0.1, 0.95);
    const Vector x = FurtherView(RandomRotation(), RandomRotation(), sigma1,
                                 Uniform(-1.0, 1.0) * sigma1, RandomVec3(1.0));
    EXPECT_LT(RelativeDifference(PlusJacobianOf(m, x), CentralPlusJacobian(m, x, 1e-6)), 1e-8);
  }
}

TEST(OrthoViewManifold, PlusStaysOnTheSet) {
  OrthoViewManifold m;
  for (int trial = 0; trial < 50; ++trial) {
    const double sigma1 = Uniform(0.1, 1.0);
    const Vector x = FurtherView(RandomRotation(), RandomRotation(), sigma1,
                                 Uniform(-1.0, 1.0) * sigma1, RandomVec3(1.0));
    const Vector y = PlusOf(m, x, RandomTangent(11, 1.0));
    EXPECT_NEAR(Camera(y).leftCols<3>().jacobiSvd().singularValues()(0), 1.0, 1e-12);
    OrthoViewParameters p;
    ASSERT_TRUE(DecomposeOrthoView(Camera(y), &p));
    EXPECT_LE(p.sigma1, 1.0 + 1e-12);
    EXPECT_LE(std::abs(p.sigma2), p.sigma1 + 1e-12);
  }
}

TEST(OrthoViewManifold, RescalingAndReorderingKeepTheCamera) {
  OrthoViewManifold m;
  const Vec3 s(0.1, -0.2, 0.3);
  // σ1 + δ1 = 1.2: the chart's camera divided by 1.2.
  Vector x = FurtherView(Mat3::Identity(), Mat3::Identity(), 0.9, 0.5, s);
  Vector delta = Vector::Zero(11);
  delta(6) = 0.3;
  Vector y = PlusOf(m, x, delta);
  EXPECT_LT((y - FurtherView(Mat3::Identity(), Mat3::Identity(), 1.2, 0.5, s) / 1.2).norm(), 1e-15);
  OrthoViewParameters p;
  ASSERT_TRUE(DecomposeOrthoView(Camera(y), &p));
  EXPECT_NEAR(p.sigma1, 1.0 / 1.2, 1e-15);
  EXPECT_NEAR(p.sigma2, 0.5 / 1.2, 1e-15);
  // σ2 + δ2 > σ1: the same matrix, read back with the pairs exchanged.
  x = FurtherView(Mat3::Identity(), Mat3::Identity(), 0.6, 0.3, s);
  delta.setZero();
  delta(7) = 0.5;
  y = PlusOf(m, x, delta);
  EXPECT_LT((y - FurtherView(Mat3::Identity(), Mat3::Identity(), 0.6, 0.8, s)).norm(), 1e-15);
  ASSERT_TRUE(DecomposeOrthoView(Camera(y), &p));
  EXPECT_NEAR(p.sigma1, 0.8, 1e-15);
  EXPECT_NEAR(p.sigma2, 0.6, 1e-15);
  // σ2 + δ2 < 0: det H changes sign, σ2 follows it.
  x = FurtherView(Mat3::Identity(), Mat3::Identity(), 0.6, 0.1, s);
  delta.setZero();
  delta(7) = -0.3;
  y = PlusOf(m, x, delta);
  ASSERT_TRUE(DecomposeOrthoView(Camera(y), &p));
  EXPECT_NEAR(p.sigma2, -0.2, 1e-15);
  EXPECT_NEAR(p.U.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(p.V.determinant(), 1.0, 1e-12);
}

TEST(DecomposeOrthoView, InvertsTheCameraWithItsSignConventions) {
  for (int trial = 0; trial < 20; ++trial) {
    const double scale = Uniform(0.1, 10.0);
    const double sigma1 = Uniform(0.0, 1.0), sigma2 = Uniform(-1.0, 1.0) * sigma1;
    const Vec3 s = RandomVec3(1.0);
    const Mat34 M = Camera(FurtherView(RandomRotation(), RandomRotation(), sigma1, sigma2, s));
    OrthoViewParameters p;
    ASSERT_TRUE(DecomposeOrthoView(scale * M, &p));
    EXPECT_NEAR(p.U.determinant(), 1.0, 1e-12);
    EXPECT_NEAR(p.V.determinant(), 1.0, 1e-12);
    EXPECT_NEAR(p.sigma1, sigma1, 1e-12);
    EXPECT_NEAR(p.sigma2, sigma2, 1e-12);
    EXPECT_LT((OrthoViewCamera(p) - M).norm(), 1e-12);
  }
}

// ---- the gauge ------------------------------------------------------------------

struct Reconstruction {
  Cameras cameras;
  Points4 points;
};

// The Bartoli bench scene, moved to a random projective frame, with random
// camera and point scales of both signs.
Reconstruction RandomReconstruction(int num_views) {
  BartoliSceneOptions options;
  options.num_views = num_views;
  options.num_points = 30;
  options.noise_px = 0;
  const SyntheticScene scene = MakeBartoliScene(options, testing::TestSeed());
  Mat4 H = Mat4::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) H(r, c) += 0.3 * Gaussian();
  const Mat4 H_inv = H.inverse();
  Reconstruction rec;
  for (const Mat34& M : scene.cameras) {
    rec.cameras.push_back((Gaussian() < 0 ? -1.0 : 1.0) * Uniform(0.1, 10.0) * M * H);
  }
  rec.points.resize(4, scene.points.cols());
  for (Eigen::Index j = 0; j < scene.points.cols(); ++j) {
    const Vec4 P(scene.points(0, j), scene.points(1, j), scene.points(2, j), 1.0);
    rec.points.col(j) = (Gaussian() < 0 ? -1.0 : 1.0) * Uniform(0.1, 10.0) * H_inv * P;
  }
  return rec;
}

Vec3 Image(const Mat34& M, const Vec4& P) {
  const Vec3 x = M * P;
  return x / x(2);
}

TEST(BringToOrthoGauge, KeepsProjectionsAndDepthSigns) {
  for (const auto& [first, second] : std::vector<std::pair<int, int>>{{0, 1}, {2, 0}, {1, 3}}) {
    SCOPED_TRACE(std::to_string(first) + "," + std::to_string(second));
    const Reconstruction before = RandomReconstruction(4);
    Reconstruction after = before;
    std::string why;
    ASSERT_TRUE(BringToOrthoGauge(first, second, &after.cameras, &after.points, &why)) << why;
    for (size_t i = 0; i < before.cameras.size(); ++i) {
      for (Eigen::Index j = 0; j < before.points.cols(); ++j) {
        const Vec3 a = Image(before.cameras[i], before.points.col(j));
        const Vec3 b = Image(after.cameras[i], after.points.col(j));
        EXPECT_LT((a - b).norm(), 1e-9 * a.norm()) << i << " " << j;
        const double za = before.cameras[i].row(2).dot(before.points.col(j));
        const double zb = after.cameras[i].row(2).dot(after.points.col(j));
        EXPECT_EQ(za > 0, zb > 0) << i << " " << j;
      }
    }
    for (Eigen::Index j = 0; j < after.points.cols(); ++j) {
      EXPECT_NEAR(after.points.col(j).norm(), 1.0, 1e-12);
    }
  }
}

TEST(BringToOrthoGauge, GivesTheCanonicalFrameAndScales) {
  Reconstruction rec = RandomReconstruction(4);
  std::string why;
  ASSERT_TRUE(BringToOrthoGauge(1, 2, &rec.cameras, &rec.points, &why)) << why;
  Mat34 canonical = Mat34::Zero();
  canonical.leftCols<3>().setIdentity();
  EXPECT_EQ(rec.cameras[1], canonical);  // exactly
  const Vector second = Entries(rec.cameras[2]);
  ExpectOnTwoViewSet(second, 1e-12);
  OrthoTwoViewManifold two;
  EXPECT_LT((PlusOf(two, second, Vector::Zero(7)) - second).norm(), 1e-12);
  OrthoTwoViewParameters p;
  ASSERT_TRUE(DecomposeOrthoTwoView(rec.cameras[2], &p));
  EXPECT_GT(p.sigma, 0.0);
  EXPECT_LE(p.sigma, 1.0);
  OrthoViewManifold further;
  for (int i : {0, 3}) {
    const Vector x = Entries(rec.cameras[i]);
    EXPECT_NEAR(rec.cameras[i].leftCols<3>().jacobiSvd().singularValues()(0), 1.0, 1e-12);
    EXPECT_LT((PlusOf(further, x, Vector::Zero(11)) - x).norm(), 1e-12);
  }
}

TEST(BringToOrthoGauge, KeepsTracksWithoutAPoint) {
  Reconstruction rec = RandomReconstruction(3);
  rec.points.col(4).setConstant(std::numeric_limits<double>::quiet_NaN());
  std::string why;
  ASSERT_TRUE(BringToOrthoGauge(0, 1, &rec.cameras, &rec.points, &why)) << why;
  EXPECT_TRUE(rec.points.col(4).array().isNaN().all());
  EXPECT_TRUE(rec.points.col(5).allFinite());
}

TEST(BringToOrthoGauge, RefusesImpossibleInputAndLeavesItUntouched) {
  std::string why;
  {
    // Two cameras with the same centre: [K R | −K R C] for two rotations.
    Reconstruction rec = RandomReconstruction(3);
    const Vec4 C = (Vec4() << 0.3, -0.2, 4.0, 1.0).finished();
    Mat34 M0, M1;
    M0 << Mat3(RandomRotation()), Vec3::Zero();
    M1 << Mat3(RandomRotation()), Vec3::Zero();
    M0.col(3) = -M0.leftCols<3>() * C.head<3>();
    M1.col(3) = -M1.leftCols<3>() * C.head<3>();
    rec.cameras[0] = M0;
    rec.cameras[1] = M1;
    const Reconstruction copy = rec;
    EXPECT_FALSE(BringToOrthoGauge(0, 1, &rec.cameras, &rec.points, &why));
    EXPECT_THAT(why, ::testing::HasSubstr("same centre"));
    EXPECT_EQ(rec.cameras[2], copy.cameras[2]);
    EXPECT_EQ(rec.points, copy.points);
  }
  {
    Reconstruction rec = RandomReconstruction(3);
    rec.cameras[2](1, 1) = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(BringToOrthoGauge(0, 1, &rec.cameras, &rec.points, &why));
    EXPECT_THAT(why, ::testing::HasSubstr("camera 2 is not finite"));
  }
  {
    Reconstruction rec = RandomReconstruction(3);
    rec.points(2, 7) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(BringToOrthoGauge(0, 1, &rec.cameras, &rec.points, &why));
    EXPECT_THAT(why, ::testing::HasSubstr("point 7"));
  }
  {
    Reconstruction rec = RandomReconstruction(3);
    rec.cameras[0].row(2) = rec.cameras[0].row(0) + rec.cameras[0].row(1);
    EXPECT_FALSE(BringToOrthoGauge(0, 1, &rec.cameras, &rec.points, &why));
    EXPECT_THAT(why, ::testing::HasSubstr("rank < 3"));
  }
}

TEST(BringToOrthoGauge, ThrowsOnMisuse) {
  Reconstruction rec = RandomReconstruction(2);
  std::string why;
  EXPECT_THROW(BringToOrthoGauge(0, 0, &rec.cameras, &rec.points, &why), UsageError);
  EXPECT_THROW(BringToOrthoGauge(0, 2, &rec.cameras, &rec.points, &why), UsageError);
  EXPECT_THROW(BringToOrthoGauge(0, 1, nullptr, &rec.points, &why), UsageError);
}

// ---- in a ceres::Problem ------------------------------------------------------------

struct EntryResidual {
  explicit EntryResidual(const Vector& target) : target(target) {}
  template <typename T>
  bool operator()(const T* m, T* r) const {
    for (int i = 0; i < 12; ++i) r[i] = m[i] - target(i);
    return true;
  }
  Vector target;
};

ceres::Solver::Summary SolveQuietly(ceres::Problem* problem) {
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  return summary;
}

TEST(OrthoManifoldsInCeres, FitCamerasToTargetEntries) {
  const Vector target2 = TwoView(RandomRotation(), RandomRotation(), 0.4);
  const Vector target3 =
      FurtherView(RandomRotation(), RandomRotation(), 0.7, -0.2, RandomVec3(1.0));
  OrthoTwoViewManifold two_manifold;
  OrthoViewManifold further_manifold;
  Vector m2 = PlusOf(two_manifold, target2, RandomTangent(7, 0.3));
  Vector m3 = PlusOf(further_manifold, target3, RandomTangent(11, 0.3));
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<EntryResidual, 12, 12>(new EntryResidual(target2)), nullptr,
      m2.data());
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<EntryResidual, 12, 12>(new EntryResidual(target3)), nullptr,
      m3.data());
  problem.SetManifold(m2.data(), &two_manifold);
  problem.SetManifold(m3.data(), &further_manifold);
  const ceres::Solver::Summary summary = SolveQuietly(&problem);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  EXPECT_LT((m2 - target2).norm(), 1e-10) << summary.BriefReport();
  EXPECT_LT((m3 - target3).norm(), 1e-10) << summary.BriefReport();
}

struct ReprojectionResidual {
  ReprojectionResidual(double u, double v) : u(u), v(v) {}
  template <typename T>
  bool operator()(const T* m, const T* P, T* r) const {
    T x[3];
    for (int k = 0; k < 3; ++k) {
      x[k] = m[4 * k] * P[0] + m[4 * k + 1] * P[1] + m[4 * k + 2] * P[2] + m[4 * k + 3] * P[3];
    }
    r[0] = x[0] / x[2] - u;
    r[1] = x[1] / x[2] - v;
    return true;
  }
  double u, v;
};

TEST(OrthoManifoldsInCeres, SolvesAThreeViewBundleAdjustment) {
  // Noiseless three-view scene in the gauge; cameras 2 and 3 and the points
  // are perturbed, camera 1 = [I | 0] is held fixed. Image coordinates are
  // divided by the focal length so that the residuals are of order one.
  Reconstruction truth = RandomReconstruction(3);
  for (Mat34& M : truth.cameras) M.topRows<2>() /= 1000.0;
  std::string why;
  ASSERT_TRUE(BringToOrthoGauge(0, 1, &truth.cameras, &truth.points, &why)) << why;
  OrthoTwoViewManifold two_manifold;
  OrthoViewManifold further_manifold;
  ceres::SphereManifold<4> point_manifold;
  std::vector<Vector> cameras;
  for (const Mat34& M : truth.cameras) cameras.push_back(Entries(M));
  cameras[1] = PlusOf(two_manifold, cameras[1], RandomTangent(7, 1e-2));
  cameras[2] = PlusOf(further_manifold, cameras[2], RandomTangent(11, 1e-2));
  std::vector<Vec4> points;
  for (Eigen::Index j = 0; j < truth.points.cols(); ++j) {
    const Vec4 noise(1e-3 * Gaussian(), 1e-3 * Gaussian(), 1e-3 * Gaussian(), 1e-3 * Gaussian());
    points.push_back((truth.points.col(j) + noise).normalized());
  }
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (size_t i = 0; i < cameras.size(); ++i) {
    for (Eigen::Index j = 0; j < truth.points.cols(); ++j) {
      const Vec3 x = Image(truth.cameras[i], truth.points.col(j));
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 12, 4>(
                                   new ReprojectionResidual(x(0), x(1))),
                               nullptr, cameras[i].data(), points[j].data());
    }
  }
  problem.SetParameterBlockConstant(cameras[0].data());
  problem.SetManifold(cameras[1].data(), &two_manifold);
  problem.SetManifold(cameras[2].data(), &further_manifold);
  for (Vec4& P : points) problem.SetManifold(P.data(), &point_manifold);
  const ceres::Solver::Summary summary = SolveQuietly(&problem);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  EXPECT_GT(summary.initial_cost, 1e-8);
  EXPECT_LT(summary.final_cost, 1e-20) << summary.BriefReport();
  // The gauge is fixed: the cameras come back to the truth itself.
  EXPECT_LT((cameras[1] - Entries(truth.cameras[1])).norm(), 1e-8);
  EXPECT_LT((cameras[2] - Entries(truth.cameras[2])).norm(), 1e-8);
  ExpectOnTwoViewSet(cameras[1], 1e-12);
}

}  // namespace
}  // namespace psfm
