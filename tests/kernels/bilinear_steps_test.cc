// Table IV's steps (kernels/bilinear_steps.h) against their definitions: the
// camera step's 12 × 12 and the point step's 4 × 4 normal matrices are the
// quadratic forms of the algebraic error Σ w |p × M P|², built densely here;
// the back ends agree with each other; single precision works.
#include "psfm/kernels/bilinear_steps.h"

#include <gtest/gtest.h>

#include <vector>

#include "support/dense_reference.h"
#include "support/test_support.h"

namespace psfm::kernels {
namespace {

// One frame seen by n points: camera M, points P_j, observations p_j ≈ M P_j
// (homogeneous, noisy) with weights w_j, laid out as the back ends read them.
struct Frame {
  Eigen::Matrix<double, 3, 4> M;
  std::vector<double> points;       // 4 per point
  std::vector<std::int32_t> track;  // 0..n-1
  std::vector<double> pw;           // (p0, p1, p2, w) per observation
  std::vector<double> pp;           // w (p pᵀ) upper triangle, 6 per observation
};

Frame RandomFrame(int n) {
  std::normal_distribution<double> g;
  auto& rng = psfm::testing::Rng();
  Frame f;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) f.M(r, c) = g(rng);
  }
  for (int j = 0; j < n; ++j) {
    const Vec4 P(g(rng), g(rng), g(rng), 1.0 + 0.1 * g(rng));
    const Vec3 p = f.M * P + 0.01 * Vec3(g(rng), g(rng), g(rng));
    const double w = 0.5 + std::abs(g(rng));
    for (int a = 0; a < 4; ++a) f.points.push_back(P(a));
    f.track.push_back(j);
    f.pw.insert(f.pw.end(), {p(0), p(1), p(2), w});
    f.pp.insert(f.pp.end(), {w * p(0) * p(0), w * p(0) * p(1), w * p(0) * p(2), w * p(1) * p(1),
                             w * p(1) * p(2), w * p(2) * p(2)});
  }
  return f;
}

Eigen::Matrix<double, 12, 1> RowMajor(const Eigen::Matrix<double, 3, 4>& M) {
  Eigen::Matrix<double, 12, 1> m;
  for (int r = 0; r < 3; ++r) m.segment<4>(4 * r) = M.row(r).transpose();
  return m;
}

// E(m) = Σ w |[p]× M P|² = mᵀ A m with A = Σ w (C_jᵀ C_j), C_j = [p]× (I₃ ⊗ Pᵀ).
Eigen::Matrix<double, 12, 12> DenseCameraMatrix(const Frame& f) {
  Eigen::Matrix<double, 12, 12> A = Eigen::Matrix<double, 12, 12>::Zero();
  for (std::size_t j = 0; j < f.track.size(); ++j) {
    const Vec4 P = Eigen::Map<const Vec4>(&f.points[4 * j]);
    const Vec3 p(f.pw[4 * j], f.pw[4 * j + 1], f.pw[4 * j + 2]);
    Mat3 cross;
    cross << 0, -p(2), p(1), p(2), 0, -p(0), -p(1), p(0), 0;
    Eigen::Matrix<double, 3, 12> K = Eigen::Matrix<double, 3, 12>::Zero();
    for (int r = 0; r < 3; ++r) K.block<1, 4>(r, 4 * r) = P.transpose();
    const Eigen::Matrix<double, 3, 12> C = cross * K;
    A += f.pw[4 * j + 3] * C.transpose() * C;
  }
  return A;
}

TEST(BilinearSteps, TheCameraMatrixIsTheQuadraticFormOfTheError) {
  const Frame f = RandomFrame(40);
  alignas(64) double T[72];
  PortableBackend<double>::CameraNormalProducts(f.pp.data(), f.track.data(), f.points.data(), 40, T);
  const Eigen::Matrix<double, 12, 12> A = CameraNormalMatrix(T);
  const Eigen::Matrix<double, 12, 12> dense = DenseCameraMatrix(f);
  EXPECT_LT((A - dense).norm(), 1e-12 * dense.norm());
  // The cost kernel agrees: E = mᵀ A m.
  double energy_sum = 0, reprojection = 0;
  const Eigen::Matrix<double, 12, 1> m = RowMajor(f.M);
  const double E = PortableBackend<double>::FrameCost(f.track.data(), f.pw.data(), m.data(),
                                                       f.points.data(), 40, nullptr, nullptr,
                                                       &energy_sum, &reprojection);
  EXPECT_NEAR(E, m.dot(dense * m), 1e-12 * std::max(1.0, E));
}

TEST(BilinearSteps, TheCameraStepIsTheSmallestEigenvector) {
  const Frame f = RandomFrame(40);
  const SmallestEigenpair<12> e =
      CameraStep<PortableBackend<double>>(f.pp.data(), f.track.data(), f.points.data(), 40, nullptr);
  const psfm::testing::DenseEigen reference = psfm::testing::ReferenceSymmetricEigen(DenseCameraMatrix(f));
  EXPECT_NEAR(e.value, reference.values(0), 1e-10 * reference.values(11));
  EXPECT_NEAR(std::abs(e.vector.dot(reference.vectors.col(0))), 1.0, 1e-8);
  // The true camera up to scale: the noise is small.
  const Eigen::Matrix<double, 12, 1> truth = RowMajor(f.M).normalized();
  EXPECT_GT(std::abs(e.vector.dot(truth)), 0.999);
}

