// libFuzzer target: the psfm-tracks reader (io/psfm_format.h), then validation.
#include "fuzz_support.h"
#include "psfm/io/psfm_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  psfm::fuzz::ValidateBothWays(psfm::io::ParsePsfm(psfm::fuzz::AsText(data, size), "fuzz.tracks"));
  return 0;
}
