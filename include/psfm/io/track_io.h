// One entry point for every track format psfm reads (docs/formats.md): by
// name, or recognised from the content of the file.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/enum_names.h"
#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/io/colmap_database.h"

namespace psfm::io {

enum class TrackFormat { kAuto, kMatrix, kOxford, kBal, kBlender, kColmap, kColmapDb, kPsfm };

// "auto", "matrix", "oxford", "bal", "blender", "colmap", "colmap-db", "psfm".
const char* ToString(TrackFormat format);
// The inverse of ToString; false (and *format untouched) for any other name.
bool ParseTrackFormat(std::string_view name, TrackFormat* format);
// "auto, matrix, oxford, bal, blender, colmap, colmap-db, psfm", for usage messages.
std::string TrackFormatNames();

// Looks at the content (the first MiB of a file, or a folder's files):
//   a folder holding images.txt, or one of COLMAP's three files   -> colmap
//   SQLite's header "SQLite format 3"                             -> colmap-db
//   bzip2 magic "BZh", or a line "ncams npoints nobs" then "cam pt x y" lines -> bal
//   first line "psfm-tracks ..."                                  -> psfm
//   a line "F N", then rows of N numbers (2F of them)             -> matrix
//   lines of '*' or corner indices, the same number a line, named
//     "...nview-corners" with the first view's corners file beside -> oxford
//   rows of "x y" number pairs with a "-1 -1" or of different lengths, when
//     none of the above fits                                       -> blender
// Fails, naming the candidates and asking for an explicit format, when the
// content fits none or more than one.
Result<TrackFormat> DetectTrackFormat(const std::string& path);

// What some readers can be told; the others ignore it.
struct TrackReadOptions {
  ColmapDatabaseOptions colmap_database;
};

Result<RawTracks> ReadRawTracks(const std::string& path, TrackFormat format = TrackFormat::kAuto,
                                const TrackReadOptions& options = {});

// matrix, blender and psfm can be written; any other format gives Unsupported.
Status WriteTracks(const std::string& path, const Tracks& tracks, TrackFormat format);

}  // namespace psfm::io

namespace psfm {
PSFM_ENUM_NAMES(io::TrackFormat, {io::TrackFormat::kAuto, "auto"},
                {io::TrackFormat::kMatrix, "matrix"}, {io::TrackFormat::kOxford, "oxford"},
                {io::TrackFormat::kBal, "bal"}, {io::TrackFormat::kBlender, "blender"},
                {io::TrackFormat::kColmap, "colmap"}, {io::TrackFormat::kColmapDb, "colmap-db"},
                {io::TrackFormat::kPsfm, "psfm"});
}  // namespace psfm
