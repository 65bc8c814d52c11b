// The track text Blender's motion tracker exports for OpenCV contrib's sfm
// module (../shared/data/blender_tracks, docs/formats.md): one line per track,
// an "x y" pair per frame, "-1 -1" where the track is not seen:
//   792.80 84.80 791.74 83.65 -1.00 -1.00 ...
// Rows may be ragged: a short row is missing in the frames it does not reach,
// and the number of frames is that of the longest row. Coordinates are taken
// as given (pixels). Frame f has label f; the track of the k-th content line
// has label k. '#' lines and blank lines are skipped.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"

namespace psfm::io {

Result<RawTracks> ParseBlender(std::string_view text, const std::string& source);
Result<RawTracks> ReadBlender(const std::string& path);

// One line per track in track order, every frame written (so the frame count
// survives), shortest round-trip decimals. Track labels are not kept: reading
// back numbers the tracks 0, 1, ... An observation at exactly (-1, -1) would
// read back as missing, so it fails with Unsupported instead.
Result<std::string> FormatBlender(const Tracks& tracks);
Status WriteBlender(const std::string& path, const Tracks& tracks);

}  // namespace psfm::io