// The point step: D = Σ w (MᵀM − r rᵀ), r = Mᵀ p, is the quadratic form of
// Σ w |p × M P|² in P when |p| = 1 (p normalized, as the bilinear problem keeps it).
TEST(BilinearSteps, ThePointMatrixIsTheQuadraticFormOfTheError) {
  std::normal_distribution<double> g;
  auto& rng = psfm::testing::Rng();
  const int views = 6;
  std::vector<double> cameras, G12, pw;
  std::vector<std::int32_t> frame;
  const Vec4 P(g(rng), g(rng), g(rng), 1.0);
  Mat4 dense = Mat4::Zero();
  for (int i = 0; i < views; ++i) {
    Eigen::Matrix<double, 3, 4> M;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) M(r, c) = g(rng);
    }
    const Eigen::Matrix<double, 12, 1> m = RowMajor(M);
    cameras.insert(cameras.end(), m.data(), m.data() + 12);
    const Mat4 G = M.transpose() * M;
    G12.insert(G12.end(), {G(0, 0), G(0, 1), G(0, 2), G(0, 3), G(1, 1), G(1, 2), G(1, 3), G(2, 2),
                           G(2, 3), G(3, 3), 0.0, 0.0});
    const Vec3 p = (M * P + 0.01 * Vec3(g(rng), g(rng), g(rng))).normalized();
    const double w = 0.5 + std::abs(g(rng));
    pw.insert(pw.end(), {p(0), p(1), p(2), w});
    frame.push_back(i);
    Mat3 cross;
    cross << 0, -p(2), p(1), p(2), 0, -p(0), -p(1), p(0), 0;
    dense += w * (cross * M).transpose() * (cross * M);
  }
  double D10[10];
  PortableBackend<double>::PointNormalProducts(frame.data(), pw.data(), cameras.data(), G12.data(),
                                               views, D10);
  EXPECT_LT((PointNormalMatrix(D10) - dense).norm(), 1e-12 * dense.norm());
  const SmallestEigenpair<4> e = PointStep<PortableBackend<double>>(
      frame.data(), pw.data(), cameras.data(), G12.data(), views, nullptr);
  EXPECT_GT(std::abs(e.vector.dot(P.normalized())), 0.999);
}

TEST(BilinearSteps, TheBackEndsAgree) {
  if (!Avx2Backend::Available()) GTEST_SKIP() << "no AVX2 + FMA here";
  const Frame f = RandomFrame(37);  // not a multiple of the vector width
  alignas(64) double a[72], b[72];
  PortableBackend<double>::CameraNormalProducts(f.pp.data(), f.track.data(), f.points.data(), 37, a);
  Avx2Backend::CameraNormalProducts(f.pp.data(), f.track.data(), f.points.data(), 37, b);
  for (int c = 0; c < 6; ++c) {
    for (int k = 0; k < 10; ++k) EXPECT_NEAR(a[12 * c + k], b[12 * c + k], 1e-12 * (1 + std::abs(a[12 * c + k])));
  }
  const Eigen::Matrix<double, 12, 1> m = RowMajor(f.M);
  std::vector<std::int32_t> position(37);
  for (int k = 0; k < 37; ++k) position[k] = k;
  std::vector<double> ea(37), eb(37);
  double sa = 0, sb = 0, ra = 0, rb = 0;
  const double Ea = PortableBackend<double>::FrameCost(f.track.data(), f.pw.data(), m.data(),
                                                        f.points.data(), 37, position.data(),
                                                        ea.data(), &sa, &ra);
  const double Eb = Avx2Backend::FrameCost(f.track.data(), f.pw.data(), m.data(), f.points.data(),
                                           37, position.data(), eb.data(), &sb, &rb);
  EXPECT_NEAR(Ea, Eb, 1e-12 * Ea);
  EXPECT_NEAR(sa, sb, 1e-12 * sa);
  EXPECT_NEAR(ra, rb, 1e-12 * ra);
  for (int k = 0; k < 37; ++k) EXPECT_NEAR(ea[k], eb[k], 1e-12 * ea[k]);
}

TEST(BilinearSteps, SinglePrecisionAccumulationGivesTheSameStep) {
  const Frame f = RandomFrame(50);
  const std::vector<float> pp(f.pp.begin(), f.pp.end()), points(f.points.begin(), f.points.end());
  const SmallestEigenpair<12> single =
      CameraStep<PortableBackend<float>>(pp.data(), f.track.data(), points.data(), 50, nullptr);
  const SmallestEigenpair<12> exact =
      CameraStep<PortableBackend<double>>(f.pp.data(), f.track.data(), f.points.data(), 50, nullptr);
  EXPECT_GT(std::abs(single.vector.dot(exact.vector)), 1 - 1e-4);
}

}  // namespace
}  // namespace psfm::kernels
