#include "psfm/eval/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "psfm/core/format.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/projective_alignment.h"
#include "psfm/geometry/triangulation.h"

namespace psfm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Below this ratio of singular values a configuration is taken as degenerate.
constexpr double kDegenerateRatio = 1e-9;

std::string Num(double v) { return SignificantDigits(v, 4); }

// The true centres (finite, else InvalidInput naming the camera).
Result<std::vector<Vec3>> TrueCentres(const Cameras& truth_cameras) {
  std::vector<Vec3> centres;
  centres.reserve(truth_cameras.size());
  for (std::size_t i = 0; i < truth_cameras.size(); ++i) {
    if (!AllFinite(truth_cameras[i])) {
      return Status::InvalidInput("ground truth: camera " + std::to_string(i) + " is not finite");
    }
    const Vec4 C = CameraCenter(truth_cameras[i]);
    const Vec3 c = Dehomogenize(C);
    if (!c.allFinite() || std::abs(C(3)) < 1e-12 * C.head<3>().norm()) {
      return Status::InvalidInput("ground truth: camera " + std::to_string(i) +
                                  " has its centre at infinity (not a finite camera)");
    }
    centres.push_back(c);
  }
  return centres;
}

// sqrt(mean |x - centroid|²) over the finite columns; NaN when there are none.
double RmsSpread(const std::vector<Vec3>& x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  Vec3 mean = Vec3::Zero();
  for (const Vec3& v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double sum = 0.0;
  for (const Vec3& v : x) sum += (v - mean).squaredNorm();
  return std::sqrt(sum / static_cast<double>(x.size()));
}

Status CheckCounts(std::size_t cameras, std::size_t truth_cameras, Eigen::Index points,
                   const Points3* truth_points) {
  if (cameras != truth_cameras) {
    return Status::InvalidInput("ground truth has " + std::to_string(truth_cameras) +
                                " cameras for the reconstruction's " + std::to_string(cameras) +
                                " frames");
  }
  if (cameras < 3) {
    return Status::InvalidInput("ground-truth evaluation needs at least 3 cameras, got " +
                                std::to_string(cameras));
  }
  if (truth_points && truth_points->cols() != points) {
    return Status::InvalidInput("ground truth has " + std::to_string(truth_points->cols()) +
                                " points for the reconstruction's " + std::to_string(points) +
                                " tracks");
  }
  return Status::Ok();
}

// Fills the centre errors from aligned and true centres.
Status CentreErrors(const std::vector<Vec3>& aligned, const std::vector<Vec3>& truth,
                    GroundTruthEvaluation* e) {
  const double spread = RmsSpread(truth);
  if (!(spread > 0.0)) {
    return Status::Failed("ground truth: all true camera centres coincide, the relative error "
                          "is not defined");
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double d2 = (aligned[i] - truth[i]).squaredNorm();
    sum += std::isfinite(d2) ? d2 : kInf;
  }
  e->cameras_compared = static_cast<int>(truth.size());
  e->camera_centre_error_rms = std::sqrt(sum / static_cast<double>(truth.size()));
  e->camera_centre_error_rel = e->camera_centre_error_rms / spread;
  return Status::Ok();
}

// Fills the point errors; `aligned(j)` gives the aligned point j (NaN = none).
template <typename AlignedPoint>
void PointErrors(const Points3& truth, const AlignedPoint& aligned, GroundTruthEvaluation* e) {
  e->has_points = true;
  std::vector<Vec3> finite_truth;
  double sum = 0.0, max = 0.0;
  for (Eigen::Index j = 0; j < truth.cols(); ++j) {
    if (!truth.col(j).allFinite()) continue;
    finite_truth.push_back(truth.col(j));
    bool reconstructed = false;
    const Vec3 X = aligned(j, &reconstructed);
    if (!reconstructed) {
      ++e->points_missing;
      continue;
    }
    double d = (X - truth.col(j)).norm();
    if (!std::isfinite(d)) d = kInf;  // landed at infinity
    ++e->points_compared;
    sum += d;
    max = std::max(max, d);
  }
  if (e->points_compared > 0) {
    e->point_error_mean = sum / static_cast<double>(e->points_compared);
    e->point_error_max = max;
    e->point_error_rel = e->point_error_mean / RmsSpread(finite_truth);
  }
}

}  // namespace

