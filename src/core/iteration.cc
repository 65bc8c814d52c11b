#include "psfm/core/iteration.h"

namespace psfm {

const char* ToString(Termination termination) {
  switch (termination) {
    case Termination::kClosedForm: return "closed_form";
    case Termination::kConverged: return "converged";
    case Termination::kMaxIterations: return "max_iterations";
    case Termination::kUserStopped: return "user_stopped";
    case Termination::kSafeguard: return "safeguard";
    case Termination::kFailed: return "failed";
  }
  return "unknown";
}

}  // namespace psfm
