#include "psfm/io/svg_plot.h"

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

}  // namespace
}  // namespace psfm::io