const char* ToString(GroundTruthAlignment alignment) { return EnumToName(alignment); }

std::string GroundTruthEvaluation::BriefReport() const {
  std::string out = std::string("ground truth (") + ToString(alignment) + " alignment, " +
                    std::to_string(cameras_compared) + " cameras): centre error " +
                    Num(camera_centre_error_rel) + " relative (" + Num(camera_centre_error_rms) +
                    " RMS)";
  if (has_points) {
    out += "; points " + Num(point_error_rel) + " relative (mean " + Num(point_error_mean) +
           ", " + std::to_string(points_compared) + " compared, " +
           std::to_string(points_missing) + " missing)";
  }
  return out;
}

Result<GroundTruthEvaluation> EvaluateProjective(const Cameras& cameras, const Points4& points,
                                                 const Cameras& truth_cameras,
                                                 const Points3* truth_points) {
  if (Status s = CheckCounts(cameras.size(), truth_cameras.size(), points.cols(), truth_points);
      !s.ok()) {
    return s;
  }
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (!AllFinite(cameras[i]) || cameras[i].isZero(0.0)) {
      return Status::InvalidInput("reconstruction: camera " + std::to_string(i) +
                                  " is zero or not finite");
    }
  }
  Result<std::vector<Vec3>> truth_centres = TrueCentres(truth_cameras);
  if (!truth_centres.ok()) return truth_centres.status();

  // Conditioning, which the linear fit is not invariant to (pixels against
  // a last row of order 1, arbitrary projective frame): per frame, Hartley's
  // transform N_i of the reconstruction's points projected by its camera (the
  // image points, near enough); in 3D, A from the reconstruction's points and
  // centres (in P^3) and B from the true centres. N_i M_i A^-1 and
  // N_i T_i B^-1 are aligned by H', and H = B^-1 H' A.
  const std::size_t n = cameras.size();
  std::vector<Vec4> recon_3d;
  std::vector<Vec4> centres(n);
  for (std::size_t i = 0; i < n; ++i) {
    centres[i] = CameraCenter(cameras[i]);
    recon_3d.push_back(centres[i]);
  }
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    if (points.col(j).allFinite() && !points.col(j).isZero(0.0)) recon_3d.push_back(points.col(j));
  }
  const Mat4 A = ProjectiveConditioning3D(recon_3d);
  const Mat4 B = HartleyTransform3D(*truth_centres);
  const Mat4 A_inverse = A.inverse();
  const Mat4 B_inverse = B.inverse();
  Cameras from(n), to(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<Vec2> image;
    for (Eigen::Index j = 0; j < points.cols(); ++j) {
      if (!points.col(j).allFinite()) continue;
      const Vec2 x = Project(cameras[i], Vec4(points.col(j)));
      if (x.allFinite()) image.push_back(x);
    }
    const Mat3 N = HartleyTransform2D(image);
    from[i] = N * cameras[i] * A_inverse;
    to[i] = N * truth_cameras[i] * B_inverse;
  }
  const Result<Mat4> H_conditioned = AlignCamerasProjective(from, to);
  if (!H_conditioned.ok()) return Status::Failed("ground truth: " + H_conditioned.status().message());
  Mat4 H = B_inverse * *H_conditioned * A;
  H /= H.norm();
  if (!H.allFinite()) return Status::Failed("ground truth: the camera alignment is not finite");

  GroundTruthEvaluation e;
  e.alignment = GroundTruthAlignment::kProjective;
  e.transform = H;
  std::vector<Vec3> aligned(n);
  for (std::size_t i = 0; i < n; ++i) aligned[i] = Dehomogenize(H * centres[i]);
  if (Status s = CentreErrors(aligned, *truth_centres, &e); !s.ok()) return s;
  if (truth_points) {
    PointErrors(*truth_points,
                [&](Eigen::Index j, bool* ok) {
                  const Vec4 P = points.col(j);
                  *ok = P.allFinite() && !P.isZero(0.0);
                  return *ok ? Dehomogenize(H * P) : Vec3();
                },
                &e);
  }
  return e;
}

