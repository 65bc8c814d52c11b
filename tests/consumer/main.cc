// Links psfm::psfm from the installed tree and uses the public API end to end:
// a measurement matrix in, validated tracks out.
#include <iostream>

#include "psfm/core/validation.h"
#include "psfm/io/matrix_format.h"

int main() {
  const char* text = "# two frames, three tracks\n2 3\n1 2 3\n4 5 6\n7 8 nan\n9 10 nan\n";
  psfm::Result<psfm::RawTracks> raw = psfm::io::ParseMatrix(text, "inline");
  if (!raw.ok()) {
    std::cerr << raw.status().ToString() << "\n";
    return 1;
  }
  psfm::ValidationSummary summary;
  psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, &summary);
  if (!tracks.ok() || tracks->num_tracks() != 2 || summary.dropped_tracks != 1) {
    std::cerr << "unexpected validation result\n";
    return 1;
  }
  std::cout << "consumer ok: " << summary.BriefReport() << "\n";
  return 0;
}
