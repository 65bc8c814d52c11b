// Reproduces Mahamud et al. Figures 1 and 2 on synthetic scene (a): mean and
// max training and test-view reprojection error and 3D error (after a 4x4
// projective alignment to the truth) against iteration, averaged over trials,
// for Sturm–Triggs and the convergent factorization F, each from unit and from
// epipolar initial depths.
//
//   bench_mahamud_figures [--trials 20] [--iterations 60] [--cap-angle 30] [--out bench-out/mahamud]
//
// --cap-angle: the full angle (degrees) of the cap of training camera centres.
//
// Writes DIR/curves.csv (one row per method, start, iteration: means over the
// trials), DIR/*.svg plots, and prints the table of final errors and
// iterations-to-1 % (first iteration whose mean training error is within 1 %
// of the final one, and within 1 % of the gap between start and final) as markdown.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "psfm/eval/point_error.h"
#include "psfm/eval/reprojection.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/presentation/svg_plot.h"
#include "psfm/io/text_input.h"
#include "psfm/synthetic/scenes.h"

namespace {

struct Curves {
  std::vector<double> train_mean, train_max, test_mean, test_max, error3d, cost;
  std::vector<int> count;
  void Add(std::size_t k, double tm, double tx, double sm, double sx, double e3, double c) {
    if (train_mean.size() <= k) {
      for (auto* v : {&train_mean, &train_max, &test_mean, &test_max, &error3d, &cost}) v->resize(k + 1, 0.0);
      count.resize(k + 1, 0);
    }
    train_mean[k] += tm, train_max[k] += tx, test_mean[k] += sm, test_max[k] += sx;
    error3d[k] += e3, cost[k] += c;
    ++count[k];
  }
  double Mean(const std::vector<double>& v, std::size_t k) const { return v[k] / count[k]; }
};

}  // namespace

