// Line plots as self-contained SVG, without a plotting dependency: for
// convergence curves in benchmarks and in `psfm reconstruct`'s pictures.
#pragma once

#include <string>
#include <vector>

#include "psfm/core/status.h"

namespace psfm::io {

struct PlotSeries {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;  // non-finite or (log scale) non-positive values are gaps
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_y = false;
  int width = 640;
  int height = 400;
};

std::string FormatSvgPlot(const std::vector<PlotSeries>& series, const PlotOptions& options);
Status WriteSvgPlot(const std::string& path, const std::vector<PlotSeries>& series,
                    const PlotOptions& options);

}  // namespace psfm::io
