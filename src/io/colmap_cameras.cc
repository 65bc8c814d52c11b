#include "colmap_cameras.h"

#include <cmath>

namespace psfm::io::colmap {
namespace {

constexpr CameraModel kCameraModels[] = {
    {0, "SIMPLE_PINHOLE", 3, 0, 0, 1, 2}, {1, "PINHOLE", 4, 0, 1, 2, 3},
    {2, "SIMPLE_RADIAL", 4, 0, 0, 1, 2},  {3, "RADIAL", 5, 0, 0, 1, 2},
    {4, "OPENCV", 8, 0, 1, 2, 3},         {6, "FULL_OPENCV", 12, 0, 1, 2, 3},
};

}  // namespace

const CameraModel* FindCameraModel(const std::string& name) {
  for (const CameraModel& m : kCameraModels) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

const CameraModel* FindCameraModel(int id) {
  for (const CameraModel& m : kCameraModels) {
    if (id == m.id) return &m;
  }
  return nullptr;
}

std::string SupportedModels() {
  std::string out;
  for (const CameraModel& m : kCameraModels) out += (out.empty() ? "" : ", ") + std::string(m.name);
  return out;
}

Result<Camera> MakeCamera(const CameraModel& model, int width, int height, const double* params) {
  if (width <= 0 || height <= 0) {
    return Status::InvalidInput("expected a positive WIDTH and HEIGHT, found " +
                                std::to_string(width) + " " + std::to_string(height));
  }
  Camera camera;
  camera.width = width;
  camera.height = height;
  camera.K << params[model.fx], 0.0, params[model.cx] - kPixelCentreShift,  //
      0.0, params[model.fy], params[model.cy] - kPixelCentreShift,          //
      0.0, 0.0, 1.0;
  if (!camera.K.allFinite()) return Status::InvalidInput("camera parameters must be finite");
  const std::string name = model.name;
  if (name == "SIMPLE_RADIAL" || name == "RADIAL") {
    RadialDistortion lens;
    lens.centre = Vec2(camera.K(0, 2), camera.K(1, 2));
    lens.unit = std::abs(params[0]);
    lens.k1 = params[3];
    lens.k2 = name == "RADIAL" ? params[4] : 0.0;
    if (!std::isfinite(lens.k1) || !std::isfinite(lens.k2)) {
      return Status::InvalidInput("camera parameters must be finite");
    }
    if (!(lens.unit > 0.0)) return Status::InvalidInput("the focal length must not be 0");
    if (!lens.IsIdentity()) camera.lens = lens;
  }
  return camera;
}

}  // namespace psfm::io::colmap
