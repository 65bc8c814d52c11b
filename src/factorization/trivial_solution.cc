#include "psfm/factorization/trivial_solution.h"

#include <algorithm>
#include <sstream>
#include <vector>

#include "psfm/linalg/svd.h"

namespace psfm {
namespace {

// The value at quantile q (the minimum for q * size < 1) over the median,
// and where that value is.
double QuantileOverMedian(std::vector<double> values, double q, int* where) {
  if (values.empty()) return 1.0;
  const std::size_t rank = static_cast<std::size_t>(q * static_cast<double>(values.size()));
  std::vector<int> order(values.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::nth_element(order.begin(), order.begin() + static_cast<long>(rank), order.end(),
                   [&](int a, int b) { return values[a] < values[b]; });
  *where = order[rank];
  const double min_value = values[order[rank]];
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double median = values[mid];
  if (median <= 0.0) return 0.0;  // most of them collapsed
  return min_value / median;
}

}  // namespace

bool TrivialSolutionOptions::Check(std::string* why) const {
  if (!(min_energy_ratio >= 0 && min_energy_ratio < 1 && min_camera_singular_ratio >= 0 &&
        min_camera_singular_ratio < 1)) {
    if (why) *why = "TrivialSolutionOptions: ratios must lie in [0, 1)";
    return false;
  }
  return true;
}

bool CollapseMeasures::collapsed(const TrivialSolutionOptions& options) const {
  return frame_energy_ratio < options.min_energy_ratio ||
         point_energy_ratio < options.min_energy_ratio ||
         camera_singular_ratio < options.min_camera_singular_ratio;
}

std::string CollapseMeasures::Describe(const TrivialSolutionOptions& options) const {
  std::ostringstream out;
  const char* sep = "";
  if (frame_energy_ratio < options.min_energy_ratio) {
    out << "the depths of frame " << weakest_frame << " fell to " << frame_energy_ratio
        << " of the median frame's";
    sep = "; ";
  }
  if (point_energy_ratio < options.min_energy_ratio) {
    out << sep << "the depths of track " << weakest_point << " fell to " << point_energy_ratio
        << " of the median track's";
    sep = "; ";
  }
  if (camera_singular_ratio < options.min_camera_singular_ratio) {
    out << sep << "camera " << weakest_camera << " lost rank (sigma3/sigma1 = "
        << camera_singular_ratio << ")";
  }
  return out.str();
}

CollapseMeasures MeasureCollapseFromEnergies(const std::vector<double>& frame_energies,
                                             const std::vector<double>& point_energies,
                                             const Cameras& cameras, double point_quantile) {
  CollapseMeasures m;
  m.frame_energy_ratio = QuantileOverMedian(frame_energies, 0.0, &m.weakest_frame);
  m.point_energy_ratio = QuantileOverMedian(point_energies, point_quantile, &m.weakest_point);
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const Eigen::Vector3d s = ComputeSvd(cameras[i]).singular_values;
    const double ratio = s(0) > 0 ? s(2) / s(0) : 0.0;
    if (ratio < m.camera_singular_ratio) {
      m.camera_singular_ratio = ratio;
      m.weakest_camera = static_cast<int>(i);
    }
  }
  return m;
}

CollapseMeasures MeasureCollapse(const MatX& weighted_depths, const Cameras& cameras) {
  std::vector<double> rows, cols;
  if (weighted_depths.size() > 0) {
    rows.resize(weighted_depths.rows());
    cols.resize(weighted_depths.cols());
    for (Eigen::Index i = 0; i < weighted_depths.rows(); ++i) rows[i] = weighted_depths.row(i).squaredNorm();
    for (Eigen::Index j = 0; j < weighted_depths.cols(); ++j) cols[j] = weighted_depths.col(j).squaredNorm();
  }
  return MeasureCollapseFromEnergies(rows, cols, cameras, 0.0);
}

void CollapseWatch::Observe(int iteration, const CollapseMeasures& collapse,
                            std::vector<Warning>* warnings) {
  if (warned_at_ || !collapse.collapsed(options_)) return;
  warned_at_ = iteration;
  warnings->push_back({"trivial_solution",
                       "iteration " + std::to_string(iteration) + ": " + collapse.Describe(options_)});
}

}  // namespace psfm
