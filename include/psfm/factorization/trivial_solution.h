// Watching for the trivial zeros of the algebraic error (Mahamud §2 and §6;
// Oliensis & Hartley 2007): depths of a frame (a row of the depth matrix) or of
// a point (a column) sinking toward zero, and cameras losing rank. E can be
// made arbitrarily small there without explaining the images, so an iteration
// heading there must be reported, never presented as a good result.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/types.h"

namespace psfm {

struct TrivialSolutionOptions {
  // A frame's or a point's depth energy below this fraction of the median
  // frame's (point's) counts as collapsed.
  double min_energy_ratio = 1e-6;
  // A camera whose singular values have σ3/σ1 below this has lost rank.
  double min_camera_singular_ratio = 1e-6;
  // For missing data (MeasureCollapseFromEnergies): the point measure is the
  // energy at this quantile of the points, over the median.
  double point_quantile = 0.01;

  bool Check(std::string* why) const;
};

struct CollapseMeasures {
  double frame_energy_ratio = 1.0;   // min over frames / median over frames
  int weakest_frame = -1;
  double point_energy_ratio = 1.0;   // min (or a low quantile) over points / median
  int weakest_point = -1;
  double camera_singular_ratio = 1.0;  // min over cameras of σ3/σ1
  int weakest_camera = -1;

  bool collapsed(const TrivialSolutionOptions& options) const;
  // "frame 3's depth energy fell to 2e-9 of the median frame's", …
  std::string Describe(const TrivialSolutionOptions& options) const;
};

// `weighted_depths` is the frames x points matrix of z_ij |p_ij| (the norms of
// the blocks of the scaled data matrix); cameras are in any fixed coordinates.
// Either may be empty to skip its part.
CollapseMeasures MeasureCollapse(const MatX& weighted_depths, const Cameras& cameras);

// The same from per-frame and per-point depth energies already reduced (e.g.
// mean squared |M_i P_j| over each frame's and each point's observations),
// for missing data where no dense depth matrix exists. The point measure is
// taken at `point_quantile` of the points rather than at the weakest one: on
// large real sets a few tracks (outliers, points near a principal plane) sit
// near a camera's kernel without anything collapsing; a collapse moves many.
CollapseMeasures MeasureCollapseFromEnergies(const std::vector<double>& frame_energies,
                                             const std::vector<double>& point_energies,
                                             const Cameras& cameras, double point_quantile);

// Watches a run's iterates for a collapse, as Mahamud's iterative methods
// (factorization, bilinear) do after every iteration: the first collapsed
// iterate gives one "trivial_solution" warning; later ones add none.
class CollapseWatch {
 public:
  explicit CollapseWatch(const TrivialSolutionOptions& options) : options_(options) {}
  void Observe(int iteration, const CollapseMeasures& collapse, std::vector<Warning>* warnings);
  // The iteration first warned about, if any.
  const std::optional<int>& warned_at() const { return warned_at_; }

 private:
  TrivialSolutionOptions options_;
  std::optional<int> warned_at_;
};

}  // namespace psfm
