// Which frames to pair for two-view geometry: the initial pair of the
// incremental initialization, the pairs the degeneracy checks test.
#pragma once

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// The frame whose shared tracks moved the most from frame f (mean image
// distance), among the frames that share at least min_shared tracks with f and
// at least half as many as the frame sharing the most: a wide pair whose shared
// points still fill the view. The frame sharing the most is, on a video, a
// neighbour with no parallax; the frame farthest by index is, around a loop,
// a neighbour too, and elsewhere the few tracks that live that long lie in a
// thin slab at the image's edge, which a homography explains. -1 when no frame
// shares min_shared tracks with f. O(Σ over f's tracks of their length).
FrameIndex WidestPartner(const Tracks& tracks, FrameIndex f, int min_shared);

// The last frame after f that shares at least min_shared tracks with f and at
// least half as many as the frame sharing the most; -1 when none. For
// complete tracks, the last frame. The half rule keeps out the frames that
// share only a thin slab of f's view.
FrameIndex FarthestLaterPartner(const Tracks& tracks, FrameIndex f, int min_shared);

}  // namespace psfm
