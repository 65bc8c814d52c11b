// Camera matrices as text, the form of ../shared/data/oxford_house/house_cameras.txt:
//   # comments (whole lines, or the rest of a line after '#')
//   m11 m12 m13 m14        <- camera 0, row 1
//   m21 m22 m23 m24
//   m31 m32 m33 m34
//   ...                    <- camera 1, ...
// one 3x4 matrix per frame, frames in order; blanks or commas separate values.
// Also read: Middlebury's multi-view stereo calibration (templeR_par.txt): a
// line with the number of cameras, then "NAME k11 … k33 r11 … r33 t1 t2 t3"
// per camera, P = K [R | t], in the file's order.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm::io {

// InvalidInput naming file:line on a row without exactly 4 values, a token that
// is not a number, a non-finite value, a matrix cut short at the end, or no
// camera at all.
Result<Cameras> ParseCameras(std::string_view text, const std::string& source);
Result<Cameras> ReadCameras(const std::string& path);
// The image names of a file that gives them (Middlebury's), in the file's
// order; empty for the plain format, whose cameras are numbered by frame.
Result<std::vector<std::string>> ReadCameraNames(const std::string& path);

// The comment (any number of lines) goes first, each line behind "# "; values
// in their shortest round-trip form, so that reading the text back gives the
// same doubles. Non-finite entries are written (nan, inf) but refused on reading.
std::string FormatCameras(const Cameras& cameras, const std::string& comment = "");
Status WriteCameras(const std::string& path, const Cameras& cameras,
                    const std::string& comment = "");

}  // namespace psfm::io
