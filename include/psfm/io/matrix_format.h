// The measurement-matrix text of the factorization literature
// (../shared/data/*/*.measurements.txt, docs/formats.md):
//   # comments
//   F N
//   2F rows of N values: x of frame 0, y of frame 0, x of frame 1, ...
// `nan` marks a missing observation, in x and y together. Blanks or commas
// separate values. Frame f has label f, track (column) j has label j.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"

namespace psfm::io {

Result<RawTracks> ParseMatrix(std::string_view text, const std::string& source);
Result<RawTracks> ReadMatrix(const std::string& path);

// The same, from a matrix in memory (2F x N; the Python package's input):
// what ParseMatrix gives for a file holding these values, except that
// observations have no line. InvalidInput, citing `source` and the frame and
// track, when x and y are not missing together; UsageError on an odd number of
// rows or an empty matrix.
Result<RawTracks> RawTracksFromMeasurementMatrix(const MatX& W, const std::string& source);

// Shortest round-trip decimal form of every value: reading it back gives the
// same doubles.
std::string FormatMatrix(const Tracks& tracks);
Status WriteMatrix(const std::string& path, const Tracks& tracks);

}  // namespace psfm::io
