#include "psfm/presentation/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "psfm/core/format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

constexpr const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                   "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Number(double v) { return SignificantDigits(v, 4); }

std::string Fixed(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f", v);
  return buffer;
}

// About five round tick values covering [lo, hi].
std::vector<double> LinearTicks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 5;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * span; t += step) ticks.push_back(t);
  return ticks;
}

}  // namespace

std::string FormatSvgPlot(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  const double left = 70, right = 200, top = 36, bottom = 48;
  const double W = options.width, H = options.height;
  const double pw = W - left - right, ph = H - top - bottom;
  auto usable = [&](double y) { return std::isfinite(y) && (!options.log_y || y > 0); };
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const PlotSeries& s : series) {
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !usable(s.y[i])) continue;
      const double y = options.log_y ? std::log10(s.y[i]) : s.y[i];
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, y);
      y_hi = std::max(y_hi, y);
    }
  }
  if (!(x_lo <= x_hi)) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  if (x_hi == x_lo) x_hi = x_lo + 1;
  if (y_hi == y_lo) y_lo -= 0.5, y_hi += 0.5;
  if (options.log_y) {
    y_lo = std::floor(y_lo);
    y_hi = std::ceil(y_hi);
    if (y_hi == y_lo) y_hi += 1;
  } else {
    const double pad = 0.05 * (y_hi - y_lo);
    y_lo -= pad;
    y_hi += pad;
  }
  auto sx = [&](double x) { return left + (x - x_lo) / (x_hi - x_lo) * pw; };
  auto sy = [&](double y) { return top + (1 - (y - y_lo) / (y_hi - y_lo)) * ph; };

  std::string out;
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Number(W) + "\" height=\"" +
         Number(H) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  out += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  out += "<text x=\"" + Fixed(left + pw / 2) + "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">" +
         Escape(options.title) + "</text>\n";
  out += "<rect x=\"" + Fixed(left) + "\" y=\"" + Fixed(top) + "\" width=\"" + Fixed(pw) +
         "\" height=\"" + Fixed(ph) + "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double t : LinearTicks(x_lo, x_hi)) {
    out += "<line x1=\"" + Fixed(sx(t)) + "\" y1=\"" + Fixed(top + ph) + "\" x2=\"" + Fixed(sx(t)) +
           "\" y2=\"" + Fixed(top + ph + 4) + "\" stroke=\"black\"/>";
    out += "<text x=\"" + Fixed(sx(t)) + "\" y=\"" + Fixed(top + ph + 16) +
           "\" text-anchor=\"middle\">" + Number(t) + "</text>\n";
  }
  std::vector<double> y_ticks;
  if (options.log_y) {
    const double step = std::max(1.0, std::floor((y_hi - y_lo) / 6));
    for (double e = y_lo; e <= y_hi + 1e-9; e += step) {
      y_ticks.push_back(e);
      // Few decades: mark 2 and 5 within each as well.
      if (y_hi - y_lo <= 2 && e < y_hi - 1e-9) {
        y_ticks.push_back(e + std::log10(2.0));
        y_ticks.push_back(e + std::log10(5.0));
      }
    }
  } else {
    y_ticks = LinearTicks(y_lo, y_hi);
  }
  for (double t : y_ticks) {
    out += "<line x1=\"" + Fixed(left) + "\" y1=\"" + Fixed(sy(t)) + "\" x2=\"" + Fixed(left + pw) +
           "\" y2=\"" + Fixed(sy(t)) + "\" stroke=\"#ddd\"/>";
    out += "<text x=\"" + Fixed(left - 6) + "\" y=\"" + Fixed(sy(t) + 4) + "\" text-anchor=\"end\">" +
           (options.log_y ? Number(std::pow(10.0, t)) : Number(t)) + "</text>\n";
  }
  out += "<text x=\"" + Fixed(left + pw / 2) + "\" y=\"" + Fixed(H - 10) +
         "\" text-anchor=\"middle\">" + Escape(options.x_label) + "</text>\n";
  out += "<text transform=\"translate(16," + Fixed(top + ph / 2) +
         ") rotate(-90)\" text-anchor=\"middle\">" + Escape(options.y_label) + "</text>\n";
  for (std::size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    const std::size_t palette = s.color >= 0 ? static_cast<std::size_t>(s.color) : k;
    const std::string color = kColors[palette % (sizeof kColors / sizeof kColors[0])];
    const std::string dash = s.dashed ? "\" stroke-dasharray=\"5,3" : "";
    std::string path;
    bool pen_down = false;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !usable(s.y[i])) {
        pen_down = false;
        continue;
      }
      const double y = options.log_y ? std::log10(s.y[i]) : s.y[i];
      path += (pen_down ? "L" : "M") + Fixed(sx(s.x[i])) + "," + Fixed(sy(y)) + " ";
      pen_down = true;
    }
    if (!path.empty()) {
      out += "<path d=\"" + path + "\" fill=\"none\" stroke=\"" + color + dash +
             "\" stroke-width=\"1.5\"/>\n";
    }
    // A lone point (a closed-form stage, a one-record series) draws no line:
    // mark every point that has no finite neighbour.
    const std::size_t n = std::min(s.x.size(), s.y.size());
    auto finite_at = [&](std::size_t i) { return std::isfinite(s.x[i]) && usable(s.y[i]); };
    for (std::size_t i = 0; i < n; ++i) {
      if (!finite_at(i) || (i > 0 && finite_at(i - 1)) || (i + 1 < n && finite_at(i + 1))) continue;
      const double y = options.log_y ? std::log10(s.y[i]) : s.y[i];
      out += "<circle cx=\"" + Fixed(sx(s.x[i])) + "\" cy=\"" + Fixed(sy(y)) + "\" r=\"3\" fill=\"" +
             (s.dashed ? std::string("white") : color) + "\" stroke=\"" + color + "\"/>\n";
    }
    const double ly = top + 14 + 18 * static_cast<double>(k);
    out += "<line x1=\"" + Fixed(left + pw + 10) + "\" y1=\"" + Fixed(ly - 4) + "\" x2=\"" +
           Fixed(left + pw + 30) + "\" y2=\"" + Fixed(ly - 4) + "\" stroke=\"" + color + dash +
           "\" stroke-width=\"2\"/>";
    out += "<text x=\"" + Fixed(left + pw + 34) + "\" y=\"" + Fixed(ly) + "\">" + Escape(s.label) +
           "</text>\n";
  }
  out += "</svg>\n";
  return out;
}

