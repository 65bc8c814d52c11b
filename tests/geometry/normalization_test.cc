#include "psfm/geometry/normalization.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "psfm/core/check.h"

#include "support/test_support.h"

namespace psfm {
namespace {

std::vector<Vec2> RandomPixels(int n) {
  std::uniform_real_distribution<double> u(0, 1000);
  std::vector<Vec2> out;
  for (int i = 0; i < n; ++i) out.emplace_back(u(testing::Rng()), 0.5 * u(testing::Rng()) + 100);
  return out;
}

template <typename V>
void ExpectCentredWithMeanDistance(const std::vector<V>& points, double expected) {
  V centroid = V::Zero();
  double mean = 0.0;
  for (const V& p : points) centroid += p;
  for (const V& p : points) mean += p.norm();
  centroid /= static_cast<double>(points.size());
  mean /= static_cast<double>(points.size());
  EXPECT_LT(centroid.norm(), 1e-12);
  EXPECT_NEAR(mean, expected, 1e-12);
}

TEST(HartleyTransform2D, CentresAndScalesToMeanDistanceSqrt2) {
  const std::vector<Vec2> pixels = RandomPixels(50);
  const Mat3 T = HartleyTransform2D(pixels);
  EXPECT_EQ(T(0, 1), 0.0);
  EXPECT_EQ(T(0, 0), T(1, 1));
  EXPECT_EQ(T.row(2), Eigen::RowVector3d(0, 0, 1));
  std::vector<Vec2> normalized;
  for (const Vec2& p : pixels) normalized.push_back((T * p.homogeneous()).head<2>());
  ExpectCentredWithMeanDistance(normalized, std::sqrt(2.0));
}

TEST(HartleyTransform2D, IsIdentityWithoutPointsAndTranslationForCoincidentOnes) {
  EXPECT_EQ(HartleyTransform2D({}), Mat3::Identity());
  const Mat3 T = HartleyTransform2D({Vec2(3, 4), Vec2(3, 4), Vec2(3, 4)});
  EXPECT_TRUE(T.allFinite());
  EXPECT_EQ(T(0, 0), 1.0);
  EXPECT_EQ(T(1, 1), 1.0);
  EXPECT_EQ((T * Vec3(3, 4, 1)), Vec3(0, 0, 1));
}

TEST(HartleyTransform3D, CentresAndScalesToMeanDistanceSqrt3) {
  std::normal_distribution<double> g(0, 30);
  std::vector<Vec3> points;
  for (int i = 0; i < 40; ++i) points.emplace_back(g(testing::Rng()) + 100, g(testing::Rng()), 5 * g(testing::Rng()));
  const Mat4 T = HartleyTransform3D(points);
  std::vector<Vec3> normalized;
  for (const Vec3& p : points) normalized.push_back((T * p.homogeneous()).head<3>());
  ExpectCentredWithMeanDistance(normalized, std::sqrt(3.0));
  EXPECT_EQ(HartleyTransform3D({}), Mat4::Identity());
  EXPECT_TRUE(HartleyTransform3D({Vec3(1, 2, 3)}).allFinite());
}

TEST(ProjectiveConditioning3D, WhitensPointsAnywhereInP3) {
  std::normal_distribution<double> g;
  std::vector<Vec4> points;
  for (int i = 0; i < 30; ++i) {
    Vec4 P(g(testing::Rng()) + 50, g(testing::Rng()), g(testing::Rng()) + 200, 1.0);
    if (i % 5 == 0) P(3) = 0.0;  // some at infinity
    points.push_back(P * (i % 2 ? -3.0 : 0.01));
  }
  double spread = 0.0;
  const Mat4 T = ProjectiveConditioning3D(points, &spread);
  EXPECT_GT(spread, 1e-4);
  Mat4 moment = Mat4::Zero();
  for (const Vec4& P : points) {
    const Vec4 Q = T * P.normalized();
    moment += Q * Q.transpose();
  }
  EXPECT_LT((moment - Mat4::Identity()).norm(), 1e-10);
}

TEST(ProjectiveConditioning3D, ReportsCoplanarPoints) {
  std::vector<Vec4> points;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20; ++i) points.emplace_back(u(testing::Rng()), u(testing::Rng()), 2.0, 1.0);
  double spread = 1.0;
  const Mat4 T = ProjectiveConditioning3D(points, &spread);
  EXPECT_LT(spread, 1e-12);
  EXPECT_TRUE(T.allFinite());
}

// 3 frames; frame 1 sees nothing, frame 2 sees two coincident points.
Tracks ThreeFrames() {
  std::vector<Observation> obs;
  const std::vector<Vec2> pixels = RandomPixels(20);
  for (int j = 0; j < 20; ++j) obs.push_back({pixels[j].x(), pixels[j].y(), 0, j});
  obs.push_back({7, 9, 2, 0});
  obs.push_back({7, 9, 2, 5});
  return Tracks(3, 20, obs);
}

TEST(HartleyNormalization, NormalizesEveryFrame) {
  const Tracks tracks = ThreeFrames();
  const HartleyNormalization n = HartleyNormalization::Compute(tracks);
  ASSERT_EQ(n.num_frames(), 3);
  const Tracks normalized = n.Apply(tracks);
  ASSERT_EQ(normalized.num_observations(), tracks.num_observations());
  std::vector<Vec2> frame0;
  for (const Observation& o : normalized.frame_observations(0)) frame0.emplace_back(o.x, o.y);
  ExpectCentredWithMeanDistance(frame0, std::sqrt(2.0));
  EXPECT_EQ(n.transform(1), Mat3::Identity());
  EXPECT_TRUE(n.transform(2).allFinite());
  for (const Observation& o : normalized.frame_observations(2)) {
    EXPECT_EQ(o.x, 0.0);
    EXPECT_EQ(o.y, 0.0);
  }
  for (std::int64_t k = 0; k < tracks.num_observations(); ++k) {
    const Observation &a = tracks.observation(k), &b = normalized.observation(k);
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.track, b.track);
    const Vec2 back = n.DenormalizePoint(a.frame, Vec2(b.x, b.y));
    EXPECT_NEAR(back.x(), a.x, 1e-12);
    EXPECT_NEAR(back.y(), a.y, 1e-12);
  }
}

