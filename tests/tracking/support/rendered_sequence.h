// A ray-cast image sequence of a small textured 3D scene with known cameras, so
// that a KLT tracker (and what it feeds: fundamental-matrix RANSAC, the
// factorizations) can be tested for accuracy against ground truth without
// shipping image data.
//
// Scene (world units, y up): a 2 x 2 x 2 box centred at the origin, a tall box
// behind it on the left (partly hidden by the first in some views) and a small
// box in front on the right, all standing on a ground plane y = -1, with a
// back wall z = -8 behind them. The top edge of the wall is low enough that a
// strip of background (constant grey, no surface) shows at the top of the
// image. The boxes at different depths make the scene far from planar, so
// fundamental-matrix estimation is not degenerate.
//
// Texture: every surface carries a procedural grey texture of its own surface
// coordinates (u, v) (sums of value noise at several scales, one of them with
// sharpened transitions so that it looks like tiles with soft edges), drawn
// from the seed. It is evaluated continuously, so every point has the same
// grey level in every frame (up to the noise), and is band-limited per
// sample: a scale finer than about two pixels at the sample's depth and
// obliquity is faded out to its mean instead of aliasing. The fading depends
// on the view, but for the default orbit the depths change little from frame
// to frame. A constant per-face Lambert factor makes the faces of a box differ
// in brightness. Each pixel is the box-filtered mean of supersampling^2 rays,
// plus gaussian noise, rounded and clamped to 8 bits.
//
// Cameras: K = [f 0 cx; 0 f cy; 0 0 1] with cx = (width - 1) / 2,
// cy = (height - 1) / 2, i.e. psfm's pixel convention (docs/conventions.md):
// x = column, y = row downward, the centre of the top-left pixel at (0, 0).
// Frame f looks at the origin from `distance` at 20 degrees elevation and at
// azimuth f * degrees_per_frame about the world y axis, starting on the +z
// axis; increasing azimuth moves the camera towards +x. P_f = K [R_f | t_f],
// R_f a proper rotation, points in front at positive depth. With the defaults
// (12 frames, 22 degrees of orbit in all) every object stays in view.
//
// What a test writer must know:
// - Ground truth for a feature at (x, y) in frame a: BackProject(a, x, y, &X),
//   project X with cameras[b]; it is visible in b only if BackProject in b at
//   the projection gives X back (otherwise it is occluded there).
// - Tracking windows that straddle an occlusion edge (box against wall or
//   ground, box against box) or a box's convex edge see two surfaces moving
//   differently; OnOneSurface() says whether a window sees one surface only.
// - The outer border of the ground and the wall's top edge against the
//   background are real 3D edges but not textured corners; the background
//   strip itself has no texture (only noise).
// - Determinism: the same options and seed give the same images, bit for bit
//   given the same libm (own generator and Box-Muller, no std distributions).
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
  bool BackProject(int frame, double x, double y, Vec3* X) const;

  // Which surface that ray hits first: an index into the scene's surfaces (a
  // plane or one face of a box), or -1 for the background.
  int SurfaceAt(int frame, double x, double y) const;

  // Whether every ray of `frame` within the square [x - radius, x + radius] x
  // [y - radius, y + radius] (sampled every pixel, corners included) hits the
  // same surface: the window sees no occlusion edge, box edge or background.
  bool OnOneSurface(int frame, double x, double y, double radius) const;

  std::shared_ptr<const RenderedScene> scene;  // shared: copies are cheap
};

// Throws psfm::UsageError for options out of range (non-positive sizes, focal
// length or supersampling, a distance that puts the camera inside the scene).
RenderedSequence RenderSequence(const RenderedSequenceOptions& options, std::uint64_t seed);

}  // namespace psfm::testing
