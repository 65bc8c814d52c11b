// A picture of tracks on a frame: each track seen in `frame` as its trail
// over the previous `trail` frames and a dot where it is, coloured by the
// track's length (short: red, long: green), for docs and for checking a
// tracker's output by eye.
#pragma once

#include <opencv2/core.hpp>

#include "psfm/core/tracks.h"

namespace psfm::tracking {

cv::Mat DrawTracks(const cv::Mat& image, const Tracks& tracks, FrameIndex frame, int trail = 10);

}  // namespace psfm::tracking
