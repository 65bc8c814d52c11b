// The pictures `psfm reconstruct` draws beside report.json, as SVG text:
//   convergence.svg  normalized cost (solid) and mean error (dashed) in pixels
//                    against iteration for every stage, log scale, the stages
//                    one after the other (Mahamud et al., Figures 1–6);
//   visibility.svg   the frames x tracks visibility matrix, tracks ordered by
//                    their first frame (Mahamud Fig. 5(a)), binned for size;
//   residuals.svg    the histogram of the final reprojection errors in pixels
//                    (through the lenses, when there are);
//   distortion.svg   with lenses (Reconstruction::lenses): each lens's radial
//                    displacement against the distance from its centre (up to
//                    12 frames), and the mean error by distance from the centre
//                    with and without the lenses, for the same cameras and points.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/pipeline/reconstruct.h"

namespace psfm {

std::string ConvergenceSvg(const ReconstructionSummary& summary);
std::string VisibilitySvg(const Tracks& tracks);
std::string ResidualsSvg(const Tracks& tracks, const Reconstruction& reconstruction);
// Needs reconstruction.lenses (one per frame).
std::string DistortionSvg(const Tracks& tracks, const Reconstruction& reconstruction);

// Writes them into `dir` (which must exist); `written` gets their paths.
Status WriteReconstructionPictures(const std::string& dir, const Tracks& tracks,
                                   const ReconstructionSummary& summary,
                                   const Reconstruction& reconstruction,
                                   std::vector<std::string>* written);

}  // namespace psfm
