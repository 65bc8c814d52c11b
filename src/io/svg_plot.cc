#include "psfm/io/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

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

std::string Number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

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
    const std::string color = kColors[k % (sizeof kColors / sizeof kColors[0])];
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
      out += "<path d=\"" + path + "\" fill=\"none\" stroke=\"" + color + "\" stroke-width=\"1.5\"/>\n";
    }
    const double ly = top + 14 + 18 * static_cast<double>(k);
    out += "<line x1=\"" + Fixed(left + pw + 10) + "\" y1=\"" + Fixed(ly - 4) + "\" x2=\"" +
           Fixed(left + pw + 30) + "\" y2=\"" + Fixed(ly - 4) + "\" stroke=\"" + color +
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

}  // namespace psfm::io
