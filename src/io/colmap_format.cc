#include "psfm/io/colmap_format.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <unordered_map>

#include <Eigen/Geometry>

#include "colmap_cameras.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

namespace fs = std::filesystem;

using colmap::kPixelCentreShift;
using ColmapCamera = colmap::Camera;

struct ColmapPoint2D {
  double x = 0.0, y = 0.0;
  std::int64_t point3d_id = -1;
};

struct ColmapImage {
  std::int64_t id = 0;
  Mat3 R;
  Vec3 t;
  std::int64_t camera_id = 0;
  std::string name;
  std::int32_t line = 0;         // of the header
  std::int32_t points_line = 0;  // of POINTS2D
  std::vector<ColmapPoint2D> points;
};

struct ColmapPoint3D {
  std::int64_t id = 0;
  Vec3 X;
  std::int32_t line = 0;
  std::vector<std::pair<std::int64_t, std::int64_t>> track;  // (IMAGE_ID, POINT2D_IDX)
};

Status Invalid(const std::string& source, long long line, const std::string& what) {
  return Status::InvalidInput(LocatedMessage(source, line, what));
}

// Parses fields[begin..end) as numbers into `values`.
Status ParseNumbers(const std::vector<std::string_view>& fields, std::size_t begin, std::size_t end,
                    const std::string& source, long long line, double* values) {
  for (std::size_t i = begin; i < end; ++i) {
    if (!ParseDouble(fields[i], &values[i - begin])) {
      return Invalid(source, line, "field " + std::to_string(i + 1) + ": not a number: " +
                                       Quote(fields[i]));
    }
  }
  return Status::Ok();
}

Status ParseId(std::string_view field, const std::string& source, long long line, const char* what,
               std::int64_t* id) {
  if (!ParseInt64(field, id)) {
    return Invalid(source, line, std::string("expected an integer ") + what + ", found " + Quote(field));
  }
  return Status::Ok();
}

Status ParseCameras(std::string_view text, const std::string& source,
                    std::unordered_map<std::int64_t, ColmapCamera>* cameras) {
  LineCursor cursor(text);
  std::string_view line;
  while (cursor.NextContent(&line)) {
    const long long n = cursor.line_number();
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() < 4) {
      return Invalid(source, n, "expected 'CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]', found " +
                                    std::to_string(fields.size()) + " fields");
    }
    std::int64_t id = 0;
    if (Status s = ParseId(fields[0], source, n, "CAMERA_ID", &id); !s.ok()) return s;
    const colmap::CameraModel* model = colmap::FindCameraModel(std::string(fields[1]));
    if (!model) {
      return Status::Unsupported(LocatedMessage(
          source, n, "camera model " + Quote(fields[1]) + " is not supported (supported: " +
                         colmap::SupportedModels() + ")"));
    }
    int width = 0, height = 0;
    if (!ParseInt(fields[2], &width) || !ParseInt(fields[3], &height) || width <= 0 ||
        height <= 0) {
      return Invalid(source, n, "expected a positive integer WIDTH and HEIGHT, found " +
                                    Quote(fields[2]) + " " + Quote(fields[3]));
    }
    if (fields.size() != 4 + static_cast<std::size_t>(model->num_params)) {
      return Invalid(source, n, std::string(model->name) + " takes " +
                                    std::to_string(model->num_params) + " parameters, found " +
                                    std::to_string(fields.size() - 4));
    }
    double params[12];
    if (Status s = ParseNumbers(fields, 4, fields.size(), source, n, params); !s.ok()) return s;
    Result<ColmapCamera> camera = colmap::MakeCamera(*model, width, height, params);
    if (!camera.ok()) return Invalid(source, n, camera.status().message());
    if (!cameras->emplace(id, *camera).second) {
      return Invalid(source, n, "CAMERA_ID " + std::to_string(id) + " appears twice");
    }
  }
  return Status::Ok();
}

