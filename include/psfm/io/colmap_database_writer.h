// Writes a new COLMAP database (the tables io/colmap_database.h reads, in
// COLMAP's schema), for tests, benchmarks and synthetic inputs. It only ever
// creates a file: an existing path is refused, so a user's database is never
// touched.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"

namespace psfm::io {

struct ColmapDatabaseContents {
  struct Camera {
    std::int64_t id = 1;
    int model = 0;  // COLMAP's model id: 0 SIMPLE_PINHOLE, 1 PINHOLE, 2 SIMPLE_RADIAL, 3 RADIAL
    int width = 0, height = 0;
    std::vector<double> params;
    bool prior_focal_length = false;
  };
  struct Image {
    std::int64_t id = 1;
    std::string name;
    std::int64_t camera_id = 1;
    std::vector<float> xy;  // keypoints x y, COLMAP's pixel convention
  };
  struct Pair {
    std::int64_t image_id1 = 1, image_id2 = 2;  // image_id1 < image_id2
    std::vector<std::pair<std::uint32_t, std::uint32_t>> matches;
    bool verified = true;  // also in two_view_geometries (else only in matches)
  };
  std::vector<Camera> cameras;
  std::vector<Image> images;
  std::vector<Pair> pairs;
};

Status WriteColmapDatabase(const std::string& path, const ColmapDatabaseContents& contents);

// The database a matcher would have written for `tracks`: one SIMPLE_PINHOLE
// camera per frame of the given focal length (the principal point at the
// frame's centre, or at the observations' when the frame's size is unknown),
// a keypoint per observation, in (frame, track) order, and, for every two
// frames sharing tracks, their common tracks as verified matches. Frame f is
// image f + 1.
ColmapDatabaseContents ColmapDatabaseFromTracks(const Tracks& tracks, double focal_length);

}  // namespace psfm::io
