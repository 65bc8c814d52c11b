#include "psfm/core/error_stats.h"

#include <algorithm>
#include <cmath>

namespace psfm {

double RobustNoiseSigma(const std::vector<double>& errors) {
  std::vector<double> finite;
  finite.reserve(errors.size());
  for (double e : errors) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  if (finite.empty()) return 0.0;
  auto middle = finite.begin() + static_cast<std::ptrdiff_t>(finite.size() / 2);
  std::nth_element(finite.begin(), middle, finite.end());
  return *middle / std::sqrt(2.0 * std::log(2.0));
}

ErrorStats ComputeStats(const std::vector<double>& errors) {
  ErrorStats s;
  s.count = static_cast<std::int64_t>(errors.size());
  if (s.count == 0) return s;
  double sum = 0.0, sum_squared = 0.0, max = 0.0;
  for (double e : errors) {
    if (!std::isfinite(e)) {
      ++s.invalid;
      continue;
    }
    sum += e;
    sum_squared += e * e;
    max = std::max(max, e);
  }
  if (s.invalid > 0) {
    const double inf = std::numeric_limits<double>::infinity();
    s.mean_px = s.max_px = s.rms_px = s.normalized_cost_px = s.sum_squared_px2 = inf;
    return s;
  }
  const double p = static_cast<double>(s.count);
  s.mean_px = sum / p;
  s.max_px = max;
  s.sum_squared_px2 = sum_squared;
  s.rms_px = std::sqrt(sum_squared / p);
  s.normalized_cost_px = std::sqrt(sum_squared / (2.0 * p));
  return s;
}

}  // namespace psfm
