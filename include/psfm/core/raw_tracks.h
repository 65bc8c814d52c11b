// What a reader hands over before validation: observations as the file has
// them, each with the line it came from, and any ground truth the format
// carries. Nothing here has been checked yet; ValidateTracks does that.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct RawObservation {
  double x = 0.0;
  double y = 0.0;
  std::int64_t track = 0;  // the track's label in the input (column, line, point id)
  std::int32_t frame = 0;  // index into RawTracks::frames
  std::int32_t line = 0;   // 1-based line of the input it was read from, 0 = unknown
};

// Ground truth some formats carry (Oxford P files and p3d, COLMAP poses and
// points, BAL cameras). Empty members mean "not in the input".
struct GroundTruth {
  Cameras cameras;                      // one per RawTracks frame, pixels of the tracks
  std::vector<std::int64_t> point_labels;  // track label of each point
  Points3 points;                       // 3 x point_labels.size()

  bool has_cameras() const { return !cameras.empty(); }
  bool has_points() const { return !point_labels.empty(); }
};

struct RawTracks {
  std::string source;  // the path (or a name) that messages cite
  std::string format;  // the reader's format name
  std::vector<FrameInfo> frames;
  std::vector<RawObservation> observations;
  GroundTruth ground_truth;
  // What the reader did beyond reading, counted (a database's tracks built
  // from matches: conflicts, splits); report.json carries them as input.reader.
  std::vector<std::pair<std::string, std::int64_t>> reader_counts;
};

}  // namespace psfm
