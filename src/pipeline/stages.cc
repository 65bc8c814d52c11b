#include "stages.h"

#include <iterator>
#include <sstream>

#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"

namespace psfm {
namespace pipeline_internal {
namespace {

// What an adapter works with. `stage` holds name and method on entry.
struct StageCall {
  const ReconstructionOptions& options;
  const Tracks& tracks;
  Reconstruction* reconstruction;
  std::vector<Warning>* warnings;
  LensFit* lens;
  StageSummary* stage;

  // Every stage's summary is a SolverSummary: one way to read them all.
  void Take(const SolverSummary& s) const {
    stage->termination = s.termination;
    stage->message = s.message;
    stage->time_s = s.time_s;
    stage->iterations = s.iterations;
    stage->history = s.history;
    warnings->insert(warnings->end(), s.warnings.begin(), s.warnings.end());
  }
  // A closed-form stage reports its records once it has them.
  void ReportRecords() const {
    for (const IterationRecord& r : stage->history) {
      if (options.callback) options.callback(r);
    }
  }
  // The one record of a closed-form stage that keeps none of its own.
  IterationRecord RecordOfResult(double time_s) const {
    IterationRecord r;
    r.SetErrors(ReprojectionStats(tracks, reconstruction->cameras, reconstruction->points));
    r.time_s = time_s;
    return r;
  }
};

void RunRandom(const StageCall& c) {
  const auto begin = SteadyNow();
  // Cameras of the data's scale; points Gaussian in P^3 from their own
  // stream of the seed (the same on every platform).
  c.reconstruction->cameras = DrawRandomCameras(c.tracks, c.options.seed);
  c.reconstruction->points =
      DrawRandomPoints(c.tracks.num_tracks(), c.options.seed ^ 0x706f696e7473ULL);
  c.stage->termination = Termination::kClosedForm;
  c.stage->time_s = SecondsSince(begin);
  c.stage->history = {c.RecordOfResult(c.stage->time_s)};
  c.ReportRecords();
}

void RunPose(const StageCall& c) {
  PoseInitializationOptions p = c.options.pose;
  // After a random start, restarts: the pOSE optimum that leads to the best
  // projective one is the lowest reached (docs/initialization.md).
  p.max_starts = c.options.initialization == "random" ? 8 : 1;
  p.seed = c.options.seed * 1000003ULL + 1;
  if (c.options.max_iterations >= 0) p.max_iterations = c.options.max_iterations;
  p.num_threads = c.options.num_threads;
  p.deterministic = c.options.deterministic;
  p.callback = c.options.callback;
  const PoseInitializationSummary s = RunPoseInitialization(
      p, c.tracks, &c.reconstruction->cameras, &c.reconstruction->points);
  c.Take(s);
  if (c.stage->message.empty() && s.starts > 1) {
    c.stage->message =
        std::to_string(s.starts) + " starts, kept start " + std::to_string(s.best_start);
  }
  if (s.tracks_without_point > 0) {
    c.warnings->push_back({"tracks_without_point",
                           std::to_string(s.tracks_without_point) +
                               " tracks got no point from the pOSE cameras"});
  }
}

void RunTwoView(const StageCall& c) {
  const TwoViewInitializationSummary s = RunTwoViewInitialization(
      c.options.two_view, c.tracks, &c.reconstruction->cameras, &c.reconstruction->points);
  c.Take(s);
  if (s.IsSolutionUsable()) c.stage->history = {c.RecordOfResult(s.time_s)};
  c.ReportRecords();
}

void RunIncremental(const StageCall& c) {
  c.Take(RunIncrementalInitialization(c.options.incremental, c.tracks,
                                      &c.reconstruction->cameras, &c.reconstruction->points));
  c.ReportRecords();
}

void RunSequential(const StageCall& c) {
  SequentialInitializationOptions q = c.options.sequential;
  q.num_threads = c.options.num_threads;
  const SequentialInitializationSummary s = RunSequentialInitialization(
      q, c.tracks, &c.reconstruction->cameras, &c.reconstruction->points);
  const bool chosen_by_auto = c.options.initialization == "auto";
  // The incremental initialization's sweeps cost O(p · F): 90 s at 300
  // frames and 3·10⁵ observations, 37 min at 1000 frames (issue "Video-length
  // sequences"). Beyond this many frames it is not a fallback but a hang.
  constexpr int kMaxFallbackFrames = 400;
  if (!s.IsSolutionUsable() && chosen_by_auto && c.tracks.num_frames() > kMaxFallbackFrames) {
    c.Take(s);
    c.stage->message += "; the incremental initialization, whose cost grows with observations × "
                        "frames, is not tried as a fallback on " +
                        std::to_string(c.tracks.num_frames()) + " frames (more than " +
                        std::to_string(kMaxFallbackFrames) +
                        "): --init incremental forces it, or reconstruct the sequence in parts";
    return;
  }
  if (!s.IsSolutionUsable() && chosen_by_auto) {
    // Chosen by auto, not by the user: the incremental initialization,
    // slower on a video but the route of every other input, gets its turn.
    c.warnings->push_back({"sequential_failed", s.message + "; the incremental initialization "
                                                            "was used instead"});
    *c.stage = RunStage(c.options, Stage::kIncremental, c.tracks, c.reconstruction, c.warnings);
    c.stage->time_s += s.time_s;
    return;
  }
  c.Take(s);
  if (s.IsSolutionUsable()) {
    std::ostringstream m;
    m << s.segments << " segments of " << s.segment_frames << " frames";
    if (s.retried_segments > 0) m << " (" << s.retried_segments << " reconstructed again)";
    m << ", " << s.merges << " merges in " << s.levels << " levels, " << s.ba_iterations
      << " bundle adjustment iterations (segments " << s.segment_init_s << " s + "
      << s.segment_ba_s << " s adjusting, merges " << s.merge_s << " s + " << s.merge_ba_s
      << " s adjusting)";
    c.stage->message = m.str();
  }
  c.ReportRecords();
}

void RunBlockwise(const StageCall& c) {
  c.Take(RunBlockwiseInitialization(c.options.blockwise, c.tracks, &c.reconstruction->cameras,
                                    &c.reconstruction->points));
  c.ReportRecords();
}

void RunAffine(const StageCall& c) {
  c.Take(RunAffineFactorization(c.options.affine, c.tracks, &c.reconstruction->cameras,
                                &c.reconstruction->points));
  c.ReportRecords();
}

ProjectiveFactorizationOptions FactorizationOptions(const ReconstructionOptions& options) {
  ProjectiveFactorizationOptions f = options.factorization;
  if (options.max_iterations >= 0) f.max_iterations = options.max_iterations;
  f.initial_depths = options.initial_depths;
  f.callback = options.callback;
  return f;
}

void RunSturmTriggsStage(const StageCall& c) {
  c.Take(RunSturmTriggs(FactorizationOptions(c.options), c.tracks, &c.reconstruction->cameras,
                        &c.reconstruction->points));
}

void RunFactorization(const StageCall& c) {
  c.Take(RunConvergentFactorization(FactorizationOptions(c.options), c.tracks,
                                    &c.reconstruction->cameras, &c.reconstruction->points));
}

void RunBilinearStage(const StageCall& c) {
  BilinearOptions b = c.options.bilinear;
  if (c.options.max_iterations >= 0) b.max_iterations = c.options.max_iterations;
  b.num_threads = c.options.num_threads;
  b.callback = c.options.callback;
  c.Take(RunBilinear(b, c.tracks, &c.reconstruction->cameras, &c.reconstruction->points));
}

void RunBundleAdjustmentStage(const StageCall& c) {
  BundleAdjustmentOptions b = c.options.bundle_adjustment;
  if (c.options.max_iterations >= 0) b.max_iterations = c.options.max_iterations;
  b.num_threads = c.options.num_threads;
  b.deterministic = c.options.deterministic;
  b.callback = c.options.callback;
  const bool fits_lenses = c.lens != nullptr && c.lens->active();
  if (fits_lenses) {
    b.distortion = c.lens->model;
    b.held_lenses = c.lens->held;
  }
  Reconstruction& r = *c.reconstruction;
  const BundleAdjustmentSummary s =
      fits_lenses ? RunBundleAdjustment(b, *c.lens->observed, &r.cameras, &r.points,
                                        &c.lens->lenses)
                  : RunBundleAdjustment(b, c.tracks, &r.cameras, &r.points);
  c.Take(s);
  if (c.stage->message.empty()) c.stage->message = s.ceres_message;
  c.stage->solver = ToString(s.linear_solver_used);
  if (!s.preconditioner_used.empty()) c.stage->solver += ", " + s.preconditioner_used;
}

const char* GaugeName(const ReconstructionOptions& options) {
  return ToString(options.bundle_adjustment.gauge);
}

struct StageAdapter {
  Stage stage;
  const char* summary_name;  // StageSummary::name
  void (*run)(const StageCall&);
  // StageSummary::method when it is not the stage's own name.
  const char* (*method)(const ReconstructionOptions&) = nullptr;
};

// In the order of the enum, so that a Stage indexes it.
const StageAdapter kStageAdapters[] = {
    {Stage::kRandom, "initialization", RunRandom},
    {Stage::kPose, "pose", RunPose},
    {Stage::kTwoView, "initialization", RunTwoView},
    {Stage::kIncremental, "initialization", RunIncremental},
    {Stage::kSequential, "initialization", RunSequential},
    {Stage::kBlockwise, "initialization", RunBlockwise},
    {Stage::kAffine, "initialization", RunAffine},
    {Stage::kSturmTriggs, "factorization", RunSturmTriggsStage},
    {Stage::kFactorization, "factorization", RunFactorization},
    {Stage::kBilinear, "bilinear", RunBilinearStage},
    {Stage::kBundleAdjustment, "bundle_adjustment", RunBundleAdjustmentStage, GaugeName},
};
static_assert(std::size(kStageAdapters) == std::size(EnumTraits<Stage>::kNames),
              "every stage has an adapter");

}  // namespace

const char* ToString(Stage stage) { return EnumToName(stage); }

bool ParseStage(const std::string& name, Stage* stage) { return ParseEnumName(name, stage); }

StageSummary RunStage(const ReconstructionOptions& options, Stage stage, const Tracks& tracks,
                      Reconstruction* reconstruction, std::vector<Warning>* warnings,
                      LensFit* lens) {
  const StageAdapter& adapter = kStageAdapters[static_cast<int>(stage)];
  PSFM_CHECK(adapter.stage == stage);
  StageSummary summary;
  summary.name = adapter.summary_name;
  summary.method = adapter.method != nullptr ? adapter.method(options) : ToString(stage);
  if (options.on_stage_start) options.on_stage_start(summary.name, summary.method);
  adapter.run({options, tracks, reconstruction, warnings, lens, &summary});
  return summary;
}

}  // namespace pipeline_internal
}  // namespace psfm
