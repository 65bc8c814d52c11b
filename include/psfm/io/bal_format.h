// "Bundle Adjustment in the Large" problems (Agarwal et al. 2010,
// ../shared/data/bal_*/problem-*.txt.bz2, docs/formats.md), plain or bzip2
// (recognised by its "BZh" magic, whatever the file name):
//   ncams npoints nobs
//   nobs lines "cam pt x y"   (0-based; x, y from the image centre, y up)
//   9 values per camera: Rodrigues r (3), t (3), f, k1, k2
//   3 values per point
// The parameter block is read as a stream of numbers, however many a line.
// BAL's camera looks down -z: P = R X + t, p = -P / P.z, and the observation is
// f (1 + k1 |p|^2 + k2 |p|^4) p.
//
// What the reader hands over, so that y is down:
//  * each observation as the file has it, distorted, with y negated: pixels
//    with the origin at the image centre (the image size is not in the file,
//    so the top-left origin of psfm's other formats cannot be had), x to the
//    right, y down;
//  * each camera's lens as its FrameInfo::lens: centre the origin, unit |f|,
//    the file's k1, k2 (core/lens.h; the pipeline undistorts with it, or fits
//    it, ReconstructionOptions::distortion). An observation it cannot
//    undistort (beyond the radial map's fold) is refused with its line;
//  * ground truth cameras P = diag(f, -f, -1) [R | t], which map the BAL points
//    onto those coordinates undistorted, with positive depth in front of the camera;
//    and the points. Both are BAL's estimates: for "-pre" problems, the
//    unoptimised starting values, not the truth.
// Frame label = camera index (no names, no sizes), track label = point index.
// Line numbers in messages are lines of the decompressed text.
#pragma once

#include <string>
#include <string_view>

#include "psfm/core/raw_tracks.h"
#include "psfm/core/status.h"

namespace psfm::io {

// `data` is the text or its bzip2 compression.
Result<RawTracks> ParseBal(std::string_view data, const std::string& source);
Result<RawTracks> ReadBal(const std::string& path);

// Whether `data` starts like a bzip2 stream.
bool LooksLikeBzip2(std::string_view data);

}  // namespace psfm::io
