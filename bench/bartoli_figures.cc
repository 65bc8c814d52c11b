// Bartoli 2002, §5, Figures 1–2 and Table 2, in one run: scene (b) (50 points
// in a 1 m ball, cameras 10 m away, 1 m baseline, f = 1000 px) with 2 and 10
// views, image noise 0.5 to 3 px, started as the paper starts (8-point F,
// canonic cameras, optimal triangulation, further views by linear resection),
// then bundle adjustment in each gauge from the same start. Per view count,
// noise and gauge, over the trials: median time to convergence, iterations,
// time per iteration, final normalized cost, how often the gauge reached
// the lowest cost any gauge found on that trial (to 1e-6), and the median
// over trials of its time divided by ORTHO's on the same trial (a ratio
// taken within a trial, so that the machine's load cancels). Then Figure 2(b):
// the median normalized cost against the median time after each iteration, at
// 0.5 px (writes DIR/bartoli_convergence_{2,10}.svg and .csv).
//
// The reference views of ORTHO and PARFREE: psfm's automatic choice, or with
// --paper-pair views 0 and 1 as in the paper.
//
//   bench_bartoli_figures [--trials 100] [--out DIR] [--paper-pair]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/ba/bundle_adjustment.h"
#include "psfm/initialization/two_view_initialization.h"
#include "psfm/presentation/svg_plot.h"
#include "psfm/synthetic/scenes.h"

#include "gauge_variants.h"

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

using psfm_bench::kGaugeVariants;
using psfm_bench::kNumGaugeVariants;

}  // namespace

