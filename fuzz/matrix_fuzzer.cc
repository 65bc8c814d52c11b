// libFuzzer target: the measurement-matrix reader (io/matrix_format.h), then validation.
#include "fuzz_support.h"
#include "psfm/io/matrix_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  psfm::fuzz::ValidateBothWays(psfm::io::ParseMatrix(psfm::fuzz::AsText(data, size), "fuzz.txt"));
  return 0;
}
