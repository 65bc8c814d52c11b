#include "psfm/tracking/track_drawing.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace psfm::tracking {

cv::Mat DrawTracks(const cv::Mat& image, const Tracks& tracks, FrameIndex frame, int trail) {
  cv::Mat canvas;
  if (image.channels() == 1) {
    cv::cvtColor(image, canvas, cv::COLOR_GRAY2BGR);
  } else {
    canvas = image.clone();
  }
  int longest = 1;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) longest = std::max(longest, tracks.track_length(t));
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    std::vector<cv::Point2f> path;
    bool seen = false;
    for (std::int32_t k : tracks.track_observations(t)) {
      const Observation& o = tracks.observation(k);
      if (o.frame > frame) break;
      if (o.frame >= frame - trail) path.emplace_back(static_cast<float>(o.x), static_cast<float>(o.y));
      seen = o.frame == frame;
    }
    if (!seen) continue;
    const double share = static_cast<double>(tracks.track_length(t)) / longest;
    const cv::Scalar colour(0, 255 * share, 255 * (1 - share));
    for (std::size_t i = 1; i < path.size(); ++i) {
      cv::line(canvas, path[i - 1], path[i], colour, 1, cv::LINE_AA);
    }
    cv::circle(canvas, path.back(), 2, colour, -1, cv::LINE_AA);
  }
  return canvas;
}

}  // namespace psfm::tracking
