// The problem bundle adjustment solves, built once from the user's tracks,
// cameras and points and handed to a back end (bundle_backend.h): which
// observations are adjusted, in Hartley-normalized coordinates, the lens
// blocks, the reference frames of the gauge, the frame the parameters start
// in and the affine charts of the ortho gauge. RunBundleAdjustment
// (bundle_adjustment.cc) runs the steps below in order, then a back end, then
// WriteBack; each step fails with a message naming what it refused.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "psfm/ba/affine_camera_chart.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/core/iteration.h"
#include "psfm/core/row_major.h"
#include "psfm/core/tracks.h"
#include "psfm/geometry/normalization.h"
#include "schur_levenberg_marquardt.h"

namespace psfm::ba_internal {

struct AdjustedProblem {
  explicit AdjustedProblem(const Tracks& tracks)
      : normalization(HartleyNormalization::Compute(tracks)) {}

  const HartleyNormalization normalization;
  CameraBlocks m;                // normalized cameras, row-major
  Points4 P;                     // unit points (every finite one)
  std::vector<double> scale;     // per frame: normalized = scale · pixels + t
  std::vector<ReprojectionTerm> terms;  // the adjusted observations, normalized
  std::vector<char> adjusted;    // per track
  std::vector<int> frame_terms;  // per frame, its adjusted observations
  // With lenses: per frame the lens's centre and unit in normalized
  // coordinates, and which block of k (k1, k2) it uses; empty without.
  std::vector<Vec2> lens_centre;
  std::vector<double> lens_unit;
  std::vector<int> lens_block;
  std::vector<std::array<double, 2>> k;
  // The gauge: PARFREE holds reference_frames[0], ORTHO both (-1: none).
  std::array<FrameIndex, 2> reference_frames = {-1, -1};
  // The free gauges' conditioning T of P³ (PlaceInGauge): the parameters are
  // M T⁻¹ and T P while `conditioned`.
  Mat4 conditioning = Mat4::Identity();
  bool conditioned = false;
  // kOrtho on affine charts: the second reference camera and the further
  // views move only in their free entries (7 and 11), as chart coordinates
  // (zero at the start) that m follows through UpdateFromCharts.
  bool affine = false;
  AlignedVector<AffineCameraChart> charts;
  std::vector<std::array<double, 11>> chart_coordinates;

  int num_frames() const { return static_cast<int>(m.size()); }
  int num_tracks() const { return static_cast<int>(P.cols()); }
  bool lenses() const { return !lens_block.empty(); }
  bool charted(FrameIndex f) const {
    return affine && frame_terms[f] > 0 && f != reference_frames[0];
  }
  // m from the chart coordinates of the charted cameras.
  void UpdateFromCharts();

  // The projection (x, y) of frame f distorted by its lens, in place.
  void Distort(FrameIndex f, double* x, double* y) const;
  // Normalized cost, mean and max over the adjusted observations, in pixels;
  // an observation projecting to infinity makes all three infinite (as
  // ReprojectionStats does).
  void Errors(IterationRecord* record) const;
};

// False, with *failure naming the frame, when a camera is zero or not
// finite, or a lens is not finite.
bool CheckStartIsFinite(const Tracks& tracks, const Cameras& cameras,
                        const std::vector<RadialDistortion>* lenses, std::string* failure);

// Normalizes the start, selects the adjusted tracks (a finite non-zero
// point, ≥ 2 views, a finite projection in each at the start: Ceres cannot
// start from a residual that does not exist) and the lens blocks; counts and
// warnings into the summary. False, with *failure, when fewer than two
// frames remain.
bool BuildAdjustedProblem(const BundleAdjustmentOptions& options, const Tracks& tracks,
                          const Cameras& cameras, const Points4& points,
                          const std::vector<RadialDistortion>* lenses, AdjustedProblem* problem,
                          BundleAdjustmentSummary* summary, std::string* failure);

// The gauge's reference frames and starting frame: ORTHO moves the whole
// state into the canonical frame of the best pair it accepts, PARFREE holds
// a camera of the most-shared pair, the free gauges condition P³
// (options.condition_projective_frame); then the affine charts.
bool PlaceInGauge(const BundleAdjustmentOptions& options, const Tracks& tracks,
                  AdjustedProblem* problem, BundleAdjustmentSummary* summary,
                  std::string* failure);

// Moves the whole state into the ORTHO frame of a pair (BringToOrthoGauge):
// every finite point moves with the frame, the left-out ones too, so that
// they stay consistent with the returned cameras. False, with the state
// unchanged, when the pair is refused.
bool MoveToOrthoFrame(const std::array<FrameIndex, 2>& pair, AdjustedProblem* problem,
                      std::string* refusal);

// After the solve on affine charts: warns of stretched charts and moves the
// result back onto Bartoli's canonical set.
void LeaveAffineCharts(const Tracks& tracks, AdjustedProblem* problem,
                       BundleAdjustmentSummary* summary);

// The parameters back in pixels, in the frame of the start unless the gauge
// chose its own; the lenses' (k1, k2) per frame.
void WriteBack(const BundleAdjustmentOptions& options, const AdjustedProblem& problem,
               Cameras* cameras, Points4* points, std::vector<RadialDistortion>* lenses);

}  // namespace psfm::ba_internal
