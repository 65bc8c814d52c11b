#include "psfm/io/colmap_writer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include <Eigen/Geometry>

#include "psfm/core/check.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {

namespace {

namespace fs = std::filesystem;

// COLMAP's pixel centres are at half-integers, psfm's at integers.
constexpr double kPixelCentreShift = 0.5;
constexpr double kRotationTolerance = 1e-6;

Status FrameError(FrameIndex f, const std::string& what) {
  return Status::InvalidInput("COLMAP model: frame " + std::to_string(f) + ": " + what);
}

void Append(std::string* out, double v) { AppendDouble(out, v); }

// The size holding coordinates up to `max` (COLMAP's convention), at least 1.
int SizeFor(double max) {
  if (!(max >= 0.0)) return 1;
  const double size = std::floor(max) + 1.0;
  return size > 1e9 ? 1000000000 : static_cast<int>(size);
}

}  // namespace

Status WriteColmapModel(const std::string& dir, const Tracks& tracks, const std::vector<Mat3>& K,
                        const std::vector<Mat3>& R, const std::vector<Vec3>& t,
                        const Points3& points, ColmapWriteSummary* summary,
                        const std::vector<RadialDistortion>* lenses) {
  const int F = tracks.num_frames();
  PSFM_CHECK_MSG(lenses == nullptr || static_cast<int>(lenses->size()) == F,
                 lenses->size() << " lenses for " << F << " frames");
  PSFM_CHECK_MSG(static_cast<int>(K.size()) == F && static_cast<int>(R.size()) == F &&
                     static_cast<int>(t.size()) == F,
                 K.size() << " K, " << R.size() << " R, " << t.size() << " t for " << F
                          << " frames");
  PSFM_CHECK_MSG(points.cols() == tracks.num_tracks(),
                 points.cols() << " points for " << tracks.num_tracks() << " tracks");
  ColmapWriteSummary s;

  // The cameras as written: K scaled to K(2,2) = 1, without skew.
  std::vector<Mat3> written_K(F);
  std::vector<std::string> names(F);
  std::set<std::string> seen_names;
  for (FrameIndex f = 0; f < F; ++f) {
    const Mat3& k = K[f];
    if (!k.allFinite() || !(k(2, 2) > 0.0)) return FrameError(f, "K must be finite with K(2,2) > 0");
    const double tolerance = 1e-9 * k.norm();
    if (std::abs(k(1, 0)) > tolerance || std::abs(k(2, 0)) > tolerance ||
        std::abs(k(2, 1)) > tolerance) {
      return FrameError(f, "K must be upper triangular");
    }
    const Mat3 kn = k / k(2, 2);
    if (!(kn(0, 0) > 0.0) || !(kn(1, 1) > 0.0)) {
      return FrameError(f, "K must have positive focal lengths");
    }
    s.max_relative_skew = std::max(s.max_relative_skew, std::abs(kn(0, 1)) / kn(0, 0));
    written_K[f] << kn(0, 0), 0.0, kn(0, 2), 0.0, kn(1, 1), kn(1, 2), 0.0, 0.0, 1.0;
    if (!R[f].allFinite() ||
        !((R[f].transpose() * R[f] - Mat3::Identity()).norm() < kRotationTolerance) ||
        !(std::abs(R[f].determinant() - 1.0) < kRotationTolerance)) {
      return FrameError(f, "R is not a rotation");
    }
    if (!t[f].allFinite()) return FrameError(f, "t is not finite");
    const FrameInfo& info = tracks.frame_info(f);
    names[f] = info.name.empty() ? "frame_" + std::to_string(info.label) : info.name;
    if (names[f].find_first_of("\r\n") != std::string::npos) {
      return FrameError(f, "the image name has a line break");
    }
    // COLMAP's reader ends NAME at the first blank (pycolmap 4.2.1 reads "a b"
    // as "a").
    if (names[f].find_first_of(" \t") != std::string::npos) {
      std::replace(names[f].begin(), names[f].end(), ' ', '_');
      std::replace(names[f].begin(), names[f].end(), '\t', '_');
      ++s.renamed_images;
    }
    if (!seen_names.insert(names[f]).second) {
      return FrameError(f, "the image name '" + names[f] + "' is also another frame's");
    }
  }

  // Frames with a lens: COLMAP's RADIAL (SIMPLE_RADIAL when k2 = 0), f, cx,
  // cy, k1, k2 with ρ in focal lengths about the principal point: one focal
  // length, the geometric mean of fx and fy, and k1, k2 converted to it
  // (ToFocalNormalized). Exact when fx = fy and the lens's centre is the
  // principal point; max_lens_mismatch_px says how far from that the model is.
  std::vector<RadialDistortion> radial(F);
  std::vector<char> has_lens(F, 0);
  for (FrameIndex f = 0; f < F && lenses != nullptr; ++f) {
    const RadialDistortion& lens = (*lenses)[f];
    if (lens.IsIdentity()) continue;
    has_lens[f] = 1;
    const double focal = std::sqrt(written_K[f](0, 0) * written_K[f](1, 1));
    ToFocalNormalized(lens, focal, &radial[f].k1, &radial[f].k2);
    radial[f].centre = Vec2(written_K[f](0, 2), written_K[f](1, 2));
    radial[f].unit = focal;
  }
  // A point through camera f as written: COLMAP's projection.
  auto project = [&](FrameIndex f, const Vec3& X) -> Vec2 {
    const Vec3 x = written_K[f] * (R[f] * X + t[f]);
    const Vec2 pinhole = x.head<2>() / x(2);
    if (!has_lens[f]) return pinhole;
    const Vec3 c = R[f] * X + t[f];
    const double focal = radial[f].unit;
    return Distort(radial[f], radial[f].centre + focal * c.head<2>() / c(2));
  };

  // The model, size and parameters of each frame's camera, as written.
  std::vector<std::string> camera_line(F);
  for (FrameIndex f = 0; f < F; ++f) {
    const Mat3& k = written_K[f];
    const FrameInfo& info = tracks.frame_info(f);
    int width = info.width, height = info.height;
    if (width <= 0 || height <= 0) {
      double max_x = -1.0, max_y = -1.0;
      for (const Observation& o : tracks.frame_observations(f)) {
        max_x = std::max(max_x, o.x + kPixelCentreShift);
        max_y = std::max(max_y, o.y + kPixelCentreShift);
      }
      if (tracks.frame_size(f) == 0) {
        max_x = std::round(2.0 * (k(0, 2) + kPixelCentreShift)) - 1.0;
        max_y = std::round(2.0 * (k(1, 2) + kPixelCentreShift)) - 1.0;
      }
      if (width <= 0) width = SizeFor(max_x);
      if (height <= 0) height = SizeFor(max_y);
    }
    std::vector<double> params = {k(0, 0), k(1, 1), k(0, 2) + kPixelCentreShift,
                                  k(1, 2) + kPixelCentreShift};
    const char* model = "PINHOLE";
    if (has_lens[f]) {
      params = {radial[f].unit, k(0, 2) + kPixelCentreShift, k(1, 2) + kPixelCentreShift, radial[f].k1};
      model = "SIMPLE_RADIAL";
      if (radial[f].k2 != 0.0) {
        params.push_back(radial[f].k2);
        model = "RADIAL";
      }
      ++s.radial_cameras;
    }
    camera_line[f] = std::string(model) + " " + std::to_string(width) + " " + std::to_string(height);
    for (double v : params) {
      camera_line[f] += ' ';
      Append(&camera_line[f], v);
    }
  }

  // Ids: the input's, where it had them (a COLMAP model or database), so that
  // the model lines up with the images and the database it came from.
  // IMAGE_ID is the frame's label when every label is positive and distinct,
  // else f + 1. Frames of one input camera (FrameInfo::camera_id) whose
  // cameras came out identical are one CAMERA_ID, that camera's; any other
  // frame gets a camera of its own, numbered after the input's.
  std::vector<std::int64_t> image_id(F);
  {
    std::set<std::int64_t> labels;
    bool use_labels = true;
    for (FrameIndex f = 0; f < F; ++f) {
      const std::int64_t label = tracks.frame_info(f).label;
      use_labels = use_labels && label >= 1 && label < 2147483647 && labels.insert(label).second;
    }
    for (FrameIndex f = 0; f < F; ++f) image_id[f] = use_labels ? tracks.frame_info(f).label : f + 1;
  }
  std::vector<std::int64_t> camera_id(F, -1);
  {
    std::map<std::int64_t, std::vector<FrameIndex>> by_input_camera;
    std::int64_t next = 1;
    for (FrameIndex f = 0; f < F; ++f) {
      const std::int64_t id = tracks.frame_info(f).camera_id;
      if (id >= 1) {
        by_input_camera[id].push_back(f);
        next = std::max(next, id + 1);
      }
    }
    for (const auto& [id, frames] : by_input_camera) {
      bool identical = true;
      for (FrameIndex f : frames) identical = identical && camera_line[f] == camera_line[frames[0]];
      if (!identical) continue;
      for (FrameIndex f : frames) camera_id[f] = id;
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (camera_id[f] < 0) camera_id[f] = next++;
    }
  }
  std::map<std::int64_t, FrameIndex> camera_of_id;
  for (FrameIndex f = 0; f < F; ++f) camera_of_id.emplace(camera_id[f], f);
  s.cameras = static_cast<int>(camera_of_id.size());
  std::string cameras_txt =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: " + std::to_string(camera_of_id.size()) + "\n";
  for (const auto& [id, f] : camera_of_id) {
    cameras_txt += std::to_string(id) + " " + camera_line[f] + "\n";
  }

  std::vector<bool> has_point(points.cols());
  std::int64_t num_points = 0;
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    has_point[j] = points.col(j).allFinite();
    num_points += has_point[j] ? 1 : 0;
  }

  std::string images_txt =
      "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      "# Number of images: " + std::to_string(F) + "\n";
  for (FrameIndex f = 0; f < F; ++f) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(R[f]).normalized();
    images_txt += std::to_string(image_id[f]);
    for (double v : {q.w(), q.x(), q.y(), q.z(), t[f](0), t[f](1), t[f](2)}) {
      images_txt += ' ';
      Append(&images_txt, v);
    }
    images_txt += ' ' + std::to_string(camera_id[f]) + ' ' + names[f] + '\n';
    bool first = true;
    for (const Observation& o : tracks.frame_observations(f)) {
      if (!first) images_txt += ' ';
      first = false;
      Append(&images_txt, o.x + kPixelCentreShift);
      images_txt += ' ';
      Append(&images_txt, o.y + kPixelCentreShift);
      images_txt += ' ';
      images_txt += has_point[o.track] ? std::to_string(o.track + 1) : "-1";
      ++s.observations;
      if (!has_point[o.track]) ++s.untriangulated_observations;
    }
    images_txt += '\n';
  }

  std::string points_txt =
      "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      "# Number of points: " + std::to_string(num_points) + "\n";
  const Observation* all = tracks.observations().data();
  for (TrackIndex j = 0; j < tracks.num_tracks(); ++j) {
    if (!has_point[j]) continue;
    const Vec3 X = points.col(j);
    double sum = 0.0;
    for (std::int32_t k : tracks.track_observations(j)) {
      const Observation& o = tracks.observation(k);
      const Vec2 x = project(o.frame, X);
      sum += (x - Vec2(o.x, o.y)).norm();
      if (has_lens[o.frame]) {
        // psfm's model of the same observation: its lens on its pinhole image.
        const Vec3 u = K[o.frame] * (R[o.frame] * X + t[o.frame]);
        const double mismatch = (Distort((*lenses)[o.frame], u.head<2>() / u(2)) - x).norm();
        if (std::isfinite(mismatch)) s.max_lens_mismatch_px = std::max(s.max_lens_mismatch_px, mismatch);
      }
    }
    const double error = sum / std::max(1, tracks.track_length(j));
    points_txt += std::to_string(j + 1);
    for (double v : {X(0), X(1), X(2)}) {
      points_txt += ' ';
      Append(&points_txt, v);
    }
    points_txt += " 128 128 128 ";
    Append(&points_txt, std::isfinite(error) ? error : -1.0);
    for (std::int32_t k : tracks.track_observations(j)) {
      const Observation& o = tracks.observation(k);
      const std::ptrdiff_t index = (all + k) - tracks.frame_observations(o.frame).data();
      points_txt += ' ' + std::to_string(image_id[o.frame]) + ' ' + std::to_string(index);
    }
    points_txt += '\n';
  }
  s.images = F;
  s.points = num_points;

  std::error_code error;
  fs::create_directories(fs::path(dir), error);
  if (error || !fs::is_directory(fs::path(dir), error)) {
    return Status::IoError(LocatedMessage(dir, 0, "cannot create the folder: " + error.message()));
  }
  const std::pair<const char*, const std::string*> files[] = {
      {"cameras.txt", &cameras_txt}, {"images.txt", &images_txt}, {"points3D.txt", &points_txt}};
  for (const auto& [name, text] : files) {
    if (Status st = WriteStringToFile((fs::path(dir) / name).string(), *text); !st.ok()) return st;
  }
  if (summary) *summary = s;
  return Status::Ok();
}

}  // namespace psfm::io
