// The vocabulary every iterative stage shares: the per-iteration record that
// summaries keep and callbacks receive, how a stage ended, and warnings about
// numerical trouble (tier three of failure: reported, not thrown).
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "psfm/core/enum_names.h"
#include "psfm/core/error_stats.h"
#include "psfm/core/stopwatch.h"
#include "psfm/core/types.h"

namespace psfm {

struct IterationRecord {
  int iteration = 0;  // 0 = the starting point
  // The stage's own objective (e.g. the algebraic error E), in its own units.
  double cost = std::numeric_limits<double>::quiet_NaN();
  // Reprojection errors in original pixels (docs/conventions.md).
  double normalized_cost_px = std::numeric_limits<double>::quiet_NaN();
  double mean_error_px = std::numeric_limits<double>::quiet_NaN();
  double max_error_px = std::numeric_limits<double>::quiet_NaN();
  double time_s = 0.0;  // cumulative within the stage

  // The three error fields from the statistics of the iterate's errors.
  void SetErrors(const ErrorStats& stats) {
    normalized_cost_px = stats.normalized_cost_px;
    mean_error_px = stats.mean_px;
    max_error_px = stats.max_px;
  }
};

enum class CallbackReturn { kContinue, kStop };
// Called after every iteration (and once for the starting point); returning
// kStop ends the stage, which keeps its best iterate and says kUserStopped.
using IterationCallback = std::function<CallbackReturn(const IterationRecord&)>;

// Called with every iterate itself (cameras in pixels, points), for callers that
// evaluate more than the record holds (test views, 3D error) as the stage runs.
// Costs a copy per iteration; leave empty when not needed.
using IterateObserver = std::function<void(const IterationRecord& record, const Cameras& cameras,
                                           const Points4& points)>;

enum class Termination {
  kClosedForm,     // a direct method: one step, nothing to iterate
  kConverged,      // a stopping tolerance was met
  kMaxIterations,  // the iteration cap was reached first
  kUserStopped,    // a callback asked to stop
  kSafeguard,      // a safeguard stopped a run heading somewhere bad; the best iterate is kept
  kFailed,         // no usable result; the summary's message says why
};
const char* ToString(Termination termination);
PSFM_ENUM_NAMES(Termination, {Termination::kClosedForm, "closed_form"},
                {Termination::kConverged, "converged"},
                {Termination::kMaxIterations, "max_iterations"},
                {Termination::kUserStopped, "user_stopped"}, {Termination::kSafeguard, "safeguard"},
                {Termination::kFailed, "failed"});

struct Warning {
  std::string code;  // stable identifier users can script against
  std::string message;
};

// What every stage's summary holds, under one set of names: each stage's
// summary (BilinearSummary, BundleAdjustmentSummary, the initializations' …)
// derives from it and adds its own. The pipeline reads stages through it.
struct SolverSummary {
  Termination termination = Termination::kFailed;
  std::string message;  // why it failed, or how it ended
  int iterations = 0;   // iterations run (0 for a closed-form stage)
  // The iteration records: record 0 is the start for an iterative stage; a
  // closed-form stage keeps one record, its result.
  std::vector<IterationRecord> history;
  std::vector<Warning> warnings;
  double time_s = 0.0;  // the whole call

  // "converged after 12 iterations, normalized cost 3.1 -> 0.52 px, 0.31 s";
  // stages whose summaries know more say it in their own BriefReport.
  std::string BriefReport() const;
  // BriefReport, then one line per record and one per warning.
  std::string FullReport() const;
  // How every BriefReport ends: ", normalized cost X px" of the last record
  // (when there is one) and " (message)" (when there is one).
  std::string ResultTail() const;
};

// A stage's early return: `auto fail = EarlyExit(&summary, start); …
// return fail("why");` sets the summary's message and time and returns it.
template <typename Summary>
auto EarlyExit(Summary* summary, SteadyTime start) {
  return [summary, start](const std::string& message) {
    summary->message = message;
    summary->time_s = SecondsSince(start);
    return *summary;
  };
}

}  // namespace psfm
