// The robust losses of every least-squares stage (bundle adjustment, the
// metric upgrade, the turntable, outlier screening): one vocabulary, the
// Ceres loss of each in ba/ceres_loss.h.
#pragma once

#include "psfm/core/enum_names.h"

#include <string>

namespace psfm {

// ρ applied to each observation's squared residual norm s = ‖r‖² (px²), with
// scale a in pixels (Ceres' definitions):
//   kNone    ρ(s) = s
//   kHuber   ρ(s) = s for ‖r‖ <= a, 2 a ‖r‖ − a² beyond
//   kCauchy  ρ(s) = a² log(1 + s / a²)
enum class RobustLoss { kNone, kHuber, kCauchy };
// "none", "huber", "cauchy".
const char* ToString(RobustLoss loss);
bool ParseRobustLoss(const std::string& name, RobustLoss* loss);
PSFM_ENUM_NAMES(RobustLoss, {RobustLoss::kNone, "none"}, {RobustLoss::kHuber, "huber"},
                {RobustLoss::kCauchy, "cauchy"});
// ρ(s) of `loss` with scale a (px), s = ‖r‖² in px².
double RobustLossRho(RobustLoss loss, double a, double s);

}  // namespace psfm