namespace {

struct SimilarityFit {
  Mat3 R;  // det +1, or −1 when `mirrored`
  double s = 0;
  Vec3 t;
};

// Umeyama (1991): s, R, t minimizing Σ ‖s R x_i + t − y_i‖². With both sets
// centred, the cross-covariance S = Σ y xᵀ / n = U D Vᵀ gives
// R = U diag(1, 1, ±1) Vᵀ (the sign making det R = +1, or −1 for a mirrored
// truth), s = tr(D diag(1, 1, ±1)) / σ_x², t = ȳ − s R x̄. Failed when either
// set is collinear or coincides: the rotation about its line is free.
Result<SimilarityFit> FitSimilarity(const std::vector<Vec3>& from, const std::vector<Vec3>& to,
                                    bool mirrored, const std::string& what) {
  const std::size_t n = from.size();
  if (n < 3 || to.size() != n) {
    return Status::Failed("ground truth: fewer than 3 " + what + " to fit a similarity to");
  }
  Vec3 mx = Vec3::Zero(), my = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    mx += from[i];
    my += to[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  Mat3 S = Mat3::Zero(), Cx = Mat3::Zero(), Cy = Mat3::Zero();
  double var_x = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = from[i] - mx, y = to[i] - my;
    S += y * x.transpose();
    Cx += x * x.transpose();
    Cy += y * y.transpose();
    var_x += x.squaredNorm();
  }
  S /= static_cast<double>(n);
  var_x /= static_cast<double>(n);
  const Vec3 ex = Eigen::SelfAdjointEigenSolver<Mat3>(Cx).eigenvalues();  // ascending
  const Vec3 ey = Eigen::SelfAdjointEigenSolver<Mat3>(Cy).eigenvalues();
  if (!(ex(1) > kDegenerateRatio * ex(2)) || !(ey(1) > kDegenerateRatio * ey(2))) {
    return Status::Failed("ground truth: the " + what + " are collinear or coincide (" +
                          std::string(ex(1) > kDegenerateRatio * ex(2) ? "true" : "reconstructed") +
                          "), a similarity is not determined by them");
  }
  const Eigen::JacobiSVD<Mat3> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 d(1.0, 1.0, 1.0);
  const double wanted = mirrored ? -1.0 : 1.0;
  if (svd.matrixU().determinant() * svd.matrixV().determinant() * wanted < 0.0) d(2) = -1.0;
  SimilarityFit fit;
  fit.R = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  fit.s = svd.singularValues().dot(d) / var_x;
  if (!(fit.s > 0.0) || !std::isfinite(fit.s)) {
    return Status::Failed("ground truth: degenerate similarity (scale " + Num(fit.s) + ")");
  }
  fit.t = my - fit.s * fit.R * mx;
  return fit;
}

}  // namespace

bool TruthFrameIsMirrored(const Cameras& truth_cameras, const Points3& truth_points) {
  // Each camera with the sign that makes det(left 3x3) > 0, the frame of a
  // right-handed camera; the points are in front of such cameras in a
  // right-handed world, behind them in a mirrored one.
  std::int64_t in_front = 0, behind = 0;
  for (const Mat34& P : truth_cameras) {
    const double sign = P.leftCols<3>().determinant() < 0 ? -1.0 : 1.0;
    for (Eigen::Index j = 0; j < truth_points.cols(); ++j) {
      if (!truth_points.col(j).allFinite()) continue;
      const double depth = sign * (P.row(2).head<3>().dot(truth_points.col(j)) + P(2, 3));
      (depth > 0 ? in_front : behind) += depth != 0 ? 1 : 0;
    }
  }
  return behind > in_front;
}

