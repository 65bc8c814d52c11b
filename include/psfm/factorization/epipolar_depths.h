// Initial projective depths from the epipolar geometry of consecutive views
// (Sturm & Triggs 1996, eq. 3): with F the fundamental matrix of views i-1 and
// i (q_iᵀ F q_{i-1} = 0) and e its epipole in view i (Fᵀ e = 0),
//   z_ij = z_{i-1,j} · (e × q_ij) · (F q_{i-1,j}) / |e × q_ij|²,
// chained from z_0j = 1. The scales of the F's make each row's scale
// arbitrary; the row normalization of the factorization absorbs that.
#pragma once

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

// `tracks` complete (every track in every frame), ideally Hartley-normalized.
// Returns frames x tracks depths; Failed when a pair's F cannot be estimated.
Result<MatX> EpipolarDepths(const Tracks& tracks);

}  // namespace psfm
