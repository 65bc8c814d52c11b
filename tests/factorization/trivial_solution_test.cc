#include "psfm/factorization/trivial_solution.h"

#include "support/test_support.h"

namespace psfm {
namespace {

Cameras HealthyCameras(int m) {
  Cameras cameras;
  for (int i = 0; i < m; ++i) {
    Mat34 M = Mat34::Zero();
    M.leftCols<3>() = Mat3::Identity();
    M(0, 3) = 0.1 * i;
    cameras.push_back(M);
  }
  return cameras;
}

TEST(TrivialSolution, HealthyStateIsNotCollapsed) {
  const MatX depths = MatX::Constant(5, 20, 1.0);
  const CollapseMeasures m = MeasureCollapse(depths, HealthyCameras(5));
  EXPECT_FALSE(m.collapsed({}));
  EXPECT_DOUBLE_EQ(m.frame_energy_ratio, 1.0);
  EXPECT_DOUBLE_EQ(m.point_energy_ratio, 1.0);
  EXPECT_GT(m.camera_singular_ratio, 0.9);
}

TEST(TrivialSolution, DetectsAFrameAPointAndACameraCollapsing) {
  MatX depths = MatX::Constant(5, 20, 1.0);
  depths.row(2) *= 1e-5;  // energy ratio 1e-10
  CollapseMeasures m = MeasureCollapse(depths, {});
  EXPECT_TRUE(m.collapsed({}));
  EXPECT_EQ(m.weakest_frame, 2);
  EXPECT_THAT(m.Describe({}), ::testing::HasSubstr("frame 2"));

  depths = MatX::Constant(5, 20, 1.0);
  depths.col(7).setZero();
  m = MeasureCollapse(depths, {});
  EXPECT_TRUE(m.collapsed({}));
  EXPECT_EQ(m.weakest_point, 7);
  EXPECT_THAT(m.Describe({}), ::testing::HasSubstr("track 7"));

  Cameras cameras = HealthyCameras(4);
  cameras[3].row(2) = cameras[3].row(0);  // rank 2
  m = MeasureCollapse(MatX(), cameras);
  EXPECT_TRUE(m.collapsed({}));
  EXPECT_EQ(m.weakest_camera, 3);
  EXPECT_THAT(m.Describe({}), ::testing::HasSubstr("camera 3 lost rank"));
}

TEST(TrivialSolution, OptionsCheck) {
  TrivialSolutionOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.min_energy_ratio = 2;
  EXPECT_FALSE(options.Check(&why));
}

}  // namespace
}  // namespace psfm