Status ParseImages(std::string_view text, const std::string& source,
                   std::vector<ColmapImage>* images) {
  LineCursor cursor(text);
  std::string_view line;
  while (cursor.NextContent(&line)) {
    const long long n = cursor.line_number();
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() < 10) {
      return Invalid(source, n,
                     "expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME', found " +
                         std::to_string(fields.size()) + " fields");
    }
    ColmapImage image;
    image.line = static_cast<std::int32_t>(n);
    if (Status s = ParseId(fields[0], source, n, "IMAGE_ID", &image.id); !s.ok()) return s;
    double pose[7];
    if (Status s = ParseNumbers(fields, 1, 8, source, n, pose); !s.ok()) return s;
    const Eigen::Quaterniond q(pose[0], pose[1], pose[2], pose[3]);
    if (!(q.norm() > 0.0) || !std::isfinite(q.norm()) ||
        !Vec3(pose[4], pose[5], pose[6]).allFinite()) {
      return Invalid(source, n, "the pose needs a finite non-zero quaternion and a finite translation");
    }
    image.R = q.normalized().toRotationMatrix();
    image.t = Vec3(pose[4], pose[5], pose[6]);
    if (Status s = ParseId(fields[8], source, n, "CAMERA_ID", &image.camera_id); !s.ok()) return s;
    // The name is the rest of the line, blanks inside included.
    image.name = std::string(Trim(line.substr(static_cast<std::size_t>(fields[9].data() - line.data()))));

    // The POINTS2D line follows at once and is empty for an image without points.
    std::string_view points_line;
    if (!cursor.Next(&points_line)) {
      return Invalid(source, n, "image " + std::to_string(image.id) +
                                    ": the file ends before its POINTS2D line");
    }
    const long long pn = cursor.line_number();
    image.points_line = static_cast<std::int32_t>(pn);
    const std::vector<std::string_view> triples = SplitFields(points_line);
    if (triples.size() % 3 != 0) {
      return Invalid(source, pn, "expected POINTS2D as 'X Y POINT3D_ID' triples, found " +
                                     std::to_string(triples.size()) + " fields");
    }
    image.points.resize(triples.size() / 3);
    for (std::size_t k = 0; k < image.points.size(); ++k) {
      ColmapPoint2D& p = image.points[k];
      double xy[2];
      if (Status s = ParseNumbers(triples, 3 * k, 3 * k + 2, source, pn, xy); !s.ok()) return s;
      if (Status s = ParseId(triples[3 * k + 2], source, pn, "POINT3D_ID", &p.point3d_id); !s.ok()) {
        return s;
      }
      if (p.point3d_id < -1) {
        return Invalid(source, pn, "2D point " + std::to_string(k) + ": POINT3D_ID " +
                                       std::to_string(p.point3d_id) + " (-1 = none)");
      }
      p.x = xy[0] - kPixelCentreShift;
      p.y = xy[1] - kPixelCentreShift;
    }
    images->push_back(std::move(image));
  }
  return Status::Ok();
}

Status ParsePoints3D(std::string_view text, const std::string& source,
                     std::vector<ColmapPoint3D>* points) {
  LineCursor cursor(text);
  std::string_view line;
  while (cursor.NextContent(&line)) {
    const long long n = cursor.line_number();
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() < 8 || fields.size() % 2 != 0) {
      return Invalid(source, n,
                     "expected 'POINT3D_ID X Y Z R G B ERROR' and (IMAGE_ID, POINT2D_IDX) pairs, "
                     "found " + std::to_string(fields.size()) + " fields");
    }
    ColmapPoint3D point;
    point.line = static_cast<std::int32_t>(n);
    if (Status s = ParseId(fields[0], source, n, "POINT3D_ID", &point.id); !s.ok()) return s;
    if (point.id < 0) return Invalid(source, n, "negative POINT3D_ID " + std::to_string(point.id));
    double values[7];  // X Y Z R G B ERROR: colour and error are checked, not kept
    if (Status s = ParseNumbers(fields, 1, 8, source, n, values); !s.ok()) return s;
    point.X = Vec3(values[0], values[1], values[2]);
    point.track.resize((fields.size() - 8) / 2);
    for (std::size_t k = 0; k < point.track.size(); ++k) {
      auto& [image_id, index] = point.track[k];
      if (Status s = ParseId(fields[8 + 2 * k], source, n, "IMAGE_ID", &image_id); !s.ok()) return s;
      if (Status s = ParseId(fields[9 + 2 * k], source, n, "POINT2D_IDX", &index); !s.ok()) return s;
    }
    points->push_back(std::move(point));
  }
  return Status::Ok();
}

}  // namespace

