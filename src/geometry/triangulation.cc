#include "psfm/geometry/triangulation.h"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/core/format.h"
#include "psfm/linalg/svd.h"

namespace psfm {

namespace {

using TriangulationSystem = Eigen::Matrix<double, Eigen::Dynamic, 4>;

// Appends the two equations of one view, each scaled to unit norm; false when
// an equation vanishes or is not finite.
bool AddView(const Mat34& M, const Vec2& x, Eigen::Index view, TriangulationSystem* A) {
  const Eigen::RowVector4d rows[2] = {x.x() * M.row(2) - M.row(0), x.y() * M.row(2) - M.row(1)};
  for (int k = 0; k < 2; ++k) {
    const double norm = rows[k].norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) return false;
    A->row(2 * view + k) = rows[k] / norm;
  }
  return true;
}

Result<Vec4> SolveTriangulation(const TriangulationSystem& A, const Mat34* const* cameras,
                                double* conditioning = nullptr) {
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (conditioning) *conditioning = sigma(2) / sigma(0);
  if (!(sigma(2) > kTriangulationRankTolerance * sigma(0))) {
    return Status::Failed("triangulation: degenerate rays (σ3/σ1 = " +
                          SignificantDigits(sigma(2) / sigma(0)) + ")");
  }
  Vec4 X = svd.V.col(3);
  int positive = 0;
  const Eigen::Index views = A.rows() / 2;
  for (Eigen::Index i = 0; i < views; ++i) positive += cameras[i]->row(2).dot(X) > 0.0 ? 1 : -1;
  if (positive < 0 || (positive == 0 && X(3) < 0.0)) X = -X;
  return X;
}

}  // namespace

Result<Vec4> TriangulateLinear(const std::vector<Mat34>& cameras,
                               const std::vector<Vec2>& image_points) {
  PSFM_CHECK_MSG(cameras.size() == image_points.size(),
                 cameras.size() << " cameras for " << image_points.size() << " image points");
  const Eigen::Index views = static_cast<Eigen::Index>(cameras.size());
  if (views < 2) {
    return Status::Failed("triangulation needs at least 2 views, got " + std::to_string(views));
  }
  TriangulationSystem A(2 * views, 4);
  std::vector<const Mat34*> pointers(cameras.size());
  for (Eigen::Index i = 0; i < views; ++i) {
    if (!AddView(cameras[i], image_points[i], i, &A)) {
      return Status::Failed("triangulation: view " + std::to_string(i) +
                            " is not finite (or its camera is zero)");
    }
    pointers[i] = &cameras[i];
  }
  return SolveTriangulation(A, pointers.data());
}

bool TriangulateLinear(const std::vector<const Mat34*>& cameras,
                       const std::vector<Vec2>& image_points, Vec4* X, double* conditioning) {
  PSFM_CHECK_MSG(cameras.size() == image_points.size(),
                 cameras.size() << " cameras for " << image_points.size() << " image points");
  const Eigen::Index views = static_cast<Eigen::Index>(cameras.size());
  if (views < 2) return false;
  TriangulationSystem A(2 * views, 4);
  for (Eigen::Index i = 0; i < views; ++i) {
    if (!AddView(*cameras[i], image_points[i], i, &A)) return false;
  }
  double c = 0.0;
  const Result<Vec4> solved = SolveTriangulation(A, cameras.data(), &c);
  if (!solved.ok() || !solved->allFinite()) return false;
  *X = *solved;
  if (conditioning) *conditioning = c;
  return true;
}

Points4 TriangulateTracks(const Tracks& tracks, const Cameras& cameras,
                          std::vector<TrackIndex>* failed) {
  PSFM_CHECK_MSG(static_cast<int>(cameras.size()) == tracks.num_frames(),
                 cameras.size() << " cameras for " << tracks.num_frames() << " frames");
  if (failed) failed->clear();
  Points4 points(4, tracks.num_tracks());
  TriangulationSystem A;
  std::vector<const Mat34*> views;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    bool ok = obs.size() >= 2;
    if (ok) {
      A.resize(2 * static_cast<Eigen::Index>(obs.size()), 4);
      views.clear();
      for (std::size_t k = 0; k < obs.size() && ok; ++k) {
        const Observation& o = tracks.observation(obs[k]);
        ok = AddView(cameras[o.frame], Vec2(o.x, o.y), static_cast<Eigen::Index>(k), &A);
        views.push_back(&cameras[o.frame]);
      }
    }
    if (ok) {
      const Result<Vec4> X = SolveTriangulation(A, views.data());
      ok = X.ok();
      if (ok) points.col(t) = *X;
    }
    if (!ok) {
      points.col(t).setConstant(std::numeric_limits<double>::quiet_NaN());
      if (failed) failed->push_back(t);
    }
  }
  return points;
}

}  // namespace psfm
