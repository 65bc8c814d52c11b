#include "psfm/presentation/pictures.h"

#include <algorithm>
#include <filesystem>
#include <numeric>

#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/presentation/svg_plot.h"
#include "psfm/io/text_input.h"

namespace psfm {

std::string ConvergenceSvg(const ReconstructionSummary& summary) {
  std::vector<io::PlotSeries> series;
  double offset = 0;  // each stage continues where the one before ended
  for (std::size_t k = 0; k < summary.stages.size(); ++k) {
    const StageSummary& stage = summary.stages[k];
    io::PlotSeries cost{stage.name + " (" + stage.method + ")", {}, {}};
    io::PlotSeries mean{"  mean error", {}, {}};
    cost.color = mean.color = static_cast<int>(k);
    mean.dashed = true;
    double last = offset;
    for (const IterationRecord& r : stage.history) {
      last = offset + r.iteration;
      cost.x.push_back(last);
      cost.y.push_back(r.normalized_cost_px);
      mean.x.push_back(last);
      mean.y.push_back(r.mean_error_px);
    }
    offset = last;
    series.push_back(std::move(cost));
    series.push_back(std::move(mean));
  }
  io::PlotOptions options;
  options.title = "convergence: normalized cost (solid), mean error (dashed)";
  options.x_label = "iteration (stages one after the other)";
  options.y_label = "pixels";
  options.log_y = true;
  options.width = 760;
  return io::FormatSvgPlot(series, options);
}

std::string VisibilitySvg(const Tracks& tracks) {
  // Tracks by first frame, then by length: the band structure of a video.
  std::vector<TrackIndex> order(static_cast<std::size_t>(tracks.num_tracks()));
  std::iota(order.begin(), order.end(), 0);
  std::vector<FrameIndex> first(order.size(), tracks.num_frames());
  for (const Observation& o : tracks.observations()) {
    first[static_cast<std::size_t>(o.track)] = std::min(first[static_cast<std::size_t>(o.track)], o.frame);
  }
  std::stable_sort(order.begin(), order.end(), [&](TrackIndex a, TrackIndex b) {
    if (first[a] != first[b]) return first[a] < first[b];
    return tracks.track_length(a) > tracks.track_length(b);
  });
  std::vector<TrackIndex> column(order.size());
  for (std::size_t c = 0; c < order.size(); ++c) column[static_cast<std::size_t>(order[c])] = static_cast<TrackIndex>(c);
  std::vector<std::pair<int, int>> cells;
  cells.reserve(static_cast<std::size_t>(tracks.num_observations()));
  for (const Observation& o : tracks.observations()) {
    cells.push_back({o.frame, column[static_cast<std::size_t>(o.track)]});
  }
  io::DensityOptions options;
  options.title = "visibility: " + std::to_string(tracks.num_frames()) + " frames x " +
                  std::to_string(tracks.num_tracks()) + " tracks, " +
                  std::to_string(static_cast<int>(100 * tracks.missing_fraction() + 0.5)) +
                  " % missing";
  options.x_label = "tracks (by first frame)";
  options.y_label = "frames";
  return io::FormatSvgDensity(tracks.num_frames(), tracks.num_tracks(), cells, options);
}

std::string ResidualsSvg(const Tracks& tracks, const Reconstruction& reconstruction) {
  // Through the lenses when there are: the observations are as they saw them.
  const std::vector<double> errors =
      ReprojectionErrors(tracks, reconstruction.cameras, reconstruction.points, reconstruction.lenses);
  // The axis ends at the 99.5th percentile, so that one gross error does not
  // squeeze the rest into the first bar; the tail is the last bar.
  std::vector<double> finite;
  for (double e : errors) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  double x_max = 0;
  if (!finite.empty()) {
    const std::size_t k = std::min(finite.size() - 1, static_cast<std::size_t>(0.995 * static_cast<double>(finite.size())));
    std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k), finite.end());
    x_max = finite[k];
  }
  io::PlotOptions options;
  options.title = "final reprojection errors (" + std::to_string(errors.size()) + " observations)";
  options.x_label = "error (px)";
  options.y_label = "observations";
  return io::FormatSvgHistogram(errors, 40, x_max, options);
}

namespace {

// Two pictures one above the other, as one SVG document.
std::string StackSvg(const std::string& top, int top_height, const std::string& bottom,
                     int bottom_height, int width) {
  auto placed = [](const std::string& svg, int y) {
    std::string out = svg;
    const std::size_t at = out.find("<svg ");
    if (at != std::string::npos) out.insert(at + 5, "y=\"" + std::to_string(y) + "\" ");
    return out;
  };
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) +
         "\" height=\"" + std::to_string(top_height + bottom_height) + "\">\n" + placed(top, 0) +
         placed(bottom, top_height) + "</svg>\n";
}

}  // namespace

