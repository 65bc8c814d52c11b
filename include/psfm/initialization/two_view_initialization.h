// Bartoli's two-view initialization (Bartoli 2002, §5): the fundamental matrix
// of two frames by the normalized 8-point algorithm with the rank-2
// constraint, the canonic cameras P1 = [I | 0], P2 = [[e2]x F | e2], the
// tracks they share triangulated optimally (Hartley–Sturm) or linearly, every
// further frame registered by linear resection from those points, and every
// remaining track triangulated linearly from all its views. No RANSAC and no
// refinement: the textbook start that Bartoli's bundle adjustment experiments
// begin from. For real sequences with missing data and outliers, the
// incremental initializer is the better start (docs/initialization.md).
#pragma once

#include <string>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct TwoViewInitializationOptions {
  // The two frames; -1 for either: the pair sharing the most tracks (ties: the
  // lowest frames).
  FrameIndex first_frame = -1;
  FrameIndex second_frame = -1;
  // Hartley–Sturm triangulation of the pair's tracks; false: linear (DLT).
  bool optimal_triangulation = true;

  bool Check(std::string* why) const;
};

struct TwoViewInitializationSummary : SolverSummary {
  // termination: kClosedForm on success
  FrameIndex first_frame = -1, second_frame = -1;
  int pair_shared_tracks = 0;
  int triangulated_tracks = 0;  // with a point at the end
  Mat3 F = Mat3::Zero();        // of the pair, in pixels (x2ᵀ F x1 = 0)

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

// Cameras in pixels (canonic in the pair's Hartley-normalized coordinates);
// tracks that cannot be triangulated get NaN columns. Fails, saying why, when
// the pair shares fewer than 8 tracks, F is degenerate, or a frame cannot be
// resected.
TwoViewInitializationSummary RunTwoViewInitialization(const TwoViewInitializationOptions& options,
                                                      const Tracks& tracks, Cameras* cameras,
                                                      Points4* points);

}  // namespace psfm
