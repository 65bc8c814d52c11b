// The Ceres loss of a RobustLoss, for the bundle adjustments that run on
// Ceres (projective, metric, turntable): one place that maps psfm's choice of
// ρ (ba/bundle_adjustment.h) to Ceres' objects with the same definitions.
#pragma once

#include <memory>

#include <ceres/loss_function.h>

#include "psfm/ba/bundle_adjustment.h"

namespace psfm {

// nullptr for kNone (least squares); scale_px is ρ's a, in pixels.
inline std::unique_ptr<ceres::LossFunction> MakeCeresLoss(RobustLoss loss, double scale_px) {
  switch (loss) {
    case RobustLoss::kHuber: return std::make_unique<ceres::HuberLoss>(scale_px);
    case RobustLoss::kCauchy: return std::make_unique<ceres::CauchyLoss>(scale_px);
    case RobustLoss::kNone: break;
  }
  return nullptr;
}

}  // namespace psfm
