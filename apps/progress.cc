#include "progress.h"

#include <iomanip>
#include <iostream>
#include <sstream>

#include <unistd.h>

namespace psfm::cli {

Progress::Progress(std::ostream& out, ProgressMode mode, bool live)
    : out_(out), mode_(mode), live_(live) {}

Progress::~Progress() { Finish(); }

void Progress::StageStarted(const std::string& stage, const std::string& method) {
  Finish();
  stage_ = stage + " (" + method + ")";
  has_cost_px_ = false;
  last_drawn_ = true;
}

void Progress::Iteration(const IterationRecord& r) {
  if (mode_ == ProgressMode::kVerbose) {
    out_ << "  " << stage_ << " iter " << std::setw(4) << r.iteration << "  cost " << std::setw(12)
         << r.cost << "  normalized " << std::setw(10) << r.normalized_cost_px << " px  mean "
         << std::setw(10) << r.mean_error_px << " px  max " << std::setw(10) << r.max_error_px
         << " px  " << r.time_s << " s\n";
    return;
  }
  if (mode_ != ProgressMode::kLiveLine || !live_) return;
  last_ = r;
  last_drawn_ = false;
  if (r.normalized_cost_px == r.normalized_cost_px) {
    last_cost_px_ = r.normalized_cost_px;
    has_cost_px_ = true;
  }
  // At most ten redraws a second: the bilinear method can run thousands of
  // iterations a second, and a terminal is slower than that.
  const auto now = std::chrono::steady_clock::now();
  if (line_open_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(r);
}

void Progress::Draw(const IterationRecord& r) {
  std::ostringstream line;
  line << "  " << stage_ << "  iteration " << r.iteration;
  if (has_cost_px_) line << "  normalized cost " << std::setprecision(6) << last_cost_px_ << " px";
  line << "  " << std::fixed << std::setprecision(1) << r.time_s << " s";
  // \r and "erase to the end of the line": the line is rewritten in place.
  out_ << "\r\033[K" << line.str() << std::flush;
  line_open_ = true;
  last_drawn_ = true;
}

void Progress::Finish() {
  if (line_open_ && !last_drawn_) Draw(last_);
  if (line_open_) out_ << "\n" << std::flush;
  line_open_ = false;
}

bool IsTerminal(const std::ostream& out) {
  return out.rdbuf() == std::cout.rdbuf() && isatty(STDOUT_FILENO) == 1;
}

}  // namespace psfm::cli
