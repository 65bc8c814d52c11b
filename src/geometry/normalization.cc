#include "psfm/geometry/normalization.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/core/format.h"
#include "psfm/linalg/svd.h"

namespace psfm {

namespace {

// The centroid and the scale that brings the mean distance from it to
// `target`; the scale is 1 when the points do not spread (coincident points,
// or a spread so small that its inverse would overflow).
template <int D>
void CentroidAndScale(const std::vector<Eigen::Matrix<double, D, 1>>& points, double target,
                      Eigen::Matrix<double, D, 1>* centroid, double* scale) {
  centroid->setZero();
  *scale = 1.0;
  if (points.empty()) return;
  for (const auto& p : points) *centroid += p;
  *centroid /= static_cast<double>(points.size());
  double mean_distance = 0.0;
  for (const auto& p : points) mean_distance += (p - *centroid).norm();
  mean_distance /= static_cast<double>(points.size());
  const double s = target / mean_distance;
  if (mean_distance > 0.0 && std::isfinite(s)) *scale = s;
}

}  // namespace

Mat3 HartleyTransform2D(const std::vector<Vec2>& points) {
  Vec2 c;
  double s;
  CentroidAndScale<2>(points, std::sqrt(2.0), &c, &s);
  Mat3 T = Mat3::Identity();
  T(0, 0) = T(1, 1) = s;
  T.block<2, 1>(0, 2) = -s * c;
  return T;
}

Mat4 HartleyTransform3D(const std::vector<Vec3>& points) {
  Vec3 c;
  double s;
  CentroidAndScale<3>(points, std::sqrt(3.0), &c, &s);
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() *= s;
  T.block<3, 1>(0, 3) = -s * c;
  return T;
}

Mat4 ProjectiveConditioning3D(const std::vector<Vec4>& points, double* spread) {
  Eigen::Matrix<double, Eigen::Dynamic, 4> stacked(static_cast<Eigen::Index>(points.size()), 4);
  Eigen::Index n = 0;
  for (const Vec4& P : points) {
    const double norm = P.norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) continue;
    stacked.row(n++) = (P / norm).transpose();
  }
  if (n == 0) {
    if (spread) *spread = 0.0;
    return Mat4::Identity();
  }
  stacked.conservativeResize(n, 4);
  const Svd svd = ComputeSvd(stacked, Eigen::ComputeFullV);
  Vec4 sigma = svd.singular_values;
  if (n < 4) sigma.tail(4 - n).setZero();
  if (spread) *spread = sigma(3) / sigma(0);
  const double floor = 1e-12 * sigma(0);
  for (int i = 0; i < 4; ++i) sigma(i) = std::max(sigma(i), floor);
  return sigma.cwiseInverse().asDiagonal() * svd.V.transpose();
}

Result<Mat4> SpanningConditioning3D(const std::vector<Vec4>& points, double tolerance,
                                    const std::string& what, const std::string& undetermined) {
  double spread = 0.0;
  const Mat4 T = ProjectiveConditioning3D(points, &spread);
  if (spread < tolerance) {
    return Status::Failed(what + " are coplanar (spread " + SignificantDigits(spread) + "), " +
                          undetermined + " is not determined");
  }
  return T;
}

HartleyNormalization HartleyNormalization::Compute(const Tracks& tracks) {
  HartleyNormalization n;
  const int F = tracks.num_frames();
  n.transforms_.resize(F);
  n.inverses_.resize(F);
  std::vector<Vec2> points;
  for (FrameIndex f = 0; f < F; ++f) {
    points.clear();
    for (const Observation& o : tracks.frame_observations(f)) points.emplace_back(o.x, o.y);
    Vec2 c;
    double s;
    CentroidAndScale<2>(points, std::sqrt(2.0), &c, &s);
    Mat3& T = n.transforms_[f];
    T = Mat3::Identity();
    T(0, 0) = T(1, 1) = s;
    T.block<2, 1>(0, 2) = -s * c;
    Mat3& Ti = n.inverses_[f];
    Ti = Mat3::Identity();
    Ti(0, 0) = Ti(1, 1) = 1.0 / s;
    Ti.block<2, 1>(0, 2) = c;
  }
  return n;
}

Vec2 HartleyNormalization::NormalizePoint(FrameIndex f, const Vec2& pixels) const {
  const Mat3& T = transforms_[f];
  return T.topLeftCorner<2, 2>() * pixels + T.block<2, 1>(0, 2);
}

Vec2 HartleyNormalization::DenormalizePoint(FrameIndex f, const Vec2& normalized) const {
  const Mat3& Ti = inverses_[f];
  return Ti.topLeftCorner<2, 2>() * normalized + Ti.block<2, 1>(0, 2);
}

Tracks HartleyNormalization::Apply(const Tracks& tracks) const {
  PSFM_CHECK_MSG(tracks.num_frames() == num_frames(),
                 "normalization of " << num_frames() << " frames applied to tracks of "
                                     << tracks.num_frames());
  std::vector<Observation> obs(tracks.observations().begin(), tracks.observations().end());
  for (Observation& o : obs) {
    const Vec2 p = NormalizePoint(o.frame, Vec2(o.x, o.y));
    o.x = p.x();
    o.y = p.y();
  }
  Tracks out(tracks.num_frames(), tracks.num_tracks(), std::move(obs));
  out.set_frame_infos(tracks.frame_infos());
  out.set_track_labels(tracks.track_labels());
  return out;
}

Mat34 HartleyNormalization::DenormalizeCamera(FrameIndex f, const Mat34& M_normalized) const {
  PSFM_CHECK(f >= 0 && f < num_frames());
  return inverses_[f] * M_normalized;
}

Mat34 HartleyNormalization::NormalizeCamera(FrameIndex f, const Mat34& M_pixels) const {
  PSFM_CHECK(f >= 0 && f < num_frames());
  return transforms_[f] * M_pixels;
}

namespace {
// The per-frame transforms applied to a whole list: T_f M_f (or T_f^{-1} M_f).
Cameras TransformEach(const std::vector<Mat3>& transforms, const Cameras& cameras) {
  PSFM_CHECK_MSG(cameras.size() == transforms.size(),
                 cameras.size() << " cameras for " << transforms.size() << " frames");
  Cameras out(cameras.size());
  for (std::size_t f = 0; f < cameras.size(); ++f) out[f] = transforms[f] * cameras[f];
  return out;
}
}  // namespace

Cameras HartleyNormalization::DenormalizeCameras(const Cameras& normalized) const {
  return TransformEach(inverses_, normalized);
}

Cameras HartleyNormalization::NormalizeCameras(const Cameras& pixels) const {
  return TransformEach(transforms_, pixels);
}

}  // namespace psfm
