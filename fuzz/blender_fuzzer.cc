// libFuzzer target: the Blender track reader (io/blender_format.h), then validation.
#include "fuzz_support.h"
#include "psfm/io/blender_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  psfm::fuzz::ValidateBothWays(psfm::io::ParseBlender(psfm::fuzz::AsText(data, size), "fuzz.txt"));
  return 0;
}
