// libFuzzer target: the COLMAP database reader (io/colmap_database.h), on the
// bytes of a database file, both ways of joining conflicting matches.
#include "fuzz_support.h"
#include "psfm/io/colmap_database.h"
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const auto conflicts : {psfm::io::ColmapDatabaseOptions::Conflicts::kSplit,
                               psfm::io::ColmapDatabaseOptions::Conflicts::kDrop}) {
    psfm::io::ColmapDatabaseOptions options;
    options.conflicts = conflicts;
    psfm::fuzz::ValidateBothWays(
        psfm::io::ParseColmapDatabase(psfm::fuzz::AsText(data, size), "fuzz", options));
  }
  return 0;
}
