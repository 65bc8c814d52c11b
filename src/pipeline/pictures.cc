#include "psfm/pipeline/pictures.h"

#include <algorithm>
#include <filesystem>
#include <numeric>

#include "psfm/eval/reprojection.h"
#include "psfm/io/svg_plot.h"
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
  const std::vector<double> errors =
      ReprojectionErrors(tracks, reconstruction.cameras, reconstruction.points);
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

Status WriteReconstructionPictures(const std::string& dir, const Tracks& tracks,
                                   const ReconstructionSummary& summary,
                                   const Reconstruction& reconstruction,
                                   std::vector<std::string>* written) {
  const std::filesystem::path folder(dir);
  const std::pair<const char*, std::string> pictures[] = {
      {"convergence.svg", ConvergenceSvg(summary)},
      {"visibility.svg", VisibilitySvg(tracks)},
      {"residuals.svg", ResidualsSvg(tracks, reconstruction)}};
  for (const auto& [name, text] : pictures) {
    const std::string path = (folder / name).string();
    if (Status s = io::WriteStringToFile(path, text); !s.ok()) return s;
    if (written != nullptr) written->push_back(path);
  }
  return Status();
}

}  // namespace psfm
