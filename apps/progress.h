// What `psfm reconstruct` shows while it runs: nothing (--quiet), one line per
// iteration (--verbose, like Ceres' progress), or by default a single live line
// per stage that is rewritten in place on a terminal (and left out when the
// output is a file or a pipe, where in-place updates would be noise).
#pragma once

#include <chrono>
#include <ostream>
#include <string>

#include "psfm/core/iteration.h"

namespace psfm::cli {

enum class ProgressMode { kQuiet, kLiveLine, kVerbose };

class Progress {
 public:
  // live: `out` is a terminal (kLiveLine draws only then).
  Progress(std::ostream& out, ProgressMode mode, bool live);
  ~Progress();

  void StageStarted(const std::string& stage, const std::string& method);
  void Iteration(const IterationRecord& record);
  // Ends the current stage's live line (a newline), if one is drawn.
  void Finish();

 private:
  void Draw(const IterationRecord& record);

  std::ostream& out_;
  ProgressMode mode_;
  bool live_;
  std::string stage_;
  bool line_open_ = false;
  // The newest record, drawn or not, and the newest normalized cost (stages
  // compute it only at some iterations).
  IterationRecord last_;
  bool last_drawn_ = true;
  double last_cost_px_ = 0.0;
  bool has_cost_px_ = false;
  std::chrono::steady_clock::time_point last_draw_{};
};

// Whether `out` writes to the process' standard output and that is a terminal.
bool IsTerminal(const std::ostream& out);

}  // namespace psfm::cli
