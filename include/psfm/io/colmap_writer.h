// A metric reconstruction as a COLMAP sparse text model (docs/formats.md;
// read back by io/colmap_format.h, opened by COLMAP and pycolmap):
//   cameras.txt    one camera per frame, or per input camera (below): WIDTH HEIGHT, and
//                  PINHOLE fx fy cx cy, or for a frame with a lens (core/lens.h)
//                  RADIAL f cx cy k1 k2 (SIMPLE_RADIAL f cx cy k when k2 = 0):
//                  one focal length f = √(fx fy), k1, k2 converted to ρ in units
//                  of f about the principal point. That is the lens exactly when
//                  fx = fy and the lens is about the principal point; the summary
//                  gives the largest difference between the two models' images.
//   images.txt     IMAGE_ID, the world-to-camera quaternion QW QX QY QZ of
//                  R, TX TY TZ = t, CAMERA_ID, NAME; then POINTS2D: every
//                  observation of the frame, in track order, as X Y POINT3D_ID
//                  (-1 for a track without a point)
//   points3D.txt   POINT3D_ID = t + 1, X Y Z, R G B = 128 128 128, ERROR, and the
//                  TRACK (IMAGE_ID, POINT2D_IDX) of every observation of track t
//
// Pixel convention: COLMAP's top-left pixel centre is (0.5, 0.5), psfm's (0, 0):
// 0.5 is added to every 2D point and to the principal point.
//
// - IMAGE_ID: the frame's label (FrameInfo::label: a COLMAP input's image_id)
//   when every frame's is positive and distinct, else f + 1.
// - CAMERA_ID: frames of one input camera (FrameInfo::camera_id >= 1) whose
//   cameras as written are identical share that id; every other frame has a
//   camera of its own, numbered from one more than the largest input id (so
//   f + 1 for input without camera ids).
// - NAME: the frame's name (FrameInfo::name), or "frame_<label>" without one;
//   blanks and tabs in it become '_' (COLMAP ends NAME at the first blank),
//   counted in the summary.
// - WIDTH, HEIGHT: the frame's (FrameInfo) when known, else the smallest size
//   holding every observation of the frame in COLMAP's coordinates
//   (floor(max x) + 1, at least 1; a frame without observations gets
//   round(2 cx), round(2 cy), at least 1).
// - ERROR: the mean reprojection error of the point over its observations, in
//   pixels, with the cameras as written; -1 (COLMAP's "unknown") when a
//   projection is not finite.
// - K must be upper triangular with K(2,2) > 0, positive focal lengths; it is
//   scaled so that K(2,2) = 1. PINHOLE has no skew: a skew is dropped (not
//   written) and reported in the summary. R must be a rotation (|RᵀR - I| and
//   |det R - 1| below 1e-6); it is written as a unit quaternion.
// Values are written in their shortest round-trip form.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "psfm/core/lens.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm::io {

struct ColmapWriteSummary {
  int images = 0;
  int cameras = 0;  // cameras.txt lines
  std::int64_t points = 0;       // points3D written (tracks with a finite point)
  std::int64_t observations = 0;  // 2D points written
  std::int64_t untriangulated_observations = 0;  // of them, with POINT3D_ID -1
  double max_relative_skew = 0.0;  // max |K(0,1)| / K(0,0) dropped
  int renamed_images = 0;          // names whose blanks became '_'
  int radial_cameras = 0;          // frames written as RADIAL or SIMPLE_RADIAL
  // Over the observations of those frames with a point: |psfm's lens on the
  // pinhole image − COLMAP's model as written|, pixels.
  double max_lens_mismatch_px = 0.0;
};

// Writes `dir`/cameras.txt, images.txt, points3D.txt, creating `dir` (and its
// parents) when absent. One K, R, t per frame of `tracks` (pixels of the
// tracks, R world-to-camera: x ~ K (R X + t)); points: 3 x num_tracks, a
// column with a non-finite entry = no point. InvalidInput naming the frame on
// a K or R that is not as above, a non-finite t, a name with a line break, or
// two frames with the same name; a count that differs is a UsageError. IoError
// when the folder or a file cannot be written.
Status WriteColmapModel(const std::string& dir, const Tracks& tracks, const std::vector<Mat3>& K,
                        const std::vector<Mat3>& R, const std::vector<Vec3>& t,
                        const Points3& points, ColmapWriteSummary* summary = nullptr,
                        const std::vector<RadialDistortion>* lenses = nullptr);

}  // namespace psfm::io
