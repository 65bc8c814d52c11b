// The stages Reconstruct chains, behind one adapter each: a table maps every
// Stage to the summary name it reports under and the function that runs it
// with the pipeline-wide options (iteration cap, threads, callback, seed)
// applied over the stage's own (ReconstructionOptions' members), and reads
// its SolverSummary into a StageSummary. Private to src/pipeline.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/pipeline/reconstruct.h"

namespace psfm {
namespace pipeline_internal {

enum class Stage {
  kRandom,
  kPose,
  kTwoView,
  kIncremental,
  kSequential,
  kBlockwise,
  kAffine,
  kSturmTriggs,
  kFactorization,
  kBilinear,
  kBundleAdjustment,
};

// The lenses the pipeline fits (issue "Real lenses", docs/distortion.md).
// Stages that know no lens work on the observations undistorted by the
// current lenses; bundle adjustment fits the lenses to `observed` (the
// observations as the lens saw them, the inliers once outliers are removed),
// and errors are measured there.
struct LensFit {
  DistortionModel model = DistortionModel::kNone;  // kNone: no lens is fitted
  const Tracks* observed = nullptr;
  std::vector<RadialDistortion> lenses;  // one per frame
  std::vector<RadialDistortion> start;   // where they started
  std::vector<FrameIndex> held;          // per frame: lenses the data cannot determine, or that folded
  // Errors in the observed pixels: set when lenses are to be fitted, and kept
  // should a refusal hold them all later, so that every stage is measured alike.
  bool measure_observed = false;

  bool active() const { return model != DistortionModel::kNone; }
};

// The stage's name in routes, options (ReconstructionOptions::method and
// initialization) and StageSummary::method; bundle adjustment reports its
// gauge as the method instead.
const char* ToString(Stage stage);
bool ParseStage(const std::string& name, Stage* stage);

// Runs the stage from *reconstruction (the stages that need a start) and
// describes it in the common terms; its warnings are appended. With `lens`
// fitting lenses, bundle adjustment fits them too.
StageSummary RunStage(const ReconstructionOptions& options, Stage stage, const Tracks& tracks,
                      Reconstruction* reconstruction, std::vector<Warning>* warnings,
                      LensFit* lens = nullptr);

}  // namespace pipeline_internal

PSFM_ENUM_NAMES(pipeline_internal::Stage, {pipeline_internal::Stage::kRandom, "random"},
                {pipeline_internal::Stage::kPose, "pose"},
                {pipeline_internal::Stage::kTwoView, "two-view"},
                {pipeline_internal::Stage::kIncremental, "incremental"},
                {pipeline_internal::Stage::kSequential, "sequential"},
                {pipeline_internal::Stage::kBlockwise, "blockwise"},
                {pipeline_internal::Stage::kAffine, "affine"},
                {pipeline_internal::Stage::kSturmTriggs, "sturm-triggs"},
                {pipeline_internal::Stage::kFactorization, "factorization"},
                {pipeline_internal::Stage::kBilinear, "bilinear"},
                {pipeline_internal::Stage::kBundleAdjustment, "bundle_adjustment"});

}  // namespace psfm
