// psfm's own track text (docs/formats.md, "psfm native"): sparse, one
// observation a line, with the frame metadata the other formats lose.
//   psfm-tracks 1
//   frames 3
//   frame 0 17 1280 720 left camera/img 0017.png     <- INDEX LABEL WIDTH HEIGHT [NAME]
//   0 42 639.5 359.25                                <- FRAME TRACK X Y
// Frames without a `frame` line have label = index, no name, unknown size.
// Track = the track's label (any int64). '#' lines and blank lines are skipped.
// Observations cite their own line.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"

namespace psfm::io {

inline constexpr std::string_view kPsfmTracksMagic = "psfm-tracks";
inline constexpr int kPsfmTracksVersion = 1;

Result<RawTracks> ParsePsfm(std::string_view text, const std::string& source);
Result<RawTracks> ReadPsfm(const std::string& path);

// Every frame gets a `frame` line; observations in (frame, track) order,
// shortest round-trip decimals, so that reading back and validating gives the
// same observations, frame infos and track labels (labels must be distinct, as
// ValidateTracks makes them; tracks come back in label order).
std::string FormatPsfm(const Tracks& tracks);
Status WritePsfm(const std::string& path, const Tracks& tracks);

}  // namespace psfm::io
