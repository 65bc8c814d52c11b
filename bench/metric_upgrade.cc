// The metric upgrade (metric/self_calibration.h) on the Oxford sets with
// ground truth and on the synthetic self-calibration scenes: centre and point
// errors after a similarity alignment, how well the priors hold, time.
//   bench_metric_upgrade [--focal auto|shared|per-frame] [--skew S] [--aspect A] [--pp P] [--sets a,b]
// Prints one line per set; docs/metric_upgrade.md quotes them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <Eigen/SVD>

#include "psfm/core/validation.h"
#include "psfm/eval/point_error.h"
#include "psfm/geometry/camera.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/oxford_format.h"
#include "psfm/io/track_io.h"
#include "psfm/metric/self_calibration.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/synthetic/scenes.h"

using namespace psfm;

namespace {

// Umeyama similarity of a onto b over the columns finite in both; returns the
// error (RMS if rms, else mean) relative to b's RMS spread about its centroid.
double RelativeError(const Points3& a, const Points3& b, bool rms) {
  std::vector<int> cols;
  for (int j = 0; j < a.cols(); ++j) {
    if (a.col(j).allFinite() && b.col(j).allFinite()) cols.push_back(j);
  }
  if (cols.size() < 3) return NAN;
  Vec3 ma = Vec3::Zero(), mb = Vec3::Zero();
  for (int j : cols) ma += a.col(j), mb += b.col(j);
  ma /= cols.size();
  mb /= cols.size();
  Mat3 C = Mat3::Zero();
  double va = 0, vb = 0;
  for (int j : cols) {
    C += (b.col(j) - mb) * (a.col(j) - ma).transpose();
    va += (a.col(j) - ma).squaredNorm();
    vb += (b.col(j) - mb).squaredNorm();
  }
  Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Mat3 R = svd.matrixU() * D * svd.matrixV().transpose();
  const double s = (svd.singularValues().asDiagonal() * D).trace() / va;
  const Vec3 t = mb - s * R * ma;
  double sum = 0;
  for (int j : cols) {
    const double e = (s * R * a.col(j) + t - b.col(j)).norm();
    sum += rms ? e * e : e;
  }
  const double err = rms ? std::sqrt(sum / cols.size()) : sum / cols.size();
  if (std::getenv("PSFM_METRIC_VERBOSE")) {
    std::vector<double> e;
    for (int j : cols) e.push_back((s * R * a.col(j) + t - b.col(j)).norm() / std::sqrt(vb / cols.size()));
    std::sort(e.begin(), e.end());
    std::printf("  [errors of %zu: median %.4f, 90%% %.4f, max %.4f]\n", e.size(), e[e.size() / 2], e[e.size() * 9 / 10], e.back());
  }
  return err / std::sqrt(vb / cols.size());
}

// Oxford house's ground truth is a left-handed frame: with det M > 0 every
// point has a negative depth (M X)_3. A metric reconstruction (det R = +1,
// points in front) is then its mirror image, which no proper similarity
// aligns; the truth is mirrored (x -> -x, points and cameras) instead.
bool LeftHanded(const Cameras& cameras, const Points3& points) {
  int negative = 0, n = 0;
  for (const Mat34& M : cameras) {
    const double d = M.leftCols<3>().determinant();
    for (int j = 0; j < points.cols(); ++j) {
      if (!points.col(j).allFinite()) continue;
      ++n;
      if (d * (M * points.col(j).homogeneous())(2) < 0) ++negative;
    }
  }
  return negative > n / 2;
}

void Mirror(Cameras* cameras, Points3* points) {
  Mat4 D = Mat4::Identity();
  D(0, 0) = -1;
  for (Mat34& M : *cameras) M = M * D;
  points->row(0) *= -1;
}

Points3 Centres(const std::vector<MetricCamera>& cameras) {
  Points3 c(3, cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i) c.col(i) = cameras[i].Centre();
  return c;
}
Points3 Centres(const Cameras& cameras) {
  Points3 c(3, cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i) c.col(i) = Dehomogenize(CameraCenter(cameras[i]));
  return c;
}

void Report(const std::string& name, const Tracks& tracks, const Cameras& truth_cameras,
            const Points3* truth_points, const MetricUpgradeOptions& options) {
  Reconstruction projective;
  const ReconstructionSummary rs = Reconstruct({}, tracks, &projective);
  if (!rs.IsSolutionUsable()) {
    std::printf("%s: projective reconstruction failed: %s\n", name.c_str(), rs.message.c_str());
    return;
  }
  MetricReconstruction metric;
  const MetricUpgradeSummary s =
      UpgradeToMetric(options, tracks, projective.cameras, projective.points, &metric);
  if (!s.success) {
    std::printf("%s: %s\n", name.c_str(), s.BriefReport().c_str());
    return;
  }
  const double centre = RelativeError(Centres(metric.cameras), Centres(truth_cameras), true);
  const double point = truth_points ? RelativeError(metric.points, *truth_points, false) : NAN;
  std::string codes;
  for (const Warning& w : s.warnings) codes += (codes.empty() ? "" : ",") + w.code;
  std::printf(
      "%s: centre %.2f %% point %.2f %% | %s f %.1f..%.1f | max skew %.4f aspect-1 %.4f pp %.1f px | "
      "cost %.4f -> %.4f px | critical %.3f planarity %.4f | %d it %.2f s | warnings [%s]\n",
      name.c_str(), 100 * centre, 100 * point, s.shared_focal_length ? "shared" : "per-frame",
      *std::min_element(s.focal_length_px.begin(), s.focal_length_px.end()),
      *std::max_element(s.focal_length_px.begin(), s.focal_length_px.end()), s.max_skew,
      s.max_aspect_deviation, s.max_principal_point_offset_px, s.initial_normalized_cost_px,
      s.final_normalized_cost_px, s.critical_motion_score, s.centre_planarity, s.iterations, s.time_s, codes.c_str());
  if (truth_points) {
    // The floor: the projective points after the best projective alignment.
    Result<PointErrorStats> pe = PointErrorAfterProjectiveAlignment(projective.points, *truth_points);
    if (pe.ok()) {
      Points3 finite = *truth_points;
      std::printf("  projective floor: mean point error after a projective alignment %.2f %%\n",
                  100 * pe->mean / (RelativeError(finite, finite, true) >= 0 ? 1.0 : 1.0) /
                      [&] { double m = 0; Vec3 c = finite.rowwise().mean(); for (int j = 0; j < finite.cols(); ++j) m += (finite.col(j) - c).squaredNorm(); return std::sqrt(m / finite.cols()); }());
    }
  }
  if (std::getenv("PSFM_METRIC_VERBOSE")) std::printf("  %s\n  %s\n", s.BriefReport().c_str(), s.focal_length_choice.c_str());
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

int main(int argc, char** argv) {
  MetricUpgradeOptions options;
  bool use_sizes = true;
  std::string sets = "synthetic,synthetic_varying,turntable,house,merton1,dinosaur_trimmed";
  std::string data = std::string(PSFM_SOURCE_DIR) + "/../shared/data/";
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string flag = argv[k], value = argv[k + 1];
    if (flag == "--focal") ParseFocalLengthModel(value, &options.focal_length);
    else if (flag == "--skew") options.skew_sigma = std::stod(value);
    else if (flag == "--aspect") options.aspect_sigma = std::stod(value);
    else if (flag == "--pp") options.principal_point_sigma = std::stod(value);
    else if (flag == "--sets") sets = value;
    else if (flag == "--iterations") options.max_iterations = std::stoi(value);
    else if (flag == "--sizes") use_sizes = value != "no";
    else if (flag == "--data") data = value + "/";
    else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  auto wanted = [&](const std::string& n) { return ("," + sets + ",").find("," + n + ",") != std::string::npos; };
  for (const std::string& n : {std::string("synthetic"), std::string("synthetic_varying"), std::string("turntable")}) {
    if (!wanted(n)) continue;
    SelfCalibrationSceneOptions o;
    if (n == "synthetic_varying") o.focal_variation = 0.2;
    if (n == "turntable") {
      o.motion = SelfCalibrationSceneOptions::Motion::kTurntable;
      o.num_frames = 12;
    }
    const SyntheticScene scene = MakeSelfCalibrationScene(o, n == "synthetic" ? 3 : n == "turntable" ? 7 : 5);
    Report(n, scene.tracks, scene.cameras, &scene.points, options);
  }
  struct Set { const char* name; const char* tracks; const char* cameras; const char* points; int w, h; };
  const Set real[] = {
      {"house", "oxford_house/house.measurements.txt", "oxford_house/house_cameras.txt", "oxford_house/raw/3D/house.p3d", 768, 576},
      {"merton1", "oxford_merton1/merton_1.measurements.txt", "oxford_merton1/merton1_cameras.txt", "oxford_merton1/raw/3D/p3d", 1024, 768},
      {"dinosaur_trimmed", "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", "oxford_dinosaur_trimmed/dino_cameras.txt", nullptr, 720, 576}};
  for (const Set& set : real) {
    if (!wanted(set.name)) continue;
    Result<RawTracks> raw = io::ReadRawTracks(data + set.tracks);
    if (!raw.ok()) {
      std::printf("%s: skipped (%s)\n", set.name, raw.status().ToString().c_str());
      continue;
    }
    Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
    Result<Cameras> cams = io::ReadCameras(data + set.cameras);
    if (!tracks.ok() || !cams.ok()) {
      std::printf("%s: bad data\n", set.name);
      continue;
    }
    Points3 truth;
    if (set.points) {
      Result<Points3> all = io::ParseOxfordPoints(Slurp(data + set.points), set.points);
      if (!all.ok()) continue;
      truth.resize(3, tracks->num_tracks());
      for (int t = 0; t < tracks->num_tracks(); ++t) truth.col(t) = all->col(tracks->track_label(t));
    }
    Cameras truth_cameras = *cams;
    if (set.points && LeftHanded(truth_cameras, truth)) {
      Mirror(&truth_cameras, &truth);
      std::printf("%s: the ground truth is left-handed; mirrored\n", set.name);
    }
    MetricUpgradeOptions o = options;
    if (use_sizes) o.image_sizes.assign(tracks->num_frames(), {set.w, set.h});
    Report(set.name, *tracks, truth_cameras, set.points ? &truth : nullptr, o);
  }
  return 0;
}
