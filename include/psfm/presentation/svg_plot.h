// Pictures as self-contained SVG, without a plotting dependency: line plots
// (convergence curves in benchmarks and `psfm reconstruct`'s convergence.svg),
// histograms (residuals.svg) and density matrices (visibility.svg).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "psfm/core/status.h"

namespace psfm::io {

struct PlotSeries {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;  // non-finite or (log scale) non-positive values are gaps
  bool dashed = false;
  int color = -1;         // index into the palette; -1: the series' position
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

// Bars of the values' counts in `bins` equal bins over [0, x_max] (x_max <= 0:
// the largest finite value); values beyond x_max go into the last bin, which
// says so in its label; non-finite values are counted in the title's note.
// options.log_y scales the counts.
std::string FormatSvgHistogram(const std::vector<double>& values, int bins, double x_max,
                               const PlotOptions& options);

// A rows x cols 0/1 matrix given by its set cells (row, col), drawn as a
// raster of at most max_pixels_x by max_pixels_y cells: each drawn cell
// shades the fraction of set entries it covers, so a 192 x 2480 visibility
// matrix stays a small file. Row 0 at the top.
struct DensityOptions {
  std::string title, x_label, y_label;
  int max_cells_x = 400, max_cells_y = 200;
  int width = 720, height = 420;
};
std::string FormatSvgDensity(int rows, int cols, const std::vector<std::pair<int, int>>& cells,
                             const DensityOptions& options);

}  // namespace psfm::io