int main(int argc, char** argv) {
  int trials = 20, iterations = 60;
  double cap_angle_deg = psfm::MahamudSceneOptions().cap_angle_deg;
  std::string out_dir = "bench-out/mahamud";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--trials") trials = std::atoi(argv[i + 1]);
    else if (a == "--iterations") iterations = std::atoi(argv[i + 1]);
    else if (a == "--out") out_dir = argv[i + 1];
    else if (a == "--cap-angle") cap_angle_deg = std::atof(argv[i + 1]);
    else {
      std::cerr << "unknown option " << a << "\n";
      return 2;
    }
  }
  std::filesystem::create_directories(out_dir);
  using Runner = psfm::ProjectiveFactorizationSummary (*)(const psfm::ProjectiveFactorizationOptions&,
                                                          const psfm::Tracks&, psfm::Cameras*,
                                                          psfm::Points4*);
  const std::vector<std::pair<std::string, Runner>> methods = {
      {"sturm-triggs", psfm::RunSturmTriggs}, {"factorization", psfm::RunConvergentFactorization}};
  const std::vector<psfm::InitialDepths> starts = {psfm::InitialDepths::kUnit,
                                                   psfm::InitialDepths::kEpipolar};
  std::map<std::string, Curves> curves;
  std::vector<std::string> order;
  for (const auto& [name, run] : methods) {
    for (psfm::InitialDepths start : starts) {
      const std::string key = name + "/" + psfm::ToString(start);
      order.push_back(key);
      Curves& c = curves[key];
      for (int trial = 0; trial < trials; ++trial) {
        psfm::MahamudSceneOptions scene_options;
        scene_options.cap_angle_deg = cap_angle_deg;
        const psfm::SyntheticScene scene = psfm::MakeMahamudScene(scene_options, 1000 + trial);
        psfm::ProjectiveFactorizationOptions options;
        options.max_iterations = iterations;
        options.function_tolerance = 0;
        options.initial_depths = start;
        options.observer = [&](const psfm::IterationRecord& r, const psfm::Cameras&,
                               const psfm::Points4& points) {
          const psfm::Result<psfm::ErrorStats> test = psfm::TestViewStats(scene.test_tracks, points);
          const psfm::Result<psfm::PointErrorStats> e3 =
              psfm::PointErrorAfterProjectiveAlignment(points, scene.points);
          c.Add(static_cast<std::size_t>(r.iteration), r.mean_error_px, r.max_error_px,
                test.ok() ? test->mean_px : NAN, test.ok() ? test->max_px : NAN,
                e3.ok() ? e3->mean : NAN, r.cost);
        };
        psfm::Cameras cameras;
        psfm::Points4 points;
        run(options, scene.tracks, &cameras, &points);
      }
    }
  }

  std::string csv = "method,start,iteration,E,train_mean_px,train_max_px,test_mean_px,test_max_px,error3d_mean\n";
  std::cout << "| method | start | train mean px | train max px | test mean px | test max px | 3D error | iterations to 1 % | to 1 % of the gap |\n"
               "|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& key : order) {
    const Curves& c = curves[key];
    const std::size_t last = c.train_mean.size() - 1;
    const double final_train = c.Mean(c.train_mean, last);
    int to_one_percent = -1, to_one_percent_of_gap = -1;
    const double initial_train = c.Mean(c.train_mean, 0);
    for (std::size_t k = 0; k <= last; ++k) {
      const std::string method = key.substr(0, key.find('/')), start = key.substr(key.find('/') + 1);
      char row[512];
      std::snprintf(row, sizeof row, "%s,%s,%zu,%.10g,%.6f,%.6f,%.6f,%.6f,%.6f\n", method.c_str(),
                    start.c_str(), k, c.Mean(c.cost, k), c.Mean(c.train_mean, k), c.Mean(c.train_max, k),
                    c.Mean(c.test_mean, k), c.Mean(c.test_max, k), c.Mean(c.error3d, k));
      csv += row;
      if (to_one_percent < 0 && std::abs(c.Mean(c.train_mean, k) - final_train) <= 0.01 * final_train) {
        to_one_percent = static_cast<int>(k);
      }
      if (to_one_percent_of_gap < 0 &&
          c.Mean(c.train_mean, k) - final_train <= 0.01 * (initial_train - final_train)) {
        to_one_percent_of_gap = static_cast<int>(k);
      }
    }
    const std::string method = key.substr(0, key.find('/')), start = key.substr(key.find('/') + 1);
    std::printf("| %s | %s | %.3f | %.3f | %.3f | %.3f | %.3f | %d | %d |\n", method.c_str(),
                start.c_str(), final_train, c.Mean(c.train_max, last), c.Mean(c.test_mean, last),
                c.Mean(c.test_max, last), c.Mean(c.error3d, last), to_one_percent,
                to_one_percent_of_gap);
  }
  psfm::io::WriteStringToFile(out_dir + "/curves.csv", csv);

  struct Panel {
    std::string file, title;
    std::vector<double> Curves::*field;
  };
  const std::vector<Panel> panels = {
      {"train_mean.svg", "mean training reprojection error (px)", &Curves::train_mean},
      {"train_max.svg", "max training reprojection error (px)", &Curves::train_max},
      {"test_mean.svg", "mean test-view reprojection error (px)", &Curves::test_mean},
      {"test_max.svg", "max test-view reprojection error (px)", &Curves::test_max},
      {"error3d.svg", "mean 3D error after projective alignment", &Curves::error3d}};
  for (const Panel& panel : panels) {
    std::vector<psfm::io::PlotSeries> series;
    for (const std::string& key : order) {
      const Curves& c = curves[key];
      psfm::io::PlotSeries s;
      s.label = key;
      for (std::size_t k = 0; k < c.count.size(); ++k) {
        s.x.push_back(static_cast<double>(k));
        s.y.push_back(c.Mean(c.*(panel.field), k));
      }
      series.push_back(s);
    }
    psfm::io::PlotOptions options;
    options.title = panel.title + ", scene (a), " + std::to_string(trials) + " trials";
    options.x_label = "iteration";
    options.y_label = "error";
    options.log_y = true;
    psfm::io::WriteSvgPlot(out_dir + "/" + panel.file, series, options);
  }
  std::cerr << "wrote " << out_dir << "/curves.csv and " << panels.size() << " plots\n";
  return 0;
}