std::string DistortionSvg(const Tracks& tracks, const Reconstruction& reconstruction) {
  const std::vector<RadialDistortion>& lenses = reconstruction.lenses;
  const int F = tracks.num_frames();
  // The radial curves: how far each lens moves a point, against its
  // undistorted distance from the centre, up to the frame's farthest
  // observation. At most 12 frames, spread over the sequence.
  std::vector<io::PlotSeries> curves;
  const int shown = std::min(F, 12);
  for (int i = 0; i < shown; ++i) {
    const FrameIndex f = shown > 1 ? static_cast<FrameIndex>(std::lround(
                                         static_cast<double>(i) * (F - 1) / (shown - 1)))
                                   : 0;
    const RadialDistortion& lens = lenses[f];
    double reach = 0.0;
    for (const Observation& o : tracks.frame_observations(f)) {
      reach = std::max(reach, (Vec2(o.x, o.y) - lens.centre).norm());
    }
    io::PlotSeries curve{"frame " + std::to_string(tracks.frame_info(f).label), {}, {}};
    for (int k = 0; k <= 50; ++k) {
      const double r = reach * k / 50.0, rho2 = (r / lens.unit) * (r / lens.unit);
      curve.x.push_back(r);
      curve.y.push_back(r * rho2 * (lens.k1 + lens.k2 * rho2));
    }
    curves.push_back(std::move(curve));
  }
  io::PlotOptions top;
  top.title = "radial distortion: displacement x_d - x_u along the radius" +
              std::string(F > shown ? " (12 frames of " + std::to_string(F) + ")" : "");
  top.x_label = "distance from the lens centre (px, undistorted)";
  top.y_label = "displacement (px)";
  top.width = 760;

  // The mean error by distance from the centre, with the lenses and, for the
  // same cameras and points, without them: the radial structure the lenses
  // took up.
  constexpr int kBins = 20;
  std::vector<double> with_sum(kBins, 0.0), without_sum(kBins, 0.0), count(kBins, 0.0);
  double reach = 0.0;
  for (const Observation& o : tracks.observations()) {
    reach = std::max(reach, (Vec2(o.x, o.y) - lenses[o.frame].centre).norm() / lenses[o.frame].unit);
  }
  for (const Observation& o : tracks.observations()) {
    const RadialDistortion& lens = lenses[o.frame];
    const Vec2 x(o.x, o.y);
    const Vec2 pinhole = Project(reconstruction.cameras[o.frame], Vec4(reconstruction.points.col(o.track)));
    const double with = (Distort(lens, pinhole) - x).norm(), without = (pinhole - x).norm();
    if (!std::isfinite(with) || !std::isfinite(without) || !(reach > 0.0)) continue;
    const int bin = std::min(kBins - 1, static_cast<int>(kBins * (x - lens.centre).norm() / lens.unit / reach));
    with_sum[bin] += with;
    without_sum[bin] += without;
    count[bin] += 1.0;
  }
  io::PlotSeries with{"with the lenses", {}, {}}, without{"without them", {}, {}};
  without.dashed = true;
  for (int b = 0; b < kBins; ++b) {
    if (count[b] == 0.0) continue;
    const double rho = reach * (b + 0.5) / kBins;
    with.x.push_back(rho);
    with.y.push_back(with_sum[b] / count[b]);
    without.x.push_back(rho);
    without.y.push_back(without_sum[b] / count[b]);
  }
  io::PlotOptions bottom;
  bottom.title = "mean reprojection error against the distance from the centre";
  bottom.x_label = "rho (distance / the lens's unit)";
  bottom.y_label = "mean error (px)";
  bottom.width = 760;
  return StackSvg(io::FormatSvgPlot(curves, top), top.height, io::FormatSvgPlot({with, without}, bottom),
                  bottom.height, top.width);
}

Status WriteReconstructionPictures(const std::string& dir, const Tracks& tracks,
                                   const ReconstructionSummary& summary,
                                   const Reconstruction& reconstruction,
                                   std::vector<std::string>* written) {
  const std::filesystem::path folder(dir);
  std::vector<std::pair<const char*, std::string>> pictures = {
      {"convergence.svg", ConvergenceSvg(summary)},
      {"visibility.svg", VisibilitySvg(tracks)},
      {"residuals.svg", ResidualsSvg(tracks, reconstruction)}};
  if (!reconstruction.lenses.empty()) {
    pictures.push_back({"distortion.svg", DistortionSvg(tracks, reconstruction)});
  }
  for (const auto& [name, text] : pictures) {
    const std::string path = (folder / name).string();
    if (Status s = io::WriteStringToFile(path, text); !s.ok()) return s;
    if (written != nullptr) written->push_back(path);
  }
  return Status();
}

}  // namespace psfm
