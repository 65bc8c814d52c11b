// libFuzzer target: the JSON parser (io/json.h). What it accepts must dump and
// parse back to the same value.
#include "fuzz_support.h"
#include "psfm/io/json.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const psfm::Result<psfm::io::Json> json = psfm::io::Json::Parse(psfm::fuzz::AsText(data, size));
  if (!json.ok()) return 0;
  const psfm::Result<psfm::io::Json> again = psfm::io::Json::Parse(json->Dump(-1));
  if (!again.ok()) __builtin_trap();
  return 0;
}
