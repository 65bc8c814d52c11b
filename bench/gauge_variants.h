// The bundle adjustment variants the benches compare: every gauge, with ORTHO
// three times, on psfm's default affine charts ("ortho"), on the smooth
// manifolds ("ortho-smooth") and on the paper's rotation charts
// ("ortho-paper"). The first is the one ratios are taken against.
#pragma once

#include "psfm/ba/bundle_adjustment.h"

namespace psfm_bench {

struct GaugeVariant {
  const char* name;
  psfm::Gauge gauge;
  psfm::OrthoChart chart;

  // The defaults with this variant's gauge and chart.
  psfm::BundleAdjustmentOptions Options() const {
    psfm::BundleAdjustmentOptions options;
    options.gauge = gauge;
    options.ortho_chart = chart;
    return options;
  }
};

inline constexpr GaugeVariant kGaugeVariants[] = {
    {"ortho", psfm::Gauge::kOrtho, psfm::OrthoChart::kAffine},
    {"ortho-smooth", psfm::Gauge::kOrtho, psfm::OrthoChart::kSmooth},
    {"ortho-paper", psfm::Gauge::kOrtho, psfm::OrthoChart::kPaper},
    {"free", psfm::Gauge::kFree, {}},
    {"normalized", psfm::Gauge::kNormalized, {}},
    {"parfree", psfm::Gauge::kParfree, {}}};
inline constexpr int kNumGaugeVariants = sizeof(kGaugeVariants) / sizeof(kGaugeVariants[0]);

}  // namespace psfm_bench
