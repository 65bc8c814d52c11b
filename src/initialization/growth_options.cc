#include "psfm/initialization/growth_options.h"

#include <cmath>

#include "psfm/core/check.h"

namespace psfm {

bool GrowthOptions::Check(std::string* why, const char* prefix) const {
  const auto fail = OptionsRefusal(why, prefix);
  // A 3x4 camera has 11 degrees of freedom: 6 points give 12 equations.
  if (min_resection_points < 6) {
    return fail("min_resection_points must be >= 6 (11 degrees of freedom per camera)");
  }
  if (!(resection_threshold_px > 0.0) || !std::isfinite(resection_threshold_px)) {
    return fail("resection_threshold_px must be > 0 and finite");
  }
  if (!(min_triangulation_conditioning >= 0.0 && min_triangulation_conditioning < 1.0)) {
    return fail("min_triangulation_conditioning must be in [0, 1)");
  }
  if (!(max_triangulation_error_px > 0.0)) {
    return fail("max_triangulation_error_px must be > 0 (infinity disables the check)");
  }
  if (sweep_interval < 0) return fail("sweep_interval must be >= 0");
  if (!(outlier_threshold_px > 0.0)) {
    return fail("outlier_threshold_px must be > 0 (infinity disables it)");
  }
  return true;
}

}  // namespace psfm
