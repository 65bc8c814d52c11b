// COLMAP's camera models as both COLMAP readers (the text model and the
// database) turn them into psfm's: K in psfm's pixel convention and, for the
// radial models, the frame's lens.
#pragma once

#include <optional>
#include <string>

#include "psfm/core/lens.h"
#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm::io::colmap {

// COLMAP's pixel centres are at half-integers, psfm's at integers.
constexpr double kPixelCentreShift = 0.5;

struct CameraModel {
  int id;  // COLMAP's model id (the database's cameras.model)
  const char* name;
  int num_params;
  // Positions of fx, fy, cx, cy in PARAMS; fx == fy for one focal length.
  int fx, fy, cx, cy;
};

// The models psfm reads; nullptr for any other.
const CameraModel* FindCameraModel(const std::string& name);
const CameraModel* FindCameraModel(int id);
// "SIMPLE_PINHOLE, PINHOLE, …", for messages.
std::string SupportedModels();

struct Camera {
  // SIMPLE_RADIAL and RADIAL: the lens (core/lens.h: about the principal
  // point, ρ in focal lengths), which the observations are seen through.
  std::optional<RadialDistortion> lens;
  int width = 0, height = 0;
  Mat3 K;  // in psfm's pixel convention
};

// From a model and its num_params parameters; the message of a failure says
// what is wrong with them (the caller adds where).
Result<Camera> MakeCamera(const CameraModel& model, int width, int height, const double* params);

}  // namespace psfm::io::colmap
