// `psfm reconstruct --ground-truth CAMERAS [--ground-truth-points POINTS]`:
// the files are read and checked against the input before anything runs (a
// bad file is an input error naming its line), and the result is evaluated
// after (eval/ground_truth.h) into report.json's `ground_truth` object.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "psfm/core/iteration.h"
#include "psfm/core/status.h"
#include "psfm/core/tracks.h"
#include "psfm/core/validation.h"
#include "psfm/io/json.h"
#include "psfm/pipeline/reconstruct.h"

namespace psfm::cli {

struct GroundTruthInput {
  std::string cameras_path, points_path;
  Cameras cameras;                // one per frame of the tracks, in their order
  std::optional<Points3> points;  // one column per track of the tracks
  bool matched_by_name = false;   // the file named its images, and the frames were found by name
};

// Camera i of the file belongs to the input frame with label i (the frame's
// position for the Oxford, matrix and psfm formats), unless the file names
// its images (Middlebury's calibration) and every frame's name is among
// them: then by name. InvalidInput, naming the
// file, when a frame's label has no camera there or the counts differ.
Result<GroundTruthInput> LoadGroundTruth(const std::string& cameras_path,
                                         const std::string& points_path, const Tracks& tracks,
                                         const ValidationSummary& validation);

// The `ground_truth` object: a similarity alignment for a metric result, a
// projective one otherwise. When the evaluation fails, a "ground_truth_failed"
// warning and an object with the files and `error`. tracks: the
// reconstruction's, which give the truth's handedness when it has no points.
io::Json EvaluateGroundTruth(const GroundTruthInput& truth, const Reconstruction& reconstruction,
                             const Tracks& tracks, std::vector<Warning>* warnings);

}  // namespace psfm::cli