Status WriteSvgPlot(const std::string& path, const std::vector<PlotSeries>& series,
                    const PlotOptions& options) {
  return WriteStringToFile(path, FormatSvgPlot(series, options));
}

namespace {

std::string SvgHeader(double W, double H) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + Number(W) + "\" height=\"" +
         Number(H) + "\" font-family=\"sans-serif\" font-size=\"12\">\n" +
         "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

std::string Text(double x, double y, const std::string& anchor, const std::string& text,
                 const std::string& extra = "") {
  return "<text x=\"" + Fixed(x) + "\" y=\"" + Fixed(y) + "\" text-anchor=\"" + anchor + "\"" +
         extra + ">" + Escape(text) + "</text>\n";
}

std::string VerticalLabel(double x, double y, const std::string& text) {
  return "<text transform=\"translate(" + Fixed(x) + "," + Fixed(y) +
         ") rotate(-90)\" text-anchor=\"middle\">" + Escape(text) + "</text>\n";
}

}  // namespace

std::string FormatSvgHistogram(const std::vector<double>& values, int bins, double x_max,
                               const PlotOptions& options) {
  bins = std::max(1, bins);
  std::size_t nonfinite = 0;
  double largest = 0.0;
  for (double v : values) {
    if (!std::isfinite(v)) {
      ++nonfinite;
      continue;
    }
    largest = std::max(largest, v);
  }
  const bool clipped = x_max > 0 && largest > x_max;
  const double hi = x_max > 0 ? x_max : (largest > 0 ? largest : 1.0);
  std::vector<std::size_t> counts(static_cast<std::size_t>(bins), 0);
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    const double position = std::max(0.0, v) / hi * bins;
    ++counts[static_cast<std::size_t>(std::min<double>(bins - 1, std::floor(position)))];
  }
  std::size_t top_count = 1;
  for (std::size_t c : counts) top_count = std::max(top_count, c);

  const double left = 70, right = 30, top = 36, bottom = 48;
  const double W = options.width, H = options.height;
  const double pw = W - left - right, ph = H - top - bottom;
  const double y_hi = options.log_y ? std::ceil(std::log10(static_cast<double>(top_count)) + 1e-12)
                                    : static_cast<double>(top_count) * 1.05;
  auto bar_height = [&](std::size_t c) {
    if (c == 0) return 0.0;
    // log scale: 1 sits on the axis' floor of 10^-0.3 so that a single count shows.
    return options.log_y ? (std::log10(static_cast<double>(c)) + 0.3) / (y_hi + 0.3) * ph
                         : static_cast<double>(c) / y_hi * ph;
  };
  std::string title = options.title;
  if (nonfinite > 0) title += " (" + std::to_string(nonfinite) + " not finite, not shown)";
  std::string out = SvgHeader(W, H);
  out += Text(left + pw / 2, 20, "middle", title, " font-size=\"14\"");
  if (options.log_y) {
    for (double e = 0; e <= y_hi + 1e-9; e += 1) {
      const double y = top + ph - (e + 0.3) / (y_hi + 0.3) * ph;
      out += "<line x1=\"" + Fixed(left) + "\" y1=\"" + Fixed(y) + "\" x2=\"" + Fixed(left + pw) +
             "\" y2=\"" + Fixed(y) + "\" stroke=\"#ddd\"/>";
      out += Text(left - 6, y + 4, "end", Number(std::pow(10.0, e)));
    }
  } else {
    for (double t : LinearTicks(0, y_hi)) {
      const double y = top + ph - t / y_hi * ph;
      out += "<line x1=\"" + Fixed(left) + "\" y1=\"" + Fixed(y) + "\" x2=\"" + Fixed(left + pw) +
             "\" y2=\"" + Fixed(y) + "\" stroke=\"#ddd\"/>";
      out += Text(left - 6, y + 4, "end", Number(t));
    }
  }
  const double bar_width = pw / bins;
  for (int b = 0; b < bins; ++b) {
    const double h = bar_height(counts[static_cast<std::size_t>(b)]);
    if (h <= 0) continue;
    out += "<rect x=\"" + Fixed(left + b * bar_width) + "\" y=\"" + Fixed(top + ph - h) +
           "\" width=\"" + Fixed(std::max(0.5, bar_width - 1)) + "\" height=\"" + Fixed(h) +
           "\" fill=\"" + kColors[0] + "\"/>\n";
  }
  out += "<rect x=\"" + Fixed(left) + "\" y=\"" + Fixed(top) + "\" width=\"" + Fixed(pw) +
         "\" height=\"" + Fixed(ph) + "\" fill=\"none\" stroke=\"black\"/>\n";
  for (double t : LinearTicks(0, hi)) {
    const double x = left + t / hi * pw;
    out += "<line x1=\"" + Fixed(x) + "\" y1=\"" + Fixed(top + ph) + "\" x2=\"" + Fixed(x) +
           "\" y2=\"" + Fixed(top + ph + 4) + "\" stroke=\"black\"/>";
    out += Text(x, top + ph + 16, "middle", Number(t));
  }
  if (clipped) {
    out += Text(left + pw - 4, top + 14, "end", "last bar: all values >= " + Number(hi * (bins - 1) / bins));
  }
  out += Text(left + pw / 2, H - 10, "middle", options.x_label);
  out += VerticalLabel(16, top + ph / 2, options.y_label);
  out += "</svg>\n";
  return out;
}

