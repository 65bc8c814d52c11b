// A ray-cast image sequence of a small textured 3D scene with known cameras, so
// that a KLT tracker (and what it feeds: fundamental-matrix RANSAC, the
// factorizations) can be tested for accuracy against ground truth without
// shipping image data.
//
// Scene (world units, y up): a 2 x 2 x 2 box centred at the origin, a taller
// box behind it on the left (the central box hides more of it as the camera
// orbits) and a small box in front on the right, all standing on a ground
// plane y = -1, with a back wall z = -8 behind them. The wall's top edge
// (y = 1.8) is low enough that a strip of background (constant grey 96, no
// surface) shows at the top of the image. The boxes at different depths keep
// the scene far from planar, so fundamental-matrix estimation is not
// degenerate.
//
// Texture: every surface carries a procedural grey texture of its own surface
// coordinates (u, v): value noise at four scales (0.8, 0.25, 0.1 and 0.045
// units; at the boxes' depth 1 unit is about 100 px), the 0.25 one with
// steepened transitions so that it looks like tiles with soft edges, drawn
// from the seed. It is a fixed, continuous (C1) function on each surface, so a
// scene point has the same grey level in every frame up to the noise and the
// pixel sampling (brightness constancy holds). It is band-limited for the
// first camera: a scale finer than about 2 px there (the far wall and ground)
// is faded out to its mean rather than left to alias. A constant Lambert
// factor per face makes the faces of a box differ in brightness. A pixel is
// the box-filtered mean of supersampling^2 rays on a regular grid, plus
// gaussian noise, rounded and clamped to 8 bits.
//
// Cameras: K = [f 0 cx; 0 f cy; 0 0 1] with cx = (width - 1) / 2,
// cy = (height - 1) / 2, i.e. psfm's pixel convention (docs/conventions.md):
// x = column, y = row downward, the centre of the top-left pixel at (0, 0).
// Frame f looks at the origin from `distance` at 20 degrees elevation and at
// azimuth f * degrees_per_frame about the world y axis, starting on the +z
// axis; a growing azimuth moves the camera towards +x. P_f = K [R_f | t_f],
// R_f a proper rotation, points in front at positive depth. With the defaults
// (12 frames, 22 degrees of orbit in all) all three boxes stay in view.
//
// What a test writer must know:
// - Ground truth for a feature at (x, y) in frame a: BackProject(a, x, y, &X),
//   then project X with cameras[b]. It is visible in b only if BackProject in
//   b at that projection gives X back; otherwise it is occluded there (the
//   left box disappears behind the central one, the front box passes in front
//   of it).
// - A tracking window that straddles an occlusion edge (box against wall,
//   ground or another box) sees two surfaces moving differently, and one on a
//   box's convex edge sees two planes; OnOneSurface() says whether a window
//   sees a single surface. At radius 7 about 80% of the goodFeaturesToTrack
//   corners do.
// - The background strip has no texture; the wall's top edge against it and
//   the ground-wall junction are real 3D edges with no corners of their own.
// - Surface indices (SurfaceAt): 0 ground, 1 back wall, then for box b
//   (0 central, 1 left behind, 2 front right) 2 + 6 b + 2 axis + (1 if the
//   face's normal is +axis), axis 0 = x, 1 = y, 2 = z; -1 background.
// - Determinism: the same options and seed give the same images, bit for bit
//   given the same libm (own generator and Box-Muller, no std distributions);
//   the textures do not depend on the noise or on the number of frames.
// - Needs GCC or Clang (vector extensions) and OpenCV core.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "psfm/core/types.h"

namespace psfm::testing {

struct RenderedSequenceOptions {
  int num_frames = 12;
  int width = 640, height = 480;
  double focal_px = 600;
  double degrees_per_frame = 2.0;  // orbit step about the world y axis
  double distance = 6.0;           // camera distance from the origin
  double noise_sigma = 1.0;        // gaussian noise per pixel, grey levels (0..255)
  int supersampling = 3;           // rays per pixel per axis, box-filtered
};

class RenderedScene;  // the surfaces and their textures, rendered_sequence.cc

struct RenderedSequence {
  std::vector<cv::Mat> images;  // CV_8UC1, height x width
  Cameras cameras;              // true P_f = K [R_f | t_f], see the header comment

  // The first surface point hit by the ray of `frame` through the (sub-pixel)
  // image position (x, y), in world coordinates; false for the background.
  // Throws psfm::UsageError for a frame out of range.
  bool BackProject(int frame, double x, double y, Vec3* X) const;

  // Which surface that ray hits first (the numbering is in the header
  // comment), or -1 for the background.
  int SurfaceAt(int frame, double x, double y) const;

  // Whether every ray of `frame` on a grid of step at most one pixel over the
  // square [x - radius, x + radius] x [y - radius, y + radius] (its border
  // included) hits the same surface: the window sees no occlusion edge, box
  // edge or background.
  bool OnOneSurface(int frame, double x, double y, double radius) const;

 private:
  friend RenderedSequence RenderSequence(const RenderedSequenceOptions&, std::uint64_t);
  std::shared_ptr<const RenderedScene> scene_;  // shared: copies are cheap
};

// Throws psfm::UsageError for options out of range: no frames, non-positive
// sizes, focal length or supersampling, negative noise, or a distance below 3
// (the camera could then be inside a box).
RenderedSequence RenderSequence(const RenderedSequenceOptions& options, std::uint64_t seed);

}  // namespace psfm::testing
