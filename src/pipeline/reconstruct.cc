#include "psfm/pipeline/reconstruct.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "psfm/core/stopwatch.h"
#include "psfm/factorization/affine_factorization.h"
#include "psfm/bilinear/bilinear.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/geometry/normalization.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/initialization/blockwise_initialization.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/initialization/pose_initialization.h"
#include "psfm/initialization/sequential_initialization.h"
#include "psfm/initialization/two_view_initialization.h"
#include "psfm/pipeline/repair.h"
#include "stages.h"

namespace psfm {

using pipeline_internal::LensFit;
using pipeline_internal::Stage;

std::vector<std::string> ReconstructionOptions::Methods() {
  return {"auto", "ba", "affine", "sturm-triggs", "factorization", "bilinear"};
}

std::vector<std::string> ReconstructionOptions::Initializations() {
  // Each a stage of its own (pipeline/stages.h), but for "auto".
  return {"auto", "incremental", "sequential", "blockwise", "two-view", "random"};
}

bool ReconstructionOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "");
  const std::vector<std::string> methods = Methods();
  if (std::find(methods.begin(), methods.end(), method) == methods.end()) {
    std::string list;
    for (const std::string& m : methods) list += (list.empty() ? "" : ", ") + m;
    return fail("unknown method '" + method + "' (methods: " + list + ")");
  }
  if (max_iterations < -1) return fail("max_iterations must be -1 (default) or >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  const std::vector<std::string> initializations = Initializations();
  if (std::find(initializations.begin(), initializations.end(), initialization) ==
      initializations.end()) {
    return fail("unknown initialization '" + initialization + "' (" +
                JoinAlternatives(initializations, ", ") + ")");
  }
  // Every stage's own options, before the run: the pipeline-wide fields
  // (iterations, threads, callback) applied over them do not make them valid.
  std::string stage_why;
  const bool stages_valid =
      incremental.Check(&stage_why) && sequential.Check(&stage_why) &&
      blockwise.Check(&stage_why) && two_view.Check(&stage_why) && pose.Check(&stage_why) &&
      affine.Check(&stage_why) && factorization.Check(&stage_why) &&
      bilinear.Check(&stage_why) && bundle_adjustment.Check(&stage_why) &&
      outliers.Check(&stage_why) && degeneracies.Check(&stage_why) &&
      metric_upgrade.Check(&stage_why) && turntable.Check(&stage_why);
  if (!stages_valid) return fail(stage_why);
  if (!(sequence_function_tolerance >= 0.0 && sequence_function_tolerance < 1.0)) {
    return fail("sequence_function_tolerance must be in [0, 1)");
  }
  if (motion != MotionModel::kGeneral && motion != MotionModel::kTurntable) return fail("unknown motion");
  DistortionModel model;
  if (distortion != "auto" && !ParseDistortionModel(distortion, &model)) {
    return fail("unknown distortion '" + distortion + "' (auto, none, shared, per-frame)");
  }
  if (initial_depths == InitialDepths::kGiven) {
    return fail("initial_depths kGiven needs depths: call the factorization directly");
  }
  return true;
}

std::string ReconstructionSummary::BriefReport() const {
  std::ostringstream out;
  if (!success) {
    out << "reconstruction failed: " << message;
    return out.str();
  }
  out << "normalized cost " << final_stats.normalized_cost_px << " px, mean "
      << final_stats.mean_px << " px, max " << final_stats.max_px << " px over "
      << final_stats.count << " observations";
  if (has_resected_stats) out << " (resected cameras: mean " << resected_stats.mean_px << " px)";
  if (has_outliers) {
    out << "; " << outliers.observations_removed << " outlier observations removed";
    if (outliers.tracks_removed > 0) out << " (" << outliers.tracks_removed << " tracks with them)";
  }
  out << ", " << total_time_s << " s";
  return out.str();
}

std::string ReconstructionSummary::FullReport() const {
  std::ostringstream out;
  if (!route.empty()) out << "route: " << route << "\n";
  for (const StageSummary& s : stages) {
    out << s.name << " (" << s.method << (s.start.empty() ? "" : ", from " + s.start)
        << "): " << ToString(s.termination) << " after "
        << s.iterations << " iterations, " << s.time_s << " s, normalized cost "
        << s.stats.normalized_cost_px << " px, mean " << s.stats.mean_px << " px, max "
        << s.stats.max_px << " px";
    if (!s.message.empty()) out << " - " << s.message;
    out << "\n";
  }
  for (const Warning& w : warnings) out << "warning [" << w.code << "]: " << w.message << "\n";
  out << BriefReport() << "\n";
  return out.str();
}