std::string FormatSvgDensity(int rows, int cols, const std::vector<std::pair<int, int>>& cells,
                             const DensityOptions& options) {
  rows = std::max(rows, 1);
  cols = std::max(cols, 1);
  const int nx = std::max(1, std::min(cols, options.max_cells_x));
  const int ny = std::max(1, std::min(rows, options.max_cells_y));
  // Cell (i, j) of the raster covers rows [i·rows/ny, (i+1)·rows/ny) and the
  // same for columns; its shade is the set fraction of what it covers.
  std::vector<double> filled(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), 0.0);
  for (const auto& [r, c] : cells) {
    if (r < 0 || r >= rows || c < 0 || c >= cols) continue;
    const int i = static_cast<int>(static_cast<std::int64_t>(r) * ny / rows);
    const int j = static_cast<int>(static_cast<std::int64_t>(c) * nx / cols);
    filled[static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j)] += 1.0;
  }
  auto span = [](int k, int n, int total) {
    return static_cast<double>((static_cast<std::int64_t>(k + 1) * total + n - 1) / n -
                               (static_cast<std::int64_t>(k) * total + n - 1) / n);
  };
  const double left = 70, right = 20, top = 36, bottom = 48;
  const double W = options.width, H = options.height;
  const double pw = W - left - right, ph = H - top - bottom;
  const double cw = pw / nx, ch = ph / ny;
  std::string out = SvgHeader(W, H);
  out += Text(left + pw / 2, 20, "middle", options.title, " font-size=\"14\"");
  // One rectangle per run of equal shade along a row: a video's band of
  // tracks is a few runs per row, not a rectangle per cell.
  auto shade = [&](int i, int j) -> std::string {
    const double count =
        filled[static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j)];
    if (count <= 0) return "";
    const double covered = span(i, ny, rows) * span(j, nx, cols);
    const double fraction = covered > 0 ? std::min(1.0, count / covered) : 1.0;
    const int level = static_cast<int>(std::lround(255 * (1 - fraction)));
    char color[8];
    std::snprintf(color, sizeof color, "#%02x%02x%02x", level, level, 255);
    if (level >= 250) std::snprintf(color, sizeof color, "#e8e8ff");
    return color;
  };
  for (int i = 0; i < ny; ++i) {
    for (int j = 0; j < nx;) {
      const std::string color = shade(i, j);
      int end = j + 1;
      while (end < nx && shade(i, end) == color) ++end;
      if (!color.empty()) {
        out += "<rect x=\"" + Fixed(left + j * cw) + "\" y=\"" + Fixed(top + i * ch) +
               "\" width=\"" + Fixed((end - j) * cw + 0.05) + "\" height=\"" + Fixed(ch + 0.05) +
               "\" fill=\"" + color + "\"/>\n";
      }
      j = end;
    }
  }
  out += "<rect x=\"" + Fixed(left) + "\" y=\"" + Fixed(top) + "\" width=\"" + Fixed(pw) +
         "\" height=\"" + Fixed(ph) + "\" fill=\"none\" stroke=\"black\"/>\n";
  out += Text(left, top + ph + 16, "start", "0");
  out += Text(left + pw, top + ph + 16, "end", std::to_string(cols));
  out += Text(left - 6, top + 10, "end", "0");
  out += Text(left - 6, top + ph, "end", std::to_string(rows));
  out += Text(left + pw / 2, H - 10, "middle", options.x_label);
  out += VerticalLabel(16, top + ph / 2, options.y_label);
  out += "</svg>\n";
  return out;
}

}  // namespace psfm::io
