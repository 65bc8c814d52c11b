#include "psfm/presentation/svg_plot.h"

#include <cmath>

#include "support/test_support.h"

namespace psfm::io {
namespace {

using ::testing::HasSubstr;

TEST(SvgPlot, DrawsEverySeriesWithLegendAndEscapesText) {
  PlotSeries a{"sturm-triggs <unit>", {0, 1, 2}, {4, 2, 1}};
  PlotSeries b{"factorization", {0, 1, 2}, {3, NAN, 1}};  // a gap
  PlotOptions options;
  options.title = "E & errors";
  options.log_y = true;
  const std::string svg = FormatSvgPlot({a, b}, options);
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("</svg>"));
  EXPECT_THAT(svg, HasSubstr("sturm-triggs &lt;unit&gt;"));
  EXPECT_THAT(svg, HasSubstr("E &amp; errors"));
  // Two paths; the second broken by the NaN into two pieces (two M commands).
  std::size_t paths = 0, pos = 0;
  while ((pos = svg.find("<path d=\"", pos)) != std::string::npos) ++paths, ++pos;
  EXPECT_EQ(paths, 2u);
  const std::size_t second = svg.rfind("<path d=\"");
  const std::string d = svg.substr(second, svg.find('"', second + 9) - second);
  EXPECT_EQ(std::count(d.begin(), d.end(), 'M'), 2);
}

TEST(SvgPlot, EmptyAndConstantSeriesDoNotBreakTheScale) {
  EXPECT_THAT(FormatSvgPlot({}, {}), HasSubstr("</svg>"));
  const std::string svg = FormatSvgPlot({{"flat", {0, 1}, {2, 2}}}, {});
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
}

TEST(SvgPlot, DashedSeriesAndFixedColours) {
  PlotSeries a{"cost", {0, 1}, {2, 1}};
  PlotSeries b{"mean", {0, 1}, {3, 1}};
  b.dashed = true;
  b.color = 0;
  const std::string svg = FormatSvgPlot({a, b}, {});
  // Both in the first colour; only the second (and its legend line) dashed.
  std::size_t first_colour = 0, pos = 0;
  while ((pos = svg.find("stroke=\"#1f77b4", pos)) != std::string::npos) ++first_colour, ++pos;
  EXPECT_EQ(first_colour, 4u);
  std::size_t dashes = 0;
  pos = 0;
  while ((pos = svg.find("stroke-dasharray", pos)) != std::string::npos) ++dashes, ++pos;
  EXPECT_EQ(dashes, 2u);
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0, pos = 0;
  while ((pos = text.find(what, pos)) != std::string::npos) ++n, ++pos;
  return n;
}

TEST(SvgHistogram, OneBarPerNonEmptyBinAndClippedTail) {
  // 0.1 and 0.2 in bin 0, 0.6 in bin 1 of [0, 1) with 2 bins; 5 beyond x_max
  // lands in the last bin, which is labelled; the NaN is noted.
  const std::string svg =
      FormatSvgHistogram({0.1, 0.2, 0.6, 5.0, NAN}, 2, 1.0, PlotOptions{"errors", "px", "n"});
  EXPECT_EQ(Count(svg, "fill=\"#1f77b4\""), 2u);
  EXPECT_THAT(svg, HasSubstr("last bar: all values &gt;= 0.5"));
  EXPECT_THAT(svg, HasSubstr("1 not finite"));
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  // Bins of 2 and 2 (linear scale): two bars of the same height.
  std::vector<std::string> heights;
  for (std::size_t bar = 0; (bar = svg.find("fill=\"#1f77b4\"", bar)) != std::string::npos; ++bar) {
    const std::size_t pos = svg.rfind("height=\"", bar);
    heights.push_back(svg.substr(pos + 8, svg.find('"', pos + 8) - pos - 8));
  }
  ASSERT_GE(heights.size(), 2u);
  EXPECT_EQ(heights[0], heights[1]);
  PlotOptions log;
  log.log_y = true;
  EXPECT_THAT(FormatSvgHistogram({}, 10, 0, log), HasSubstr("</svg>"));
}

TEST(SvgDensity, BinsLargeMatricesAndShadesByFraction) {
  // 4 x 4, the diagonal set, drawn on 2 x 2 cells: two cells half full.
  std::vector<std::pair<int, int>> diagonal = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  DensityOptions options;
  options.max_cells_x = 2;
  options.max_cells_y = 2;
  const std::string svg = FormatSvgDensity(4, 4, diagonal, options);
  EXPECT_EQ(Count(svg, "fill=\"#8080ff\""), 2u);
  // A full 3 x 5 matrix on its own cells: one fully shaded run per row, as
  // wide as the plot (720 − 70 − 20 = 630 px, plus the 0.05 overlap).
  std::vector<std::pair<int, int>> full;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 5; ++c) full.push_back({r, c});
  const std::string runs = FormatSvgDensity(3, 5, full, {});
  EXPECT_EQ(Count(runs, "fill=\"#0000ff\""), 3u);
  EXPECT_EQ(Count(runs, "width=\"630.0\""), 4u);  // three runs and the frame
  // Out-of-range cells are ignored, not drawn.
  EXPECT_EQ(Count(FormatSvgDensity(2, 2, {{5, 5}, {-1, 0}}, {}), "fill=\"#"), 0u);
}

}  // namespace
}  // namespace psfm::io
