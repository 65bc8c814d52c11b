// libFuzzer target: the BAL reader (io/bal_format.h), text or bzip2, then
// validation.
#include "fuzz_support.h"
#include "psfm/io/bal_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  psfm::fuzz::ValidateBothWays(psfm::io::ParseBal(psfm::fuzz::AsText(data, size), "fuzz.txt"));
  return 0;
}