int main(int argc, char** argv) {
  psfm_bench::QuietCeresLogging(argv[0]);
  int trials = 100;
  std::string out_dir = "bench-out/bartoli";
  bool paper_pair = false;  // the paper's reference views 0 and 1, not psfm's choice
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) trials = std::atoi(argv[++i]);
    if (a == "--out" && i + 1 < argc) out_dir = argv[++i];
    if (a == "--paper-pair") paper_pair = true;
  }
  std::system(("mkdir -p '" + out_dir + "'").c_str());
  std::printf("views,noise_px,gauge,parameters,median_time_ms,median_iterations,median_ms_per_iteration,"
              "median_final_px,at_best_fraction,failures,median_time_ratio_to_ortho,"
              "median_jacobian_ms_per_iteration\n");
  for (int views : {2, 10}) {
    for (double noise : {0.5, 1.0, 1.5, 2.0, 2.5, 3.0}) {
      struct Runs {
        std::vector<double> time_ms, iterations, ms_per_iteration, final_px, time_ratio,
            jacobian_ms_per_iteration;
        int at_best = 0, failures = 0, parameters = 0;
      };
      std::map<int, Runs> runs;
      // Figure 2(b) at 0.5 px: per gauge, per iteration, the costs and times.
      std::map<int, std::vector<std::vector<double>>> curve_cost, curve_time;
      for (int trial = 0; trial < trials; ++trial) {
        psfm::BartoliSceneOptions scene_options;
        scene_options.num_views = views;
        scene_options.noise_px = noise;
        const psfm::SyntheticScene scene = psfm::MakeBartoliScene(scene_options, 1000 + trial);
        psfm::Cameras start_cameras;
        psfm::Points4 start_points;
        psfm::TwoViewInitializationOptions init;
        init.first_frame = 0;
        init.second_frame = 1;
        if (!psfm::RunTwoViewInitialization(init, scene.tracks, &start_cameras, &start_points)
                 .IsSolutionUsable()) {
          for (int g = 0; g < kNumGaugeVariants; ++g) ++runs[g].failures;
          continue;
        }
        std::map<int, double> final_px, time_ms;
        double best = 1e300;
        for (int g = 0; g < kNumGaugeVariants; ++g) {
          psfm::Cameras cameras = start_cameras;
          psfm::Points4 points = start_points;
          psfm::BundleAdjustmentOptions options = kGaugeVariants[g].Options();
          options.linear_solver = psfm::BundleLinearSolver::kDenseSchur;
          if (paper_pair) options.reference_frames = {0, 1};
          const bool curve = noise == 0.5;
          options.record_normalized_cost = curve;
          const psfm::BundleAdjustmentSummary s =
              psfm::RunBundleAdjustment(options, scene.tracks, &cameras, &points);
          Runs& r = runs[g];
          if (!s.IsSolutionUsable()) {
            ++r.failures;
            continue;
          }
          r.parameters = s.num_parameters;
          r.time_ms.push_back(1e3 * s.solver_time_s);
          r.iterations.push_back(s.iterations);
          r.ms_per_iteration.push_back(1e3 * s.solver_time_s / std::max(1, s.iterations));
          // Ceres' Jacobian evaluation alone: where the manifolds' cost shows.
          r.jacobian_ms_per_iteration.push_back(1e3 * s.jacobian_time_s / std::max(1, s.iterations));
          r.final_px.push_back(s.final_normalized_cost_px);
          final_px[g] = s.final_normalized_cost_px;
          time_ms[g] = 1e3 * s.solver_time_s;
          best = std::min(best, s.final_normalized_cost_px);
          if (curve) {
            auto& costs = curve_cost[g];
            auto& times = curve_time[g];
            for (std::size_t k = 0; k < s.history.size(); ++k) {
              if (costs.size() <= k) costs.resize(k + 1), times.resize(k + 1);
              costs[k].push_back(s.history[k].normalized_cost_px);
              times[k].push_back(1e3 * s.history[k].time_s);
            }
          }
        }
        for (const auto& [g, px] : final_px) runs[g].at_best += px <= best * (1 + 1e-6);
        if (time_ms.count(0)) {
          for (const auto& [g, t] : time_ms) runs[g].time_ratio.push_back(t / time_ms[0]);
        }
      }
      for (int g = 0; g < kNumGaugeVariants; ++g) {
        const Runs& r = runs[g];
        std::printf("%d,%.1f,%s,%d,%.3f,%.1f,%.4f,%.6f,%.2f,%d,%.3f,%.4f\n", views, noise,
                    kGaugeVariants[g].name, r.parameters, Median(r.time_ms), Median(r.iterations),
                    Median(r.ms_per_iteration), Median(r.final_px),
                    static_cast<double>(r.at_best) / trials, r.failures, Median(r.time_ratio),
                    Median(r.jacobian_ms_per_iteration));
      }
      std::fflush(stdout);
      if (noise == 0.5) {
        // Records past a run's end repeat nothing: the median at iteration k is
        // over the runs that got that far, drawn while at least half did.
        std::vector<psfm::io::PlotSeries> series;
        FILE* csv = std::fopen((out_dir + "/bartoli_convergence_" + std::to_string(views) + ".csv").c_str(), "w");
        if (csv) std::fprintf(csv, "gauge,iteration,median_time_ms,median_normalized_cost_px,runs\n");
        for (int g = 0; g < kNumGaugeVariants; ++g) {
          psfm::io::PlotSeries s;
          s.label = kGaugeVariants[g].name;
          for (std::size_t k = 0; k < curve_cost[g].size(); ++k) {
            if (2 * curve_cost[g][k].size() < static_cast<std::size_t>(trials)) break;
            s.x.push_back(Median(curve_time[g][k]));
            s.y.push_back(Median(curve_cost[g][k]));
            if (csv) {
              std::fprintf(csv, "%s,%zu,%.4f,%.6f,%zu\n", s.label.c_str(), k, s.x.back(), s.y.back(),
                           curve_cost[g][k].size());
            }
          }
          series.push_back(s);
        }
        if (csv) std::fclose(csv);
        psfm::io::PlotOptions plot;
        plot.title = "Bartoli Fig. 2(b): " + std::to_string(views) + " views, 0.5 px noise (medians)";
        plot.x_label = "time (ms)";
        plot.y_label = "normalized cost (px)";
        plot.log_y = true;
        psfm::io::WriteSvgPlot(out_dir + "/bartoli_convergence_" + std::to_string(views) + ".svg",
                               series, plot);
      }
    }
  }
  return 0;
}