bool TruthFrameIsMirrored(const Cameras& truth_cameras, const Tracks& tracks) {
  const Points4 triangulated = TriangulateTracks(tracks, truth_cameras);
  Points3 points(3, triangulated.cols());
  for (Eigen::Index j = 0; j < triangulated.cols(); ++j) {
    const Vec4 X = triangulated.col(j);
    // NaN (not triangulated, or at infinity) columns are skipped.
    points.col(j) = X(3) != 0 ? Vec3(X.head<3>() / X(3))
                              : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return TruthFrameIsMirrored(truth_cameras, points);
}

Result<GroundTruthEvaluation> EvaluateSimilarity(const std::vector<Vec3>& camera_centres,
                                                 const Points3& points,
                                                 const Cameras& truth_cameras,
                                                 const Points3* truth_points,
                                                 const Tracks* tracks) {
  if (Status s =
          CheckCounts(camera_centres.size(), truth_cameras.size(), points.cols(), truth_points);
      !s.ok()) {
    return s;
  }
  const std::size_t n = camera_centres.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!camera_centres[i].allFinite()) {
      return Status::InvalidInput("reconstruction: the centre of camera " + std::to_string(i) +
                                  " is not finite");
    }
  }
  Result<std::vector<Vec3>> truth_centres = TrueCentres(truth_cameras);
  if (!truth_centres.ok()) return truth_centres.status();

  // A truth given in a left-handed frame (Oxford's house is one) is reached by
  // a reflection, not a rotation: that shows in its points' depths.
  bool mirrored = false;
  if (truth_points) {
    mirrored = TruthFrameIsMirrored(truth_cameras, *truth_points);
  } else if (tracks && tracks->num_frames() == static_cast<int>(truth_cameras.size())) {
    mirrored = TruthFrameIsMirrored(truth_cameras, *tracks);
  }
  Result<SimilarityFit> fit = FitSimilarity(camera_centres, *truth_centres, mirrored, "camera centres");
  if (!fit.ok()) return fit.status();
  const Mat3 R = fit->R;
  const double s = fit->s;
  const Vec3 t = fit->t;

  GroundTruthEvaluation e;
  e.alignment = GroundTruthAlignment::kSimilarity;
  e.truth_mirrored = mirrored;
  e.transform.setIdentity();
  e.transform.topLeftCorner<3, 3>() = s * R;
  e.transform.topRightCorner<3, 1>() = t;
  e.scale = s;
  std::vector<Vec3> aligned(n);
  for (std::size_t i = 0; i < n; ++i) aligned[i] = s * R * camera_centres[i] + t;
  if (Status st = CentreErrors(aligned, *truth_centres, &e); !st.ok()) return st;
  if (truth_points) {
    // The shape's error up to a similarity: the points get the similarity that
    // aligns them best (ten near-coplanar centres determine a rotation far
    // less well than hundreds of points).
    std::vector<Vec3> from, to;
    for (Eigen::Index j = 0; j < points.cols(); ++j) {
      if (points.col(j).allFinite() && truth_points->col(j).allFinite()) {
        from.push_back(points.col(j));
        to.push_back(truth_points->col(j));
      }
    }
    Result<SimilarityFit> point_fit = FitSimilarity(from, to, mirrored, "points");
    if (!point_fit.ok()) return point_fit.status();
    const SimilarityFit pf = *point_fit;
    e.point_transform.setIdentity();
    e.point_transform.topLeftCorner<3, 3>() = pf.s * pf.R;
    e.point_transform.topRightCorner<3, 1>() = pf.t;
    PointErrors(*truth_points,
                [&](Eigen::Index j, bool* ok) {
                  const Vec3 X = points.col(j);
                  *ok = X.allFinite();
                  return *ok ? Vec3(pf.s * pf.R * X + pf.t) : Vec3();
                },
                &e);
  }
  return e;
}

Result<Points3> GroundTruthPointsForTracks(const Points3& points_by_label, const Tracks& tracks,
                                           std::int64_t input_tracks, const std::string& source) {
  if (points_by_label.cols() != input_tracks) {
    return Status::InvalidInput(LocatedMessage(
        source, 0,
        "has " + std::to_string(points_by_label.cols()) + " points for the " +
            std::to_string(input_tracks) + " tracks of the input (one point a track, in order)"));
  }
  Points3 out(3, tracks.num_tracks());
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const std::int64_t label = tracks.track_label(t);
    if (label < 0 || label >= points_by_label.cols()) {
      return Status::InvalidInput(LocatedMessage(
          source, 0,
          "has no point for track " + std::to_string(t) + " (label " + std::to_string(label) +
              "): point i is the track labelled i, " + std::to_string(points_by_label.cols()) +
              " points"));
    }
    out.col(t) = points_by_label.col(static_cast<Eigen::Index>(label));
  }
  return out;
}

}  // namespace psfm
