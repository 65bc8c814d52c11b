// Input that determines no projective reconstruction, or a poor one, found
// from the tracks before any stage runs (Reconstruct adds the warnings):
//  * "zero_baseline": consecutive frames that are the same view (real
//    sequences sometimes begin with repeated images): their pair says nothing
//    about depth;
//  * "planar_scene" / "pure_rotation": a homography relates every tested pair
//    of views as well as a fundamental matrix does (by GRIC, which weighs the
//    two models' residuals and sizes), so the data do not fix the
//    3D structure (a plane, or one centre of projection for every view: the
//    reconstruction fits the pixels but its 3D points and cameras mean
//    nothing). The two are told apart by H: one centre makes H conjugate to a
//    rotation (eigenvalues of equal magnitude);
//  * "forward_motion": the epipoles lie inside the images in most tested pairs
//    (the camera moves along its axis): points near the focus of expansion
//    have almost no parallax and are triangulated poorly.
// Frames that see too few tracks, and too few frames or tracks, are the
// validation's and the initializers' to report (core/validation.h).
#pragma once

#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"

namespace psfm {

struct DegeneracyOptions {
  // Pairs tested for a homography: up to max_pairs frames spread over the
  // sequence, each with the farthest later frame that shares at least
  // min_shared_tracks and half as many as the frame sharing the most
  // (FarthestLaterPartner, core/frame_pairs.h).
  int max_pairs = 6;
  int min_shared_tracks = 12;
  // A pair is explained by a homography when Torr's GRIC (geometric robust
  // information criterion, 1998) prefers H to F: GRIC = Σ min(e²/σ², 2 (4 - d))
  // + n d ln 4 + k ln 4n, with d = 3, k = 7 for F and d = 2, k = 8 for H, e the
  // 4D distance to the model (F: Sampson; H: transfer error / √2) and σ from
  // F's median Sampson distance (that of a χ² with 1 degree), at least
  // min_sigma_px.
  double min_sigma_px = 1e-6;
  // Consecutive frames are the same view when the median motion of their
  // shared tracks is at most this (pixels).
  double zero_baseline_px = 0.1;
  // H is conjugate to a rotation when its eigenvalue magnitudes differ by at
  // most this fraction.
  double rotation_eigen_spread = 0.05;

  bool Check(std::string* why) const;
};

// One tested pair, for the report and tests.
struct PairDiagnosis {
  FrameIndex first = 0, second = 0;
  int shared_tracks = 0;
  double fundamental_error_px = 0.0;  // median Sampson distance of the 8-point F
  double homography_error_px = 0.0;   // median transfer error of the DLT H
  double sigma_px = 0.0;              // the noise level GRIC uses
  double gric_fundamental = 0.0, gric_homography = 0.0;
  double eigen_spread = 0.0;          // of H, scaled to det 1
  bool homography = false;            // GRIC prefers H
  bool epipole_inside = false;        // an epipole within its frame's observations
};

struct DegeneracySummary {
  std::vector<PairDiagnosis> pairs;
  std::vector<std::pair<FrameIndex, FrameIndex>> zero_baseline;
  std::vector<Warning> warnings;
};

DegeneracySummary DetectDegeneracies(const Tracks& tracks,
                                     const DegeneracyOptions& options = DegeneracyOptions());

}  // namespace psfm
