// The raw multi-view data of the Oxford VGG sets (../shared/data/oxford_*/raw,
// docs/formats.md): a matches file with one line per 3D point and one field per
// view, and beside it one corners file per view. Two namings exist:
//   house.nview-corners  with house.000.corners, house.001.corners, ...  (prefix, views from 0)
//   nview-corners        with 001.corners, 002.corners, ...              (no prefix, views from 1)
// Ground truth, when present, is read too: one P file per view (house.000.P or
// 001.P, looked for beside the corners and in ../3D) and the 3D points (p3d or
// house.p3d, looked for in ../3D and beside the corners).
//
// Frame v (label v, 0-based position in the matches line) is named after its
// corners file without ".corners" ("house.003", "002"); image sizes are not in
// the files. Track label = index of the matches line among its content lines,
// which is also the index of its point in p3d. Observations cite the matches
// file and line.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm::io {

// The matches file: rows x num_views corner indices, -1 where the field is '*'.
struct OxfordMatches {
  int num_views = 0;
  std::vector<std::int32_t> lines;    // 1-based line of each row
  std::vector<std::int64_t> corners;  // row-major, rows x num_views

  std::int64_t num_rows() const { return static_cast<std::int64_t>(lines.size()); }
  std::int64_t corner(std::int64_t row, int view) const { return corners[row * num_views + view]; }
};

// The corners of one view: content line k holds corner k as "x y".
struct OxfordCorners {
  std::string source;  // the file, for messages that cite it
  std::string name;    // the frame name it gives (file name without ".corners")
  std::vector<double> x, y;

  std::int64_t size() const { return static_cast<std::int64_t>(x.size()); }
};

// Each parser reads one file of the set; `source` is what messages cite.
Result<OxfordMatches> ParseOxfordMatches(std::string_view text, const std::string& source);
Result<OxfordCorners> ParseOxfordCorners(std::string_view text, const std::string& source);
// A P file: three lines of four numbers.
Result<Mat34> ParseOxfordCamera(std::string_view text, const std::string& source);
// A p3d file: "X Y Z" a line.
Result<Points3> ParseOxfordPoints(std::string_view text, const std::string& source);

// Joins the matches (read from `matches_source`) with one corners file per view;
// fails, citing the matches line, on an index outside its view's corners.
Result<RawTracks> AssembleOxford(const OxfordMatches& matches,
                                 const std::vector<OxfordCorners>& views,
                                 const std::string& matches_source);

// `path` is the matches file; its name must end in "nview-corners", the rest
// being the prefix of the per-view files.
Result<RawTracks> ReadOxford(const std::string& path);

// Whether `path` is named like a matches file and the corners file of its first
// view is beside it (what ReadOxford needs before it reads anything).
bool HasOxfordViewFiles(const std::string& path);

}  // namespace psfm::io
