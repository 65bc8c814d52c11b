// Rank-4 Tomasi–Kanade factorization: the data matrix of the complete tracks,
// with every projective depth set to 1, replaced by its best rank-4
// approximation (Mahamud et al. §5, the common starting point of every method
// there). Works in Hartley-normalized coordinates; returns cameras in pixels.
//
// With missing data, only tracks seen in every frame can enter the factorization;
// the others are triangulated from the resulting cameras and a `missing_data`
// warning says that a missing-data method does better. With too few complete
// tracks the method fails and says which method to use instead.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm {

struct AffineFactorizationOptions {
  // Fewer complete tracks than this and the rank-4 step is meaningless (15
  // unknowns per camera up to the gauge need a margin over 4 points).
  int min_complete_tracks = 8;
  // Triangulate the tracks that are not complete from the factorized cameras.
  bool triangulate_incomplete = true;

  bool Check(std::string* why) const;
};

struct AffineFactorizationSummary : SolverSummary {
  int complete_tracks = 0;
  int triangulated_tracks = 0;
  int failed_tracks = 0;  // could not be triangulated: NaN columns in the points
  // Singular values of the normalized data matrix; σ5/σ4 says how far the data
  // is from the rank-4 (projective, unit-depth) model.
  VecX singular_values;
  // history: one record, the result

  bool IsSolutionUsable() const { return termination != Termination::kFailed; }
  std::string BriefReport() const;
};

AffineFactorizationSummary RunAffineFactorization(const AffineFactorizationOptions& options,
                                                  const Tracks& tracks, Cameras* cameras,
                                                  Points4* points);

}  // namespace psfm
