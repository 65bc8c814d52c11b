#include "psfm/geometry/resection.h"

#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/core/format.h"
#include "psfm/core/row_major.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/linalg/svd.h"

namespace psfm {

namespace {
// Points thinner than this (σ4/σ1 of the stacked unit points) are coplanar for
// resection: the camera is then only defined up to M + v π^T.
constexpr double kCoplanarTolerance = 1e-9;

}  // namespace

Result<Mat34> ResectLinear(const std::vector<Vec2>& image_points, const std::vector<Vec4>& points) {
  PSFM_CHECK_MSG(image_points.size() == points.size(),
                 image_points.size() << " image points for " << points.size() << " points");
  const std::size_t n = points.size();
  if (n < 6) {
    return Status::Failed("resection needs at least 6 correspondences, got " + std::to_string(n));
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (!image_points[j].allFinite() || !points[j].allFinite() || points[j].isZero(0.0)) {
      return Status::Failed("resection: correspondence " + std::to_string(j) +
                            " is not finite (or the point is zero)");
    }
  }

  const Mat3 T2 = HartleyTransform2D(image_points);
  const Result<Mat4> conditioning = SpanningConditioning3D(
      points, kCoplanarTolerance, "resection: the " + std::to_string(n) + " points", "the camera");
  if (!conditioning.ok()) return conditioning.status();
  const Mat4& T3 = *conditioning;

  // x' m3'·P' - m1'·P' = 0 and y' m3'·P' - m2'·P' = 0 for conditioned x', P'
  // (P' scaled to unit norm: every point weighs the same). Unknowns: the rows
  // of M' stacked, m = [m1'; m2'; m3'].
  Eigen::Matrix<double, Eigen::Dynamic, 12> A(2 * static_cast<Eigen::Index>(n), 12);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec2 x = T2.topLeftCorner<2, 2>() * image_points[j] + T2.block<2, 1>(0, 2);
    Vec4 P = T3 * points[j];
    P.normalize();
    const Eigen::Index r = 2 * static_cast<Eigen::Index>(j);
    A.row(r) << -P.transpose(), Eigen::RowVector4d::Zero(), x.x() * P.transpose();
    A.row(r + 1) << Eigen::RowVector4d::Zero(), -P.transpose(), x.y() * P.transpose();
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (!(sigma(10) > kResectionRankTolerance * sigma(0))) {
    return Status::Failed("resection: degenerate configuration of " + std::to_string(n) +
                          " points (DLT singular values σ11/σ1 = " +
                          SignificantDigits(sigma(10) / sigma(0)) +
                          ", σ12/σ11 = " + SignificantDigits(sigma(11) / sigma(10)) + ")");
  }
  const Mat34 M_conditioned = FromRowMajor<3, 4>(svd.V.col(11));

  // x' = T2 x and P' ~ T3 P, so x ~ T2^{-1} M' T3 P.
  Mat3 T2_inverse = Mat3::Identity();
  T2_inverse(0, 0) = T2_inverse(1, 1) = 1.0 / T2(0, 0);
  T2_inverse.block<2, 1>(0, 2) = -T2.block<2, 1>(0, 2) / T2(0, 0);
  Mat34 M = NormalizedCamera(T2_inverse * M_conditioned * T3);

  int positive = 0;
  for (const Vec4& P : points) positive += ProjectiveDepth(M, P) > 0.0 ? 1 : -1;
  if (positive < 0) M = -M;
  if (!M.allFinite()) return Status::Failed("resection: non-finite camera");
  return M;
}

Result<Cameras> ResectFrames(const Tracks& tracks, const Points4& points) {
  PSFM_CHECK_MSG(points.cols() == tracks.num_tracks(),
                 points.cols() << " points for " << tracks.num_tracks() << " tracks");
  Cameras cameras(tracks.num_frames());
  std::vector<Vec2> image_points;
  std::vector<Vec4> frame_points;
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    image_points.clear();
    frame_points.clear();
    for (const Observation& o : tracks.frame_observations(f)) {
      const Vec4 P = points.col(o.track);
      if (!P.allFinite()) continue;
      image_points.emplace_back(o.x, o.y);
      frame_points.push_back(P);
    }
    Result<Mat34> M = ResectLinear(image_points, frame_points);
    if (!M.ok()) {
      return Status::Failed("frame " + std::to_string(f) + " (label " +
                            std::to_string(tracks.frame_info(f).label) + ", " +
                            std::to_string(tracks.frame_size(f)) + " observations, " +
                            std::to_string(frame_points.size()) +
                            " with finite points): " + M.status().message());
    }
    cameras[f] = *M;
  }
  return cameras;
}

}  // namespace psfm
