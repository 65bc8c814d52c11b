// Everything `psfm reconstruct` writes for a result, as one call, so that a
// program or the Python package writes the files of the command line to the
// last digit (docs/formats.md, docs/report.md):
//   report.json     MakeReport (report.h), with the ground truth's object;
//   cameras.txt     one 3x4 matrix per frame, pixels (io/cameras_format.h);
//   points.ply      the points, and the camera centres of a metric result;
//   distortion.txt  each frame's lens, when there are lenses (io/lens_format.h);
//   outliers.txt    the observations removed as outliers, by the input's labels;
//   *.svg           the pictures (pictures.h);
//   a COLMAP text model of a metric result, when asked (io/colmap_writer.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/validation.h"
#include "psfm/io/colmap_writer.h"
#include "psfm/io/json.h"
#include "psfm/io/ply_writer.h"
#include "psfm/pipeline/reconstruct.h"

namespace psfm {

struct OutputOptions {
  // The folder of the files, created with its parents when missing.
  std::string out_dir = "psfm-out";
  // Where report.json goes; empty: out_dir/report.json.
  std::string report_path;
  // The input as report.json's `input` names it (source, the reader's
  // RawTracks::format) and distortion.txt's header (source).
  std::string input_source;
  std::string input_format;
  // What validation did to the input: report.json's input.validation and
  // the warnings it raises (ValidationWarnings), first in the report.
  ValidationSummary validation;
  // Non-empty: also a COLMAP text model of the metric result into this folder.
  // A result that is not metric gets the warning colmap_not_written instead.
  std::string colmap_dir;
  // report.json's `ground_truth` object (an evaluation against true cameras),
  // when there is one.
  std::optional<io::Json> ground_truth;

  bool Check(std::string* why) const;
};

// What WriteReconstructionOutputs wrote; an empty path: that file was not.
struct OutputsWritten {
  std::string report, cameras, points, distortion, outliers;
  std::vector<std::string> pictures;
  io::PlyWriteSummary ply;
  std::string colmap_dir;  // where the COLMAP model went
  io::ColmapWriteSummary colmap;
  // What writing appended to the summary's warnings (the COLMAP model's).
  std::vector<Warning> warnings;

  // The files as `psfm reconstruct` lists them after "wrote": "report.json,
  // cameras.txt, points.ply (N points), convergence.svg, …".
  std::string BriefReport() const;
};

// The tracks `reconstruction` was fitted to: `tracks`, the ones Reconstruct
// was given, without the observations it removed as outliers.
Tracks FittedTracks(const Tracks& tracks, const Reconstruction& reconstruction);

// Writes the outputs of `reconstruction`, which Reconstruct made from `tracks`
// with `summary`. The COLMAP model comes first: its warnings
// (colmap_not_written, colmap_lens_approximated, colmap_skew_dropped) are
// appended to summary->warnings, and so reach report.json. A summary without
// success gets report.json only, which says what ran and why it failed; that
// is Ok, the failure is the summary's. A file that cannot be written is an
// IoError naming it, and nothing after it is written. Options that fail
// Check, or a null pointer, are a usage error (core/check.h).
Status WriteReconstructionOutputs(const OutputOptions& options, const Tracks& tracks,
                                  ReconstructionSummary* summary,
                                  const Reconstruction& reconstruction, OutputsWritten* written);

}  // namespace psfm
