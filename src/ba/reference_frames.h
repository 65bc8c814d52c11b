// The reference frames of the gauges that hold cameras (ORTHO, PARFREE):
// candidate pairs ranked so that the first one accepted leaves the other
// cameras well conditioned.
#pragma once

#include <array>
#include <vector>

#include "psfm/core/tracks.h"
#include "schur_levenberg_marquardt.h"

namespace psfm::ba_internal {

// Frame pairs ranked by the number of adjusted tracks both see (ties to the
// lower frames), the lower frame first. Exact over all pairs when that costs
// at most kPairBudget increments; beyond (long tracks, many frames) only the
// pairs of the frame with the most adjusted observations are ranked, an O(p)
// approximation.
std::vector<std::array<FrameIndex, 2>> RankReferencePairs(const Tracks& tracks,
                                                          const std::vector<char>& adjusted,
                                                          const std::vector<int>& frame_terms);

// How well the ORTHO frame of the pair (a, b) suits the other cameras: the
// median over them of σ3/σ1 of their left 3 × 3 H once the pair is in the
// gauge, -1 when BringToOrthoGauge refuses the pair. The canonical frame puts
// its plane at infinity through b's centre, so with a short-baseline pair the
// cameras of a video near it get a nearly singular H, where the orthonormal
// chart of further views is strongly curved and LM crawls (Blender desktop:
// median 2.7e-3 and 128 iterations for the pair sharing the most tracks, 0.5
// and 10 for the first and last frames; docs/bundle_adjustment.md).
double OrthoFrameScore(const CameraBlocks& m, const std::vector<int>& frame_terms, FrameIndex a,
                       FrameIndex b);

// Pairs among up to `count` frames spread evenly over those with adjusted
// observations (and with the given frame), sharing at least `min_shared`
// adjusted tracks, the lower frame first.
std::vector<std::array<FrameIndex, 2>> SpreadReferencePairs(const Tracks& tracks,
                                                            const std::vector<char>& adjusted,
                                                            const std::vector<int>& frame_terms,
                                                            FrameIndex with, int count,
                                                            int min_shared);

// The ORTHO candidates, best first: of the pair sharing the most tracks
// (`ranked`'s first) and the pairs among frames spread over the sequence that
// still share half as many, the one whose frame leaves the other cameras best
// conditioned (OrthoFrameScore), then `ranked`. *score: the chosen pair's.
// Measured against the most-shared pair alone (docs/bundle_adjustment.md):
// iterations 8→7 house, 14→9 corridor, 23→17 dinosaur, 128→14 Blender
// desktop, 185→12 Hopkins, 32→10 Ladybug.
std::vector<std::array<FrameIndex, 2>> OrthoReferenceCandidates(
    const Tracks& tracks, const std::vector<char>& adjusted, const std::vector<int>& frame_terms,
    const CameraBlocks& m, std::vector<std::array<FrameIndex, 2>> ranked, double* score);

}  // namespace psfm::ba_internal
