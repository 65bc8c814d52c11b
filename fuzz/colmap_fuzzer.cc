// libFuzzer target: the COLMAP text-model reader (io/colmap_format.h). The
// input holds cameras.txt, images.txt and points3D.txt separated by "@@@" lines.
#include "fuzz_support.h"
#include "psfm/io/colmap_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string_view> files = psfm::fuzz::SplitFiles(psfm::fuzz::AsText(data, size));
  files.resize(3);  // missing files read as empty
  psfm::fuzz::ValidateBothWays(psfm::io::ParseColmap(files[0], files[1], files[2], "fuzz"));
  return 0;
}