TEST(HartleyNormalization, CarriesLabelsAndFrameInfos) {
  Tracks tracks = ThreeFrames();
  std::vector<FrameInfo> infos(3);
  for (int f = 0; f < 3; ++f) infos[f] = {100 + f, "img" + std::to_string(f), 640, 480, std::nullopt};
  tracks.set_frame_infos(infos);
  std::vector<std::int64_t> labels(20);
  for (int j = 0; j < 20; ++j) labels[j] = 1000 + 3 * j;
  tracks.set_track_labels(labels);
  const Tracks normalized = HartleyNormalization::Compute(tracks).Apply(tracks);
  EXPECT_EQ(normalized.track_labels(), labels);
  EXPECT_EQ(normalized.frame_info(2).name, "img2");
  EXPECT_EQ(normalized.frame_info(1).label, 101);
}

TEST(HartleyNormalization, DenormalizeUndoesNormalizeAndMapsProjections) {
  const Tracks tracks = ThreeFrames();
  const HartleyNormalization n = HartleyNormalization::Compute(tracks);
  std::normal_distribution<double> g;
  Cameras cameras(3);
  for (Mat34& M : cameras)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = g(testing::Rng());
  const Cameras round_trip = n.DenormalizeCameras(n.NormalizeCameras(cameras));
  for (int f = 0; f < 3; ++f) {
    EXPECT_LT((round_trip[f] - cameras[f]).norm(), 1e-12 * cameras[f].norm());
    EXPECT_LT((n.transform(f) * n.inverse_transform(f) - Mat3::Identity()).norm(), 1e-14);
    // The normalized camera projects to the normalized image of the pixel camera.
    const Vec4 P(g(testing::Rng()), g(testing::Rng()), g(testing::Rng()), 1);
    const Vec3 pixel = cameras[f] * P;
    const Vec3 normalized = n.NormalizeCamera(f, cameras[f]) * P;
    EXPECT_LT((n.NormalizePoint(f, pixel.hnormalized()) - normalized.hnormalized()).norm(), 1e-9);
  }
  EXPECT_THROW(n.DenormalizeCameras(Cameras(2)), UsageError);
}

}  // namespace
}  // namespace psfm
