// COLMAP's SQLite database (docs/formats.md, "colmap-db"): the features and
// matches COLMAP and pycolmap keep before any reconstruction. Opened read-only;
// psfm never writes to it.
//
// Read from the tables (by column name, so that schema versions that add
// columns still read):
//   cameras(camera_id, model, width, height, params, prior_focal_length)
//   images(image_id, name, camera_id)
//   keypoints(image_id, rows, cols, data)      float32 rows x cols, x y first
//   two_view_geometries(pair_id, rows, cols, data)  the verified inlier matches
//   matches(pair_id, rows, cols, data)         the raw matches (Matches::kRaw)
// A match blob is uint32 rows x 2: keypoint indices in image_id1, image_id2 of
// pair_id = image_id1 * 2147483647 + image_id2 (image_id1 < image_id2).
//
// Frames are the images in increasing image_id (label image_id, name, the size
// of its camera, FrameInfo::camera_id, and FrameInfo::focal_prior when the
// camera's prior_focal_length says its focal length is known). Tracks are the
// connected keypoints of the match graph. A component that reaches two
// keypoints of one image is not one scene point; Conflicts says what is done
// with it, and RawTracks::reader_counts says how many there were.
//
// Pixel convention: COLMAP's top-left pixel centre is (0.5, 0.5), psfm's
// (0, 0): 0.5 is subtracted from every keypoint and principal point. Camera
// models as in io/colmap_format.h (a SIMPLE_RADIAL or RADIAL camera's lens is
// the frame's FrameInfo::lens).
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/enum_names.h"
#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"

namespace psfm::io {

struct ColmapDatabaseOptions {
  // kVerified: two_view_geometries' inliers (COLMAP's geometric verification);
  // kRaw: every descriptor match of the matches table.
  enum class Matches { kVerified, kRaw };
  Matches matches = Matches::kVerified;
  // kSplit: the matches are joined strongest image pair first, and a match that
  // would join two keypoints of one image is left out, so the component splits
  // where the conflict is (docs/formats.md has the measured choice).
  // kDrop: every component that reaches two keypoints of one image is dropped.
  enum class Conflicts { kSplit, kDrop };
  Conflicts conflicts = Conflicts::kSplit;
};

// "verified", "raw"; "split", "drop"; false (and the value untouched) for
// any other name.
const char* ToString(ColmapDatabaseOptions::Matches matches);
bool ParseColmapMatches(std::string_view name, ColmapDatabaseOptions::Matches* matches);
const char* ToString(ColmapDatabaseOptions::Conflicts conflicts);
bool ParseColmapConflicts(std::string_view name, ColmapDatabaseOptions::Conflicts* conflicts);

// SQLite's 16-byte file header "SQLite format 3\0".
bool LooksLikeSqlite(std::string_view head);

// Opens `path` read-only.
Result<RawTracks> ReadColmapDatabase(const std::string& path,
                                     const ColmapDatabaseOptions& options = {});
// The same from the database file's bytes (tests, fuzzing); messages cite `source`.
Result<RawTracks> ParseColmapDatabase(std::string_view bytes, const std::string& source,
                                      const ColmapDatabaseOptions& options = {});

}  // namespace psfm::io

namespace psfm {
PSFM_ENUM_NAMES(io::ColmapDatabaseOptions::Conflicts,
                {io::ColmapDatabaseOptions::Conflicts::kSplit, "split"},
                {io::ColmapDatabaseOptions::Conflicts::kDrop, "drop"});
PSFM_ENUM_NAMES(io::ColmapDatabaseOptions::Matches,
                {io::ColmapDatabaseOptions::Matches::kVerified, "verified"},
                {io::ColmapDatabaseOptions::Matches::kRaw, "raw"});
}  // namespace psfm