Result<RawTracks> ParseColmap(std::string_view cameras_txt, std::string_view images_txt,
                              std::string_view points3d_txt, const std::string& folder) {
  const std::string cameras_source = (fs::path(folder) / "cameras.txt").string();
  const std::string images_source = (fs::path(folder) / "images.txt").string();
  const std::string points_source = (fs::path(folder) / "points3D.txt").string();

  std::unordered_map<std::int64_t, ColmapCamera> cameras;
  if (Status s = ParseCameras(cameras_txt, cameras_source, &cameras); !s.ok()) return s;
  std::vector<ColmapImage> images;
  if (Status s = ParseImages(images_txt, images_source, &images); !s.ok()) return s;
  std::vector<ColmapPoint3D> points;
  if (Status s = ParsePoints3D(points3d_txt, points_source, &points); !s.ok()) return s;
  if (images.empty()) return Invalid(images_source, 0, "no images");

  std::stable_sort(images.begin(), images.end(),
                   [](const ColmapImage& a, const ColmapImage& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < images.size(); ++i) {
    if (images[i].id == images[i - 1].id) {
      return Invalid(images_source, std::max(images[i].line, images[i - 1].line),
                     "IMAGE_ID " + std::to_string(images[i].id) + " appears twice (also line " +
                         std::to_string(std::min(images[i].line, images[i - 1].line)) + ")");
    }
  }
  std::unordered_map<std::int64_t, std::size_t> image_index;
  for (std::size_t i = 0; i < images.size(); ++i) image_index.emplace(images[i].id, i);

  // How many 2D points refer to each 3D point, to hold the TRACK lists against.
  std::unordered_map<std::int64_t, std::size_t> point_index;
  for (std::size_t j = 0; j < points.size(); ++j) {
    if (!point_index.emplace(points[j].id, j).second) {
      return Invalid(points_source, points[j].line,
                     "POINT3D_ID " + std::to_string(points[j].id) + " appears twice");
    }
  }
  std::vector<std::size_t> references(points.size(), 0);

  RawTracks raw;
  raw.source = images_source;
  raw.format = "colmap";
  raw.frames.resize(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const ColmapImage& image = images[i];
    const auto camera = cameras.find(image.camera_id);
    if (camera == cameras.end()) {
      return Invalid(images_source, image.line,
                     "image " + std::to_string(image.id) + ": CAMERA_ID " +
                         std::to_string(image.camera_id) + " is not in " + cameras_source);
    }
    FrameInfo& frame = raw.frames[i];
    frame.label = image.id;
    frame.name = image.name;
    frame.width = camera->second.width;
    frame.height = camera->second.height;
    frame.lens = camera->second.lens;
    frame.camera_id = image.camera_id;
    Mat34 Rt;
    Rt << image.R, image.t;
    raw.ground_truth.cameras.push_back(camera->second.K * Rt);

    for (std::size_t k = 0; k < image.points.size(); ++k) {
      const ColmapPoint2D& p = image.points[k];
      if (p.point3d_id == -1) continue;
      const auto point = point_index.find(p.point3d_id);
      if (point == point_index.end()) {
        return Invalid(images_source, image.points_line,
                       "image " + std::to_string(image.id) + ", 2D point " + std::to_string(k) +
                           ": POINT3D_ID " + std::to_string(p.point3d_id) + " is not in " +
                           points_source);
      }
      ++references[point->second];
      raw.observations.push_back(
          {p.x, p.y, p.point3d_id, static_cast<std::int32_t>(i), image.points_line});
    }
  }

  for (std::size_t j = 0; j < points.size(); ++j) {
    const ColmapPoint3D& point = points[j];
    for (const auto& [image_id, index] : point.track) {
      const auto image = image_index.find(image_id);
      std::string problem;
      if (image == image_index.end()) {
        problem = "IMAGE_ID " + std::to_string(image_id) + " is not in " + images_source;
      } else if (index < 0 || index >= static_cast<std::int64_t>(images[image->second].points.size())) {
        problem = "image " + std::to_string(image_id) + " has no 2D point " + std::to_string(index);
      } else if (images[image->second].points[index].point3d_id != point.id) {
        problem = "2D point " + std::to_string(index) + " of image " + std::to_string(image_id) +
                  " refers to POINT3D_ID " +
                  std::to_string(images[image->second].points[index].point3d_id);
      }
      if (!problem.empty()) {
        return Invalid(points_source, point.line,
                       "track of point " + std::to_string(point.id) + ": " + problem);
      }
    }
    if (point.track.size() != references[j]) {
      return Invalid(points_source, point.line,
                     "track of point " + std::to_string(point.id) + " lists " +
                         std::to_string(point.track.size()) + " 2D points, " + images_source +
                         " has " + std::to_string(references[j]) + " referring to it");
    }
  }

  raw.ground_truth.points.resize(3, static_cast<Eigen::Index>(points.size()));
  raw.ground_truth.point_labels.reserve(points.size());
  for (std::size_t j = 0; j < points.size(); ++j) {
    raw.ground_truth.points.col(static_cast<Eigen::Index>(j)) = points[j].X;
    raw.ground_truth.point_labels.push_back(points[j].id);
  }
  return raw;
}

Result<RawTracks> ReadColmap(const std::string& path) {
  fs::path folder(path);
  std::error_code error;
  if (!fs::exists(folder, error)) {
    return Status::IoError(LocatedMessage(path, 0, "cannot open: no such file or folder"));
  }
  if (!fs::is_directory(folder, error)) {
    const std::string name = folder.filename().string();
    if (name != "cameras.txt" && name != "images.txt" && name != "points3D.txt") {
      return Status::InvalidInput(LocatedMessage(
          path, 0, "a COLMAP model is a folder holding cameras.txt, images.txt and points3D.txt"));
    }
    folder = folder.parent_path();
  }
  std::string texts[3];
  const char* names[3] = {"cameras.txt", "images.txt", "points3D.txt"};
  for (int i = 0; i < 3; ++i) {
    Result<std::string> text = ReadFileToString((folder / names[i]).string());
    if (!text.ok()) return text.status();
    texts[i] = std::move(*text);
  }
  return ParseColmap(texts[0], texts[1], texts[2], folder.string());
}

}  // namespace psfm::io
