// libFuzzer target: the camera-matrix reader (io/cameras_format.h), plain and
// Middlebury. Whatever it accepts must be finite.
#include <cmath>

#include "fuzz_support.h"
#include "psfm/io/cameras_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const psfm::Result<psfm::Cameras> cameras =
      psfm::io::ParseCameras(psfm::fuzz::AsText(data, size), "fuzz_cameras.txt");
  if (!cameras.ok()) return 0;
  if (cameras->empty()) __builtin_trap();
  for (const auto& P : *cameras) {
    if (!P.allFinite()) __builtin_trap();
  }
  return 0;
}
