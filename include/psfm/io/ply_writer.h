// Points as an ASCII PLY file (x y z and the track label of each point), for
// viewers such as MeshLab or CloudCompare. A projective point with w = 0 (at
// infinity) or a non-finite entry has no place in x y z: it is left out, and
// the file's header comments and the returned count say how many.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/types.h"

namespace psfm::io {

struct PlyWriteSummary {
  std::int64_t written = 0;
  std::int64_t skipped = 0;  // at infinity or not finite
};

// What else goes into the file: header comments (one per line, e.g. which
// frame the points are in), and camera centres, written after the points as
// vertices with track -1 (the same four properties, so readers of the points
// need not change).
struct PlyExtras {
  std::vector<std::string> comments;
  std::vector<Vec3> camera_centres;
};

// labels: one per column of `points` (e.g. Tracks::track_labels()), or empty.
std::string FormatPly(const Points4& points, const std::vector<std::int64_t>& labels,
                      PlyWriteSummary* summary = nullptr, const PlyExtras& extras = {});
Status WritePly(const std::string& path, const Points4& points,
                const std::vector<std::int64_t>& labels, PlyWriteSummary* summary = nullptr,
                const PlyExtras& extras = {});

}  // namespace psfm::io