namespace {


// The gauge as the route names it: "ortho, affine charts", "free", ...
std::string GaugeDescription(const BundleAdjustmentOptions& b) {
  std::string text = ToString(b.gauge);
  if (b.gauge == Gauge::kOrtho) text += std::string(", ") + ToString(b.ortho_chart) + " charts";
  return text;
}

// A later stage (turntable, metric upgrade) refitted the lenses: they become
// the current ones, and *pinhole, the fitted tracks undistorted, follows them
// (when the new lenses cannot undistort an observation, it keeps the old
// lenses' undistortion, with a warning: only the resected errors use it).
void FollowLenses(const std::vector<RadialDistortion>& refitted, LensFit* lens, Tracks* pinhole,
                  std::vector<Warning>* warnings) {
  lens->lenses = refitted;
  Result<Tracks> u = UndistortTracks(*lens->observed, lens->lenses);
  if (u.ok()) {
    *pinhole = std::move(*u);
  } else {
    warnings->push_back({"lens_folds", "the lenses refitted after bundle adjustment fold the "
                                       "image: " + u.status().message() +
                                       "; the resected errors use the earlier lenses"});
  }
}

// Frame labels for a warning: the first ten, then how many more.
std::string FrameList(const Tracks& tracks, const std::vector<FrameIndex>& frames) {
  std::ostringstream out;
  for (std::size_t k = 0; k < frames.size() && k < 10; ++k) {
    out << (k ? ", " : "") << tracks.frame_info(frames[k]).label;
  }
  if (frames.size() > 10) out << " and " << frames.size() - 10 << " more";
  return out.str();
}

// After bundle adjustment fitted the lenses: those that fold the image inside
// their frame are refused, put back where they started and held; true when
// some were (the stage must then run again).
bool RefuseFoldingLenses(LensFit* lens, std::vector<Warning>* warnings) {
  std::vector<FrameIndex> folded = FoldingLenses(*lens->observed, lens->lenses);
  if (folded.empty()) return false;
  std::ostringstream m;
  m << "the lens fitted to frame(s) " << FrameList(*lens->observed, folded) << " (k1 "
    << lens->lenses[folded[0]].k1 << ", k2 " << lens->lenses[folded[0]].k2
    << " for the first) folds the image inside the frame: the radial map stops increasing "
       "before its edge, which no lens does; ";
  if (lens->model == DistortionModel::kShared) {
    for (FrameIndex f = 0; f < static_cast<int>(lens->lenses.size()); ++f) lens->lenses[f] = lens->start[f];
    lens->model = DistortionModel::kNone;
    m << "the shared lens is held where it started instead";
  } else {
    if (lens->model == DistortionModel::kPerCamera) {
      // A lens is its camera's: every frame of a folded camera goes back.
      const std::vector<int> owner = LensOwners(*lens->observed, lens->model);
      std::vector<FrameIndex> all;
      for (FrameIndex f = 0; f < static_cast<FrameIndex>(owner.size()); ++f) {
        for (FrameIndex g : folded) {
          if (owner[f] == owner[g]) {
            all.push_back(f);
            break;
          }
        }
      }
      folded = std::move(all);
    }
    for (FrameIndex f : folded) {
      lens->lenses[f] = lens->start[f];
      lens->held.push_back(f);
    }
    std::sort(lens->held.begin(), lens->held.end());
    lens->held.erase(std::unique(lens->held.begin(), lens->held.end()), lens->held.end());
    m << "they are held where they started instead (--distortion shared fits one lens to all "
         "frames)";
  }
  warnings->push_back({"lens_folds", m.str()});
  return true;
}

// Errors of the reconstruction: in the observed pixels when lenses are
// fitted, else in those of `tracks`.
ErrorStats StageStats(const Tracks& tracks, const Reconstruction& reconstruction,
                      const LensFit* lens) {
  if (lens != nullptr && lens->measure_observed) {
    return ReprojectionStats(*lens->observed, reconstruction.cameras, reconstruction.points,
                             lens->lenses);
  }
  return ReprojectionStats(tracks, reconstruction.cameras, reconstruction.points);
}

// ReconstructionOptions::outliers: detection on the current fit, removal, and
// bundle adjustment of what is left ("inlier_refinement"), until a detection
// finds nothing. *inliers becomes the tracks the result is fitted to.
//
// With lenses fitted, `tracks` are the observations undistorted by the current
// lenses, `observed` (the input) the distorted ones: detection runs on the
// former, refinement fits the lenses to the observed inliers
// (*observed_inliers), and *inliers follows the new lenses.
void RemoveOutliersAndRefine(const ReconstructionOptions& options, const Tracks& tracks,
                             Reconstruction* reconstruction, ReconstructionSummary* summary,
                             Tracks* inliers, LensFit* lens, const Tracks* observed,
                             Tracks* observed_inliers) {
  summary->has_outliers = true;
  OutlierSummary& out = summary->outliers;
  std::vector<std::int64_t>& removed = reconstruction->removed_observations;
  *inliers = tracks;
  std::vector<char> frame_warned(static_cast<std::size_t>(tracks.num_frames()), 0);
  for (int round = 0; round < options.outliers.max_rounds; ++round) {
    OutlierDetection detection =
        DetectOutliers(options.outliers, *inliers, reconstruction->cameras, reconstruction->points);
    if (RetriangulateDisputedTracks(*inliers, reconstruction->cameras, detection,
                                    &reconstruction->points) > 0) {
      // Again at the same threshold: it measures the fit's noise, which the
      // repaired points would only make look lower.
      OutlierOptions same = options.outliers;
      same.threshold_px = detection.threshold_px;
      const double sigma = detection.sigma_px;
      detection = DetectOutliers(same, *inliers, reconstruction->cameras, reconstruction->points);
      detection.sigma_px = sigma;
    }
    if (round == 0) {
      out.sigma_px = detection.sigma_px;
      out.threshold_px = detection.threshold_px;
    }
    for (FrameIndex f : detection.frames_kept) {
      if (frame_warned[f]) continue;
      frame_warned[f] = 1;
      out.frames_kept.push_back(f);
      summary->warnings.push_back(
          {"outliers_kept", "frame " + std::to_string(f) + " would keep fewer than " +
                                std::to_string(options.outliers.min_frame_observations) +
                                " observations without its outliers: they stay"});
    }
    if (detection.observations.empty()) break;
    ++out.rounds;
    // Indices of *inliers are those of `tracks` minus the removed ones, in order.
    std::vector<std::int64_t> original;
    original.reserve(static_cast<std::size_t>(inliers->num_observations()));
    {
      std::size_t r = 0;
      for (std::int64_t k = 0; k < tracks.num_observations(); ++k) {
        if (r < removed.size() && removed[r] == k) {
          ++r;
        } else {
          original.push_back(k);
        }
      }
    }
    for (std::size_t i = 0; i < detection.observations.size(); ++i) {
      const std::int64_t k = detection.observations[i];
      const Observation& o = inliers->observation(k);
      if (static_cast<int>(out.listed.size()) < options.outliers.max_listed) {
        std::ostringstream item;
        item << "frame " << o.frame << ", track " << o.track << " (label "
             << tracks.track_label(o.track) << "): " << std::fixed << std::setprecision(1)
             << detection.errors_px[i] << " px";
        out.listed.push_back(item.str());
      }
      removed.push_back(original[static_cast<std::size_t>(k)]);
    }
    out.observations_removed += static_cast<std::int64_t>(detection.observations.size());
    std::sort(removed.begin(), removed.end());
    *inliers = RemoveObservations(tracks, &removed);
    if (lens != nullptr && lens->measure_observed) {
      *observed_inliers = RemoveObservations(*observed, &removed);
      lens->observed = observed_inliers;
    }

    // With the user's loss (least squares unless one was chosen), not the
    // robust one the outliers were found with.
    const bool fits_lenses = lens != nullptr && lens->active();
    StageSummary stage = RunStage(options, Stage::kBundleAdjustment, *inliers, reconstruction,
                                  &summary->warnings, lens);
    if (fits_lenses && stage.termination != Termination::kFailed &&
        RefuseFoldingLenses(lens, &summary->warnings)) {
      const double time_s = stage.time_s;
      stage = RunStage(options, Stage::kBundleAdjustment, *inliers, reconstruction, &summary->warnings, lens);
      stage.time_s += time_s;
    }
    if (fits_lenses && stage.termination != Termination::kFailed) {
      Result<Tracks> undistorted = UndistortTracks(*observed_inliers, lens->lenses);
      if (undistorted.ok()) {
        *inliers = std::move(*undistorted);
      } else {
        stage.termination = Termination::kFailed;
        stage.message = "the fitted lenses fold the image: " + undistorted.status().message();
      }
    }
    stage.name = "inlier_refinement";
    std::ostringstream what;
    what << detection.observations.size() << " outliers removed (error above " << std::fixed
         << std::setprecision(2) << detection.threshold_px << " px)";
    if (!stage.message.empty()) what << "; " << stage.message;
    stage.message = what.str();
    stage.stats = StageStats(*inliers, *reconstruction, lens);
    const bool stop = stage.termination == Termination::kUserStopped ||
                      stage.termination == Termination::kFailed;
    summary->stages.push_back(std::move(stage));
    if (stop) break;
  }
  out.observations_orphaned =
      static_cast<std::int64_t>(removed.size()) - out.observations_removed;
  std::vector<char> affected(static_cast<std::size_t>(tracks.num_tracks()), 0);
  for (std::int64_t k : removed) affected[tracks.observation(k).track] = 1;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (!affected[t]) continue;
    ++out.tracks_affected;
    if (inliers->track_length(t) == 0) {
      ++out.tracks_removed;
      reconstruction->points.col(t).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
}

// A camera needs 6 points: frames that see fewer cannot be reconstructed.
constexpr int kMinFrameObservations = 6;

// The tracks without the given frames (ascending), frames renumbered in order,
// tracks as they were; *kept gets the old index of each new frame and
// *original the old index of each kept observation.
Tracks WithoutFrames(const Tracks& tracks, const std::vector<FrameIndex>& dropped,
                     std::vector<FrameIndex>* kept, std::vector<std::int64_t>* original) {
  std::vector<FrameIndex> renumbered(static_cast<std::size_t>(tracks.num_frames()), -1);
  kept->clear();
  std::vector<FrameInfo> infos;
  for (FrameIndex f = 0, d = 0; f < tracks.num_frames(); ++f) {
    if (d < static_cast<FrameIndex>(dropped.size()) && dropped[d] == f) {
      ++d;
      continue;
    }
    renumbered[f] = static_cast<FrameIndex>(kept->size());
    kept->push_back(f);
    infos.push_back(tracks.frame_info(f));
  }
  std::vector<Observation> observations;
  original->clear();
  for (std::int64_t k = 0; k < tracks.num_observations(); ++k) {
    Observation o = tracks.observation(k);
    if (renumbered[o.frame] < 0) continue;
    o.frame = renumbered[o.frame];
    observations.push_back(o);
    original->push_back(k);
  }
  Tracks out(static_cast<int>(kept->size()), tracks.num_tracks(), std::move(observations));
  out.set_frame_infos(std::move(infos));
  out.set_track_labels(tracks.track_labels());
  return out;
}

// Frames too weak to resect: the rest is reconstructed on its own, and those
// frames get NaN cameras, with a warning that names them.
ReconstructionSummary ReconstructWithoutWeakFrames(const ReconstructionOptions& options,
                                                   const Tracks& tracks,
                                                   const std::vector<FrameIndex>& weak,
                                                   Reconstruction* reconstruction) {
  std::vector<FrameIndex> kept;
  std::vector<std::int64_t> original;
  const Tracks rest = WithoutFrames(tracks, weak, &kept, &original);
  Reconstruction part;
  ReconstructionSummary summary = Reconstruct(options, rest, &part);
  std::ostringstream names;
  for (std::size_t k = 0; k < weak.size() && k < 10; ++k) {
    names << (k ? ", " : "") << tracks.frame_info(weak[k]).label << " (" << tracks.frame_size(weak[k])
          << " observations)";
  }
  if (weak.size() > 10) names << " and " << weak.size() - 10 << " more";
  summary.warnings.insert(
      summary.warnings.begin(),
      {"frames_without_camera",
       "frame(s) " + names.str() + " see fewer than " + std::to_string(kMinFrameObservations) +
           " tracks, too few to resect a camera: the other frames were reconstructed without "
           "them, and their cameras are NaN"});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  *reconstruction = Reconstruction();
  reconstruction->cameras.assign(static_cast<std::size_t>(tracks.num_frames()), Mat34::Constant(nan));
  for (std::size_t i = 0; i < kept.size() && i < part.cameras.size(); ++i) {
    reconstruction->cameras[static_cast<std::size_t>(kept[i])] = part.cameras[i];
  }
  reconstruction->points = std::move(part.points);
  if (!part.lenses.empty()) {
    // The weak frames keep the lenses they started from; the summary's frames
    // become the input's.
    reconstruction->lenses = StartingLenses(tracks);
    std::vector<RadialDistortion> start = reconstruction->lenses;
    for (std::size_t i = 0; i < kept.size() && i < part.lenses.size(); ++i) {
      reconstruction->lenses[static_cast<std::size_t>(kept[i])] = part.lenses[i];
      if (i < summary.distortion.start.size()) {
        start[static_cast<std::size_t>(kept[i])] = summary.distortion.start[i];
      }
    }
    summary.distortion.start = std::move(start);
    for (FrameIndex& f : summary.distortion.held) f = kept[static_cast<std::size_t>(f)];
  }
  reconstruction->is_metric = part.is_metric;
  reconstruction->metric = std::move(part.metric);
  // Per-frame values of the part, by the input's frames (NaN for the weak ones).
  auto by_input_frame = [&](const std::vector<double>& values) {
    std::vector<double> all(static_cast<std::size_t>(tracks.num_frames()), nan);
    for (std::size_t i = 0; i < kept.size() && i < values.size(); ++i) {
      all[static_cast<std::size_t>(kept[i])] = values[i];
    }
    return all;
  };
  reconstruction->is_turntable = part.is_turntable;
  reconstruction->turntable = part.turntable;
  if (!part.turntable.angles_rad.empty()) {
    reconstruction->turntable.angles_rad = by_input_frame(part.turntable.angles_rad);
    reconstruction->turntable.reference_frame = kept[static_cast<std::size_t>(part.turntable.reference_frame)];
  }
  if (!summary.turntable.angles_deg.empty()) {
    summary.turntable.angles_deg = by_input_frame(summary.turntable.angles_deg);
  }
  if (!reconstruction->metric.cameras.empty()) {
    MetricCamera missing;
    missing.K = missing.R = Mat3::Constant(nan);
    missing.t = Vec3::Constant(nan);
    std::vector<MetricCamera> all(static_cast<std::size_t>(tracks.num_frames()), missing);
    for (std::size_t i = 0; i < kept.size(); ++i) all[static_cast<std::size_t>(kept[i])] = reconstruction->metric.cameras[i];
    reconstruction->metric.cameras = std::move(all);
  }
  for (std::int64_t k : part.removed_observations) {
    reconstruction->removed_observations.push_back(original[static_cast<std::size_t>(k)]);
  }
  return summary;
}

// One call of Reconstruct, phase by phase; each phase reads and extends the
// state the ones before left (the lenses, the route, the fitted tracks).
class ReconstructionRun {
 public:
  ReconstructionRun(const ReconstructionOptions& options, const Tracks& input,
                    Reconstruction* reconstruction)
      : options(options), input(input), reconstruction(reconstruction) {}

  ReconstructionSummary Run() {
    *reconstruction = Reconstruction();
    if (SetUpLenses() && PlanRoute() && RunRoute() && RemoveOutliers()) {
      if (!stopped) FitTheMotion();
      NameTheOutlierRemedy();
      if (options.metric && !stopped) RunMetricUpgrade();
      Finish();
    }
    summary.total_time_s = SecondsSince(start);
    return summary;
  }

 private:
  // The tracks every stage works on: the input undistorted by the current
  // lenses (the input itself when there are none).
  const Tracks& tracks() const { return has_lenses ? undistorted : input; }

  // Lenses: every stage works on tracks(); bundle adjustment fits them to the
  // input's pixels. False when the input's lenses cannot undistort it.
  bool SetUpLenses() {
    if (options.distortion == "auto") {
      // A lens per input camera when the input says which frames share one
      // (COLMAP's camera_id), else per frame.
      int cameras = 0;
      CameraGroups(input, &cameras);
      const bool grouped = cameras > 1 && cameras < input.num_frames();
      lens.model = !HasLens(input) ? DistortionModel::kNone
                   : grouped       ? DistortionModel::kPerCamera
                                   : DistortionModel::kPerFrame;
    } else {
      ParseDistortionModel(options.distortion, &lens.model);
    }
    has_lenses = HasLens(input) || lens.active();
    if (has_lenses) {
      lens.lenses = StartingLenses(input);
      lens.observed = &input;
      Result<Tracks> u = UndistortTracks(input, lens.lenses);
      if (!u.ok()) {
        summary.message = u.status().message();
        return false;
      }
      undistorted = std::move(*u);
      lens.start = lens.lenses;
      lens.measure_observed = lens.active();
      if (lens.active()) {
        // Lenses the data cannot determine are held where they start.
        const std::vector<UndeterminedLens> undetermined = UndeterminedLenses(input, lens.lenses);
        if (!undetermined.empty()) {
          std::vector<FrameIndex> frames;
          for (const UndeterminedLens& u : undetermined) frames.push_back(u.frame);
          std::ostringstream m;
          m << "the observations of frame(s) " << FrameList(input, frames) << " ("
            << undetermined[0].why << " for the first) cannot determine a lens (at least "
            << kMinLensObservations << " observations, reaching rho " << kMinLensRadius
            << " of the centre, are needed): ";
          if (lens.model == DistortionModel::kShared &&
              static_cast<int>(undetermined.size()) == input.num_frames()) {
            lens.model = DistortionModel::kNone;
            m << "the lens is held where it starts";
          } else if (lens.model == DistortionModel::kPerFrame) {
            lens.held = frames;
            m << "their lenses are held where they start"
              << (HasLens(input) ? " (the input's)" : " (no distortion)");
          } else if (lens.model == DistortionModel::kPerCamera) {
            // A camera's lens is held when none of its frames can determine it.
            int cameras = 0;
            const std::vector<int> group = CameraGroups(input, &cameras);
            std::vector<int> determined(static_cast<std::size_t>(cameras), 0);
            for (FrameIndex f = 0; f < input.num_frames(); ++f) {
              if (std::find(frames.begin(), frames.end(), f) == frames.end()) determined[group[f]] = 1;
            }
            for (FrameIndex f : frames) {
              if (!determined[group[f]]) lens.held.push_back(f);
            }
            m << (lens.held.empty() ? "the other frames of their cameras determine the lenses"
                                    : "the lenses of cameras none of whose frames determine one "
                                      "are held where they start");
          } else {
            m << "the other frames determine the shared lens";
          }
          summary.warnings.push_back({"lens_undetermined", m.str()});
        }
      }
      summary.has_distortion = true;
      summary.distortion.model = lens.model;
      summary.distortion.from_input = HasLens(input);
      summary.distortion.start = lens.lenses;
    }
    return true;
  }

  // The initialization, the stages and the route's description, then the
  // screening and the options the stages run with.
  bool PlanRoute() {
    const Tracks& tracks = this->tracks();
    // "auto" initialization: the sequential one for video-like sequences (long,
    // with short-lived tracks), where the incremental one's sweeps are
    // O(observations · frames); the incremental one otherwise.
    initialization = options.initialization;
    std::string sequence_why;
    if (initialization == "auto") {
      initialization = LooksLikeVideoSequence(tracks, &sequence_why) ? "sequential" : "incremental";
    }
    Stage initialization_stage = Stage::kIncremental;
    PSFM_CHECK(ParseStage(initialization, &initialization_stage));
    if (options.method == "auto") {
      const std::int64_t cells =
          static_cast<std::int64_t>(tracks.num_frames()) * tracks.num_tracks();
      const bool complete = tracks.num_observations() == cells;
      std::ostringstream route;
      if (options.initialization == "random") {
        stages = {Stage::kRandom, Stage::kPose, Stage::kBundleAdjustment};
        route << "auto: a random start (seed " << options.seed << "), so pOSE by variable "
              << "projection with a continuation toward the projective error (the bilinear "
              << "method has no basin that wide), then bundle adjustment ("
              << GaugeDescription(options.bundle_adjustment) << ")";
      } else if (complete) {
        stages = {Stage::kFactorization, Stage::kBundleAdjustment};
        route << "auto: complete tracks, so the convergent factorization (Mahamud Table III), then "
                 "bundle adjustment (" << GaugeDescription(options.bundle_adjustment) << ")";
      } else {
        const double missing = 100.0 * (1.0 - static_cast<double>(tracks.num_observations()) /
                                                   static_cast<double>(std::max<std::int64_t>(cells, 1)));
        route << "auto: " << static_cast<int>(std::round(missing)) << " % missing data, so the "
              << initialization << " initialization";
        if (!sequence_why.empty()) {
          route << " (" << (initialization == "sequential" ? "a video-like sequence: "
                                                     : "not a video-like sequence: ")
                << sequence_why << ")";
        }
        if (initialization == "incremental" || initialization == "sequential") {
          // Both already minimize the reprojection error in pixels; the bilinear
          // E is algebraic and, from such a start, ended above it on every set
          // measured (docs/bilinear.md), so it would not earn its time.
          stages = {initialization_stage, Stage::kBundleAdjustment};
          route << ", then bundle adjustment (" << GaugeDescription(options.bundle_adjustment)
                << "); the bilinear method is skipped: from a start that already minimizes "
                   "pixel errors its algebraic cost cannot lower them (--method bilinear runs it)";
        } else {
          stages = {initialization_stage, Stage::kBilinear, Stage::kBundleAdjustment};
          route << ", the bilinear method (Mahamud Table IV), then bundle adjustment ("
                << GaugeDescription(options.bundle_adjustment) << ") from the better of the two";
        }
      }
      summary.route = route.str();
    } else if (options.method == "bilinear") {
      stages = {initialization_stage, Stage::kBilinear};
    } else if (options.method == "ba") {
      stages = {initialization_stage, Stage::kBundleAdjustment};
    } else {
      Stage method = Stage::kFactorization;
      PSFM_CHECK(ParseStage(options.method, &method));
      stages = {method};
    }
    if (summary.route.empty()) {
      for (Stage s : stages) summary.route += (summary.route.empty() ? "" : ", ") + std::string(ToString(s));
    }
    ScreenForDegeneracies();
    TuneStages();
    return true;
  }

  // Degenerate data (planar scenes, pure rotation, …) named in warnings.
  void ScreenForDegeneracies() {
    const Tracks& tracks = this->tracks();
    if (options.detect_degeneracies && tracks.num_frames() >= 2) {
      const DegeneracySummary degeneracies = DetectDegeneracies(tracks, options.degeneracies);
      summary.warnings.insert(summary.warnings.end(), degeneracies.warnings.begin(),
                              degeneracies.warnings.end());
    }
  }

  // The options the stages run with (`run`): the outlier rounds' robust loss,
  // and for the sequential route bundle adjustment's coarse segments, point
  // iterations and tolerance; the route says what changed.
  void TuneStages() {
    const Tracks& tracks = this->tracks();
    // Outliers are removed from a robust fit: Cauchy unless a loss was chosen.
    run = options;
    if (options.outliers.remove && run.bundle_adjustment.loss == RobustLoss::kNone) {
      run.bundle_adjustment.loss = RobustLoss::kCauchy;
    }
    if (initialization == "sequential" && run.bundle_adjustment.coarse_segment_frames == 0) {
      // The segments the initialization used, as the coarse space's.
      run.bundle_adjustment.coarse_segment_frames = SequentialSegmentFrames(options.sequential, tracks);
    }
    if (initialization == "sequential" && run.bundle_adjustment.embedded_point_iterations == 0 &&
        options.sequential.point_iterations > 0) {
      run.bundle_adjustment.embedded_point_iterations = options.sequential.point_iterations;
      // Only psfm's own loop has them (iterative Schur, gauge_coarse, affine
      // charts for ortho); the route says so rather than claim them for Ceres'.
      summary.route += ", bundle adjustment refining each point alone after each step (" +
                       std::to_string(options.sequential.point_iterations) +
                       " embedded point iterations, sequential.point_iterations; in psfm's own "
                       "loop only: iterative_schur with gauge_coarse, and affine charts for ortho)";
    }
    if (initialization == "sequential" &&
        options.sequence_function_tolerance > run.bundle_adjustment.function_tolerance) {
      run.bundle_adjustment.function_tolerance = options.sequence_function_tolerance;
      std::ostringstream tolerance;
      tolerance << ", bundle adjustment stopping at a relative decrease of "
                << options.sequence_function_tolerance << " (sequence_function_tolerance)";
      summary.route += tolerance.str();
    }
    if (lens.active()) {
      summary.route += std::string(", radial distortion ") +
                       (lens.model == DistortionModel::kShared      ? "shared by every frame"
                        : lens.model == DistortionModel::kPerCamera ? "per input camera"
                                                                    : "per frame") +
                       (options.distortion == "auto" ? " (distortion auto: the input describes its lenses)" : "") +
                       ", started from " + (HasLens(input) ? "the input's lenses" : "none") +
                       " and fitted by bundle adjustment in the observed pixels; the stages before it "
                       "see the observations undistorted by the current lenses";
    } else if (has_lenses) {
      summary.route += ", the observations undistorted by the input's lenses (distortion none: not "
                       "fitted; errors in undistorted pixels)";
    }
    if (options.outliers.remove) {
      summary.route += std::string(", with outlier removal (") + ToString(run.bundle_adjustment.loss) +
                       " loss, then inlier refinement)";
    }
  }

  // The route's stages in order; false when one failed.
  bool RunRoute() {
    const Tracks& tracks = this->tracks();
    // The lowest normalized cost so far: where bundle adjustment starts. The
    // bilinear E is algebraic and can end above a start that already minimized
    // pixel errors (docs/bilinear.md), and BA's basin is the pixel one.
    Reconstruction best;
    double best_cost = std::numeric_limits<double>::infinity();
    std::string best_stage;
    for (Stage method : stages) {
      std::string started_from;
      if (method == Stage::kBundleAdjustment && !summary.stages.empty() &&
          best_cost < summary.stages.back().stats.normalized_cost_px) {
        *reconstruction = best;
        started_from = best_stage;
      }
      if (!summary.stages.empty()) {
        // A few non-finite cameras or points from the stage before: placed
        // again, so that this one can start (bundle adjustment needs finite
        // cameras).
        const RepairSummary repair =
            RepairNonFinite(tracks, &reconstruction->cameras, &reconstruction->points);
        if (repair.cameras_resected + repair.points_triangulated + repair.cameras_left > 0) {
          summary.warnings.push_back(
              {"nonfinite_repaired", std::string("before ") + ToString(method) + ": " + repair.Describe(tracks)});
        }
      }
      StageSummary stage = RunStage(run, method, tracks, reconstruction, &summary.warnings, &lens);
      stage.start = started_from;
      if (lens.active() && method == Stage::kBundleAdjustment && stage.termination != Termination::kFailed &&
          RefuseFoldingLenses(&lens, &summary.warnings)) {
        const double time_s = stage.time_s;
        stage = RunStage(run, method, tracks, reconstruction, &summary.warnings, &lens);
        stage.time_s += time_s;
        stage.start = started_from;
      }
      if (has_lenses && method == Stage::kBundleAdjustment && stage.termination != Termination::kFailed) {
        // The stages after this one see the observations through the new lenses.
        Result<Tracks> u = UndistortTracks(input, lens.lenses);
        if (u.ok()) {
          undistorted = std::move(*u);
        } else {
          stage.termination = Termination::kFailed;
          stage.message = "the fitted lenses fold the image: " + u.status().message();
        }
      }
      if (stage.termination == Termination::kFailed) {
        summary.stages.push_back(stage);
        summary.message = stage.message;
        return false;
      }
      stage.stats = StageStats(tracks, *reconstruction, &lens);
      if (stage.stats.normalized_cost_px < best_cost) {
        best_cost = stage.stats.normalized_cost_px;
        best = *reconstruction;
        best_stage = stage.name;
      }
      summary.stages.push_back(stage);
      if (stage.termination == Termination::kUserStopped) break;
    }
    stopped = summary.stages.back().termination == Termination::kUserStopped;
    fitted = &tracks;
    return true;
  }

  // The outlier rounds (options.outliers); false when a refinement failed.
  bool RemoveOutliers() {
    const Tracks& tracks = this->tracks();
    if (options.outliers.remove && !stopped) {
      RemoveOutliersAndRefine(options, tracks, reconstruction, &summary, &inlier_tracks, &lens,
                              &input, &observed_inliers);
      fitted = &inlier_tracks;
      if (summary.stages.back().termination == Termination::kFailed) {
        summary.message = summary.stages.back().message;
        return false;
      }
      stopped = summary.stages.back().termination == Termination::kUserStopped;
    }
    return true;
  }

  // --motion turntable's model, or the test that suggests it.
  void FitTheMotion() {
    if (options.motion == MotionModel::kTurntable) {
      if (options.on_stage_start) options.on_stage_start("turntable", "circular_motion");
      TurntableOptions t = options.turntable;
      t.num_threads = options.num_threads;
      t.deterministic = options.deterministic;
      t.callback = options.callback;
      // Fitted lenses: the turntable's bundle adjustment fits them too.
      if (lens.measure_observed) {
        t.lenses = lens.lenses;
        t.distortion = lens.model;
        t.held_lenses = lens.held;
      }
      summary.turntable =
          RefineTurntable(t, lens.measure_observed ? *lens.observed : *fitted,
                          &reconstruction->cameras, &reconstruction->points, &reconstruction->turntable);
      summary.has_turntable = true;
      if (lens.measure_observed && summary.turntable.success && !summary.turntable.lenses.empty()) {
        FollowLenses(summary.turntable.lenses, &lens, fitted == &inlier_tracks ? &inlier_tracks : &undistorted,
                     &summary.warnings);
      }
      if (summary.turntable.success) {
        reconstruction->is_turntable = true;
        StageSummary stage;
        stage.name = "turntable";
        stage.method = "circular_motion";
        stage.iterations = summary.turntable.iterations;
        stage.termination = summary.turntable.termination;
        stage.message = summary.turntable.message;
        stage.time_s = summary.turntable.time_s;
        stage.history = summary.turntable.history;
        stage.stats = StageStats(*fitted, *reconstruction, &lens);
        summary.stages.push_back(stage);
        stopped = stage.termination == Termination::kUserStopped;
      } else {
        summary.warnings.push_back({"turntable_failed", "the projective result is kept: " +
                                                            summary.turntable.message});
      }
    } else {
      // A sequence that turns about one axis (a turntable) has a model with
      // fewer parameters; the axis test alone tells it from general motion. It
      // is a property of the set of cameras, so at most kCircularTestFrames of
      // them, spread over the sequence, take it (FitTurntable skips the NaN
      // ones): on bench_video's 1000-frame ring all of them took 0.22 s, the
      // sample 0.05 s, growing with the frames.
      constexpr int kCircularTestFrames = 200;
      Cameras sample = reconstruction->cameras;
      const int stride = (static_cast<int>(sample.size()) + kCircularTestFrames - 1) / kCircularTestFrames;
      for (std::size_t f = 0; f < sample.size(); ++f) {
        if (f % static_cast<std::size_t>(stride) != 0) {
          sample[f].setConstant(std::numeric_limits<double>::quiet_NaN());
        }
      }
      const Result<TurntableFit> circular =
          FitTurntable(options.turntable, *fitted, sample, reconstruction->points);
      if (circular.ok()) {
        std::ostringstream m;
        m << "the cameras turn about one axis (axis residual " << circular->axis_residual
          << ", at most " << options.turntable.max_axis_residual
          << "), as on a turntable; if the object turned in front of one camera, --motion "
             "turntable fits that model, one angle a frame (docs/turntable.md)";
        summary.warnings.push_back({"circular_motion", m.str()});
      }
    }
  }

  // Warnings of outliers name --remove-outliers when it did not run.
  void NameTheOutlierRemedy() {
    if (!options.outliers.remove) {
      for (Warning& w : summary.warnings) {
        if (w.code == "outliers") {
          w.message += "; --remove-outliers finds and removes gross outliers before the final fit";
        }
      }
    }
  }

  void RunMetricUpgrade() {
    if (options.on_stage_start) options.on_stage_start("metric_upgrade", "self_calibration");
    MetricUpgradeOptions m = options.metric_upgrade;
    m.num_threads = options.num_threads;
    m.deterministic = options.deterministic;
    m.callback = options.callback;
    // Fitted lenses: the metric bundle adjustment fits them too, on the
    // observations as they saw them.
    const bool metric_lenses = lens.measure_observed;
    if (metric_lenses) {
      m.lenses = lens.lenses;
      m.distortion = lens.model;
      m.held_lenses = lens.held;
    }
    MetricReconstruction metric;
    summary.metric = UpgradeToMetric(m, metric_lenses ? *lens.observed : *fitted,
                                     reconstruction->cameras, reconstruction->points, &metric);
    if (metric_lenses && summary.metric.success && !metric.lenses.empty()) {
      FollowLenses(metric.lenses, &lens, fitted == &inlier_tracks ? &inlier_tracks : &undistorted,
                   &summary.warnings);
    }
    summary.has_metric = true;
    summary.warnings.insert(summary.warnings.end(), summary.metric.warnings.begin(),
                            summary.metric.warnings.end());
    if (summary.metric.success) {
      StageSummary stage;
      stage.name = "metric_upgrade";
      stage.method = "self_calibration";
      stage.iterations = summary.metric.iterations;
      stage.termination =
          summary.metric.user_stopped ? Termination::kUserStopped : Termination::kConverged;
      stage.message = summary.metric.focal_length_choice;
      stage.time_s = summary.metric.time_s;
      stage.history = summary.metric.history;
      for (std::size_t f = 0; f < metric.cameras.size(); ++f) {
        reconstruction->cameras[f] = metric.cameras[f].P();
      }
      for (Eigen::Index j = 0; j < metric.points.cols(); ++j) {
        reconstruction->points.col(j) << metric.points.col(j), 1.0;
      }
      reconstruction->metric = std::move(metric);
      reconstruction->is_metric = true;
      stage.stats = StageStats(*fitted, *reconstruction, &lens);
      summary.stages.push_back(stage);
    }
  }

  // The lenses, the final and resected statistics, success.
  void Finish() {
    if (has_lenses) {
      reconstruction->lenses = lens.lenses;
      summary.distortion.model = lens.model;
      summary.distortion.held = lens.held;
    }
    summary.final_stats = summary.stages.back().stats;
    Result<ErrorStats> resected = ResectedReprojectionStats(*fitted, reconstruction->points);
    if (resected.ok()) {
      summary.resected_stats = *resected;
      summary.has_resected_stats = true;
    } else {
      summary.warnings.push_back({"resection_failed", resected.status().message()});
    }
    if (summary.final_stats.invalid > 0) {
      summary.warnings.push_back(
          {"invalid_projections", std::to_string(summary.final_stats.invalid) +
                                      " observations project to infinity (point on the camera's "
                                      "principal plane) or are not finite"});
    }
    summary.success = true;
  }

  const ReconstructionOptions& options;
  const Tracks& input;
  Reconstruction* reconstruction;
  const SteadyTime start = SteadyNow();
  ReconstructionSummary summary;
  LensFit lens;
  bool has_lenses = false;
  Tracks undistorted;
  // The options the stages run with (PlanRoute adjusts bundle adjustment's).
  ReconstructionOptions run;
  std::string initialization;  // resolved ("auto" chosen)
  std::vector<Stage> stages;
  bool stopped = false;  // the callback stopped a stage
  // The tracks the result is fitted to: tracks(), or the inliers.
  Tracks inlier_tracks, observed_inliers;
  const Tracks* fitted = nullptr;
};

}  // namespace

ReconstructionSummary Reconstruct(const ReconstructionOptions& options, const Tracks& input,
                                  Reconstruction* reconstruction) {
  StartStage(__func__, options, reconstruction);
  std::vector<FrameIndex> weak;
  for (FrameIndex f = 0; f < input.num_frames(); ++f) {
    if (input.frame_size(f) < kMinFrameObservations) weak.push_back(f);
  }
  if (!weak.empty() && static_cast<int>(weak.size()) < input.num_frames()) {
    return ReconstructWithoutWeakFrames(options, input, weak, reconstruction);
  }
  return ReconstructionRun(options, input, reconstruction).Run();
}

bool OutliersExpectedIn(const std::string& format) { return format == "colmap-db"; }

}  // namespace psfm
