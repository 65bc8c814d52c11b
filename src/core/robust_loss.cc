#include "psfm/core/robust_loss.h"

#include <cmath>

namespace psfm {

const char* ToString(RobustLoss loss) { return EnumToName(loss); }

double RobustLossRho(RobustLoss loss, double a, double s) {
  switch (loss) {
    case RobustLoss::kNone: return s;
    case RobustLoss::kHuber: return s <= a * a ? s : 2.0 * a * std::sqrt(s) - a * a;
    case RobustLoss::kCauchy: return a * a * std::log1p(s / (a * a));
  }
  return s;
}

bool ParseRobustLoss(const std::string& name, RobustLoss* loss) {
  return ParseEnumName(name, loss);
}

}  // namespace psfm
