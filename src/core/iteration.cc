#include "psfm/core/iteration.h"

#include <cmath>
#include <sstream>

namespace psfm {

const char* ToString(Termination termination) { return EnumToName(termination); }

std::string SolverSummary::BriefReport() const {
  std::ostringstream out;
  out << ToString(termination);
  if (iterations > 0) out << " after " << iterations << " iteration" << (iterations == 1 ? "" : "s");
  if (!history.empty() && std::isfinite(history.back().normalized_cost_px)) {
    out << ", normalized cost ";
    if (history.size() > 1 && std::isfinite(history.front().normalized_cost_px)) {
      out << history.front().normalized_cost_px << " -> ";
    }
    out << history.back().normalized_cost_px << " px";
  }
  out << ", " << time_s << " s";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

std::string SolverSummary::ResultTail() const {
  std::ostringstream out;
  if (!history.empty()) out << ", normalized cost " << history.back().normalized_cost_px << " px";
  if (!message.empty()) out << " (" << message << ")";
  return out.str();
}

std::string SolverSummary::FullReport() const {
  std::ostringstream out;
  out << BriefReport() << "\n";
  for (const IterationRecord& r : history) {
    out << "  iteration " << r.iteration << ": cost " << r.cost << ", normalized "
        << r.normalized_cost_px << " px, mean " << r.mean_error_px << " px, max "
        << r.max_error_px << " px, " << r.time_s << " s\n";
  }
  for (const Warning& w : warnings) out << "  warning [" << w.code << "]: " << w.message << "\n";
  return out.str();
}

}  // namespace psfm
