// The affine charts of ORTHO's cameras: they hold the entries the gauge moves,
// reach every nearby camera (up to scale) or two-view motion (up to the gauge
// that keeps [I | 0]) exactly once, also at Bartoli's degenerate σ, and the
// charted residual's Jacobian is right.
#include "psfm/ba/affine_camera_chart.h"

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include <ceres/numeric_diff_cost_function.h>
#include <Eigen/Dense>

#include "psfm/ba/ortho_manifolds.h"
#include "psfm/ba/reprojection_cost.h"
#include "support/test_support.h"

namespace psfm {
namespace {

double Gaussian() { return std::normal_distribution<double>()(testing::Rng()); }

Vec12 RandomVector(double scale) {
  Vec12 v;
  for (int i = 0; i < 12; ++i) v(i) = scale * Gaussian();
  return v;
}

Mat3 RandomRotation() {
  const Vec3 axis = Vec3(Gaussian(), Gaussian(), Gaussian()).normalized();
  return Eigen::AngleAxisd(3.0 * std::abs(Gaussian()), axis).toRotationMatrix();
}

using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
Vec12 Entries(const Mat34& M) {
  const RowMajor34 R = M;
  return Eigen::Map<const Vec12>(R.data());
}

// Bartoli's canonical second camera [u2 v1ᵀ − σ u1 v2ᵀ | u3].
Vec12 BartoliCamera(double sigma) {
  OrthoTwoViewParameters p;
  p.U = RandomRotation();
  p.V = RandomRotation();
  p.sigma = sigma;
  return Entries(OrthoTwoViewCamera(p));
}

std::vector<int> Held(const AffineCameraChart& chart) {
  std::vector<int> held;
  for (int i = 0, k = 0; i < 12; ++i) {
    if (k < chart.tangent_size && chart.free[k] == i) {
      ++k;
    } else {
      held.push_back(i);
    }
  }
  return held;
}

TEST(AffineCameraChart, FurtherViewHoldsItsLargestEntryAndReachesNearbyCameras) {
  for (int trial = 0; trial < 20; ++trial) {
    const Vec12 anchor = RandomVector(1.0);
    AffineCameraChart chart;
    ASSERT_TRUE(MakeViewChart(anchor, &chart));
    ASSERT_EQ(chart.tangent_size, 11);
    const std::vector<int> held = Held(chart);
    ASSERT_EQ(held.size(), 1u);
    Eigen::Index largest = 0;
    anchor.cwiseAbs().maxCoeff(&largest);
    EXPECT_EQ(held[0], largest);
    const double zero[11] = {};
    EXPECT_EQ(chart.At(zero), anchor);

    // A nearby camera, at any scale: scaled to the anchor's held entry, its
    // free entries are the coordinates that reach it.
    const Vec12 nearby = (anchor + RandomVector(0.2)) * (0.5 + std::abs(Gaussian()));
    const Vec12 on_plane = nearby * (anchor(largest) / nearby(largest));
    double delta[11];
    for (int k = 0; k < 11; ++k) delta[k] = on_plane(chart.free[k]) - anchor(chart.free[k]);
    double m[12];
    chart.At<11>(delta, m);
    EXPECT_LT((Eigen::Map<const Vec12>(m) - on_plane).norm(), 1e-14 * on_plane.norm());
    EXPECT_THAT(Eigen::Map<const Vec12>(m), testing::EqualsUpToScale(nearby, 1e-12));

    // Stretch: 1 at the anchor at any scale; large when the free entries
    // outgrow the held one; infinite when the held entry vanishes.
    EXPECT_DOUBLE_EQ(chart.Stretch(anchor), 1.0);
    EXPECT_DOUBLE_EQ(chart.Stretch(3.0 * anchor), 1.0);
    Vec12 turned = anchor;
    turned(chart.free[0]) += 10.0 * anchor.norm();
    EXPECT_GT(chart.Stretch(turned), 5.0);
    Vec12 lost = anchor;
    lost(largest) = 0.0;
    EXPECT_EQ(chart.Stretch(lost), std::numeric_limits<double>::infinity());
  }
  AffineCameraChart chart;
  EXPECT_FALSE(MakeViewChart(Vec12::Zero(), &chart));
  Vec12 nan = Vec12::Ones();
  nan(3) = std::nan("");
  EXPECT_FALSE(MakeViewChart(nan, &chart));
}

// With the first camera at [I | 0], the gauge moves the second one along
// λ [s A + b cᵀ | t b]. The five held entries must pin (λs, λt, λc): then
// every two-view motion near the anchor has exactly one representative on
// the chart, found by a 5 x 5 linear solve.
TEST(AffineCameraChart, TwoViewChartIsASliceOfTheGaugeAtEverySigma) {
  for (double sigma : {0.5, 1.0, 1.0 - 1e-9, 0.999, 1e-9, 0.0}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vec12 anchor = BartoliCamera(sigma);
      AffineCameraChart chart;
      ASSERT_TRUE(MakeTwoViewChart(anchor, &chart)) << sigma;
      ASSERT_EQ(chart.tangent_size, 7);
      const std::vector<int> held = Held(chart);
      ASSERT_EQ(held.size(), 5u);

      // Another motion near the anchor, put anywhere on its gauge orbit.
      const Vec12 motion = anchor + RandomVector(0.05);
      const Eigen::Map<const RowMajor34> M(motion.data());
      RowMajor34 moved;
      const Vec3 c(Gaussian(), Gaussian(), Gaussian());
      const double lambda = 0.5 + std::abs(Gaussian()), s = 0.5 + std::abs(Gaussian()),
                   t = 0.5 + std::abs(Gaussian());
      moved.leftCols<3>() = lambda * (s * M.leftCols<3>() + M.col(3) * c.transpose());
      moved.col(3) = lambda * t * M.col(3);

      // The orbit point whose held entries are the anchor's: entry i of
      // [α A + b γᵀ | β b] is linear in (α, β, γ).
      auto orbit_entry = [&](int i) {
        const int r = i / 4, col = i % 4;
        Eigen::Matrix<double, 1, 5> row = Eigen::Matrix<double, 1, 5>::Zero();
        if (col < 3) {
          row(0) = moved(r, col);
          row(2 + col) = moved(r, 3);
        } else {
          row(1) = moved(r, 3);
        }
        return row;
      };
      Eigen::Matrix<double, 5, 5> system;
      Eigen::Matrix<double, 5, 1> rhs;
      for (int j = 0; j < 5; ++j) {
        system.row(j) = orbit_entry(held[j]);
        rhs(j) = anchor(held[j]);
      }
      const Eigen::JacobiSVD<Eigen::Matrix<double, 5, 5>> svd(system);
      EXPECT_GT(svd.singularValues()(4), 1e-3 * svd.singularValues()(0))
          << "the held entries do not cut the orbit transversally at sigma " << sigma;
      const Eigen::Matrix<double, 5, 1> g = system.fullPivLu().solve(rhs);
      Vec12 representative;
      for (int i = 0; i < 12; ++i) representative(i) = orbit_entry(i) * g;
      double delta[7];
      for (int k = 0; k < 7; ++k) {
        delta[k] = representative(chart.free[k]) - anchor(chart.free[k]);
      }
      EXPECT_LT((chart.At(delta) - representative).norm(), 1e-12) << sigma;
      // The representative has the motion's fundamental matrix [b]x A.
      auto fundamental = [](const Vec12& m) {
        const Eigen::Map<const RowMajor34> P(m.data());
        Mat3 bx;
        bx << 0, -P(2, 3), P(1, 3), P(2, 3), 0, -P(0, 3), -P(1, 3), P(0, 3), 0;
        return Mat3(bx * P.leftCols<3>());
      };
      EXPECT_THAT(fundamental(representative), testing::EqualsUpToScale(fundamental(motion), 1e-9))
          << sigma;
    }
  }
  AffineCameraChart chart;
  Vec12 no_epipole = BartoliCamera(0.5);
  for (int r = 0; r < 3; ++r) no_epipole(4 * r + 3) = 0.0;
  EXPECT_FALSE(MakeTwoViewChart(no_epipole, &chart));
}

// The residual of a charted camera is the plain residual of chart.At(δ), and
// its Jacobian in δ matches central differences.
struct ChartedFunctor {
  ChartedFunctor(double x, double y, double scale, const AffineCameraChart* chart)
      : plain(x, y, scale), chart(chart) {}
  bool operator()(const double* delta, const double* P, double* residuals) const {
    const Vec12 m = chart->At(delta);
    const double* parameters[2] = {m.data(), P};
    return plain.Evaluate(parameters, residuals, nullptr);
  }
  ProjectiveReprojectionError plain;
  const AffineCameraChart* chart;
};

template <int K>
void ExpectChartedJacobians(const AffineCameraChart& chart) {
  const double x = 0.3 * Gaussian(), y = 0.3 * Gaussian(), scale = 0.01;
  ChartedReprojectionError<K> analytic(x, y, scale, &chart);
  ceres::NumericDiffCostFunction<ChartedFunctor, ceres::CENTRAL, 2, K, 4> numeric(
      new ChartedFunctor(x, y, scale, &chart));
  double delta[K];
  for (int k = 0; k < K; ++k) delta[k] = 0.05 * Gaussian();
  Vec4 P(Gaussian(), Gaussian(), Gaussian(), Gaussian());
  P.normalize();
  const Vec12 m = chart.At(delta);
  if (std::abs(m.segment<4>(8).dot(P)) < 0.1) P = -P + 0.5 * m.segment<4>(8).normalized();
  const double* parameters[2] = {delta, P.data()};
  Eigen::Matrix<double, 2, K, Eigen::RowMajor> Ja, Jn;
  Eigen::Matrix<double, 2, 4, Eigen::RowMajor> Pa, Pn;
  Vec2 ra, rn;
  double* ja[2] = {Ja.data(), Pa.data()};
  double* jn[2] = {Jn.data(), Pn.data()};
  ASSERT_TRUE(analytic.Evaluate(parameters, ra.data(), ja));
  ASSERT_TRUE(numeric.Evaluate(parameters, rn.data(), jn));
  EXPECT_EQ(ra, rn);
  EXPECT_LT((Ja - Jn).norm(), 1e-6 * Ja.norm());
  EXPECT_LT((Pa - Pn).norm(), 1e-6 * Pa.norm());
}

TEST(AffineCameraChart, ChartedResidualJacobiansMatchCentralDifferences) {
  for (int trial = 0; trial < 20; ++trial) {
    AffineCameraChart view, two_view;
    ASSERT_TRUE(MakeViewChart(RandomVector(1.0), &view));
    ASSERT_TRUE(MakeTwoViewChart(BartoliCamera(0.7), &two_view));
    ExpectChartedJacobians<11>(view);
    ExpectChartedJacobians<7>(two_view);
  }
}

}  // namespace
}  // namespace psfm
