// Repair of a reconstruction that a stage handed on with a few cameras or
// points that are not finite (a resection that failed, a point that fell to
// infinity): before the next stage, each such camera is resected again from
// the finite points its frame sees and each such point triangulated again from
// the finite cameras that see it, so that one bad value does not fail the
// stages after it (which need finite cameras to start). Linear estimates
// (geometry/resection.h, geometry/triangulation.h): the stage that follows
// refines them.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct RepairSummary {
  int cameras_resected = 0;     // non-finite cameras given a camera again
  int points_triangulated = 0;  // non-finite points (tracks seen twice) placed again
  int cameras_left = 0;         // still not finite: too few finite points in view
  int points_left = 0;          // still not finite: fewer than 2 finite views, or degenerate
  bool any() const { return cameras_resected + points_triangulated + cameras_left + points_left > 0; }
  // "2 cameras (frames 3, 9) resected and 14 points triangulated again ..."
  std::string Describe(const Tracks& tracks) const;
  std::vector<FrameIndex> frames_resected, frames_left;
};

// Alternates triangulation and resection (twice: a point needs cameras, a
// camera points) over the non-finite entries only; finite ones are untouched.
// Tracks seen once keep their point as it is (no stage adjusts them).
// O(observations of the repaired frames and tracks).
RepairSummary RepairNonFinite(const Tracks& tracks, Cameras* cameras, Points4* points);

}  // namespace psfm
