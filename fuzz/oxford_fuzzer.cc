// libFuzzer target: the Oxford readers (io/oxford_format.h). The input holds the
// matches file, then one corners file per view, separated by "@@@" lines; it is
// also read whole as a P file and as a p3d file.
#include <string>

#include "fuzz_support.h"
#include "psfm/io/oxford_format.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = psfm::fuzz::AsText(data, size);
  (void)psfm::io::ParseOxfordCamera(text, "fuzz.P");
  (void)psfm::io::ParseOxfordPoints(text, "fuzz.p3d");
  const std::vector<std::string_view> files = psfm::fuzz::SplitFiles(text);
  const psfm::Result<psfm::io::OxfordMatches> matches =
      psfm::io::ParseOxfordMatches(files[0], "fuzz.nview-corners");
  if (!matches.ok()) return 0;
  std::vector<psfm::io::OxfordCorners> views;
  for (std::size_t i = 1; i < files.size(); ++i) {
    psfm::Result<psfm::io::OxfordCorners> corners =
        psfm::io::ParseOxfordCorners(files[i], "fuzz." + std::to_string(i - 1) + ".corners");
    if (!corners.ok()) return 0;
    views.push_back(std::move(*corners));
  }
  psfm::fuzz::ValidateBothWays(psfm::io::AssembleOxford(*matches, views, "fuzz.nview-corners"));
  return 0;
}
