// Aligning a feature's first appearance to a later frame: an affine warp and
// a gain and bias, by Gauss–Newton (Lucas and Kanade's affine model, Shi and
// Tomasi's "monitoring" of features). Frame-to-frame Lucas–Kanade adds each
// step's error to the next (drift: on the dinosaur, tracks of 8 frames or more
// end about 1 px off the points Oxford's cameras triangulate, their middles
// 0.35 px; bench_track_errors);
// aligning every observation to the patch the track started with leaves each
// observation its own error only. The affine part follows the patch's change
// of shape as the surface turns, which a translation cannot (the reason
// translation-only re-alignment to the first frame made drift worse,
// docs/tracking.md).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace psfm::tracking {

// A square patch of a float image (CV_32F), sampled bilinearly around a
// sub-pixel point, and the affine shape it currently has in the tracked frame
// (a11, a12, a21, a22: image offset = A · template offset).
struct PatchTemplate {
  int radius = 0;
  std::vector<float> values;  // (2 radius + 1)², row-major
  float a[4] = {1, 0, 0, 1};
};

// False when the patch does not fit inside the image.
bool SampleTemplate(const cv::Mat& image, const cv::Point2f& at, int radius, PatchTemplate* patch);

struct PatchAlignment {
  bool converged = false;
  cv::Point2f at;              // the template's centre in the image
  float a[4] = {1, 0, 0, 1};   // its affine shape there
  double correlation = 0;      // zero-mean normalized cross-correlation, in [-1, 1]
  int iterations = 0;
};

// Aligns `patch` to `image` (CV_32F, with its x and y derivatives gx, gy),
// starting at `start` with the patch's current shape. Stops when the centre
// moves by less than 1e-3 px, or after max_iterations; not converged when the
// warped patch leaves the image or the normal equations are singular.
PatchAlignment AlignPatch(const cv::Mat& image, const cv::Mat& gx, const cv::Mat& gy,
                          const PatchTemplate& patch, const cv::Point2f& start,
                          int max_iterations = 20);

}  // namespace psfm::tracking
