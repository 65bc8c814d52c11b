// Runs the two missing-data initializers (block-wise affine factorization with
// registration, Mahamud §5.3; incremental projective reconstruction) on every
// shared real set with missing data and on seeds of synthetic scene (c)
// (MakeRingScene), and prints, per set and method, the normalized cost
// √(Σ|r|²/(2p)), the mean and max reprojection error (pixels), the time, and
// failures, as CSV; then one summary line per method over the synthetic seeds.
//
//   bench_initialization_comparison [--data DIR] [--seeds N] [--noise PX]
//                                   [--only NAME] [--variants] [--no-real]
//                                   [--no-synthetic] [--no-bal]
//
// DIR defaults to ../shared/data of the source tree; sets that are absent are
// skipped. --variants adds the block-wise method as the paper has it (affine
// blocks registered point to point, linear completion, no final sweep) and
// with 50 projective factorization iterations per block, and the incremental
// method with linear steps only and without robust resection.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/initialization/blockwise_initialization.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/io/matrix_format.h"
#include "psfm/io/track_io.h"
#include "psfm/synthetic/scenes.h"

namespace {

struct Outcome {
  bool ok = false;
  psfm::ErrorStats stats;
  double time_s = 0.0;
  int failed_tracks = 0;
  std::string message;
};

using Runner = std::function<Outcome(const psfm::Tracks&)>;

template <typename Summary>
Outcome Describe(const Summary& s, const psfm::Tracks& tracks, const psfm::Cameras& cameras,
                 const psfm::Points4& points) {
  Outcome o;
  o.ok = s.IsSolutionUsable();
  o.time_s = s.time_s;
  o.failed_tracks = s.failed_tracks;
  o.message = s.message;
  if (o.ok) o.stats = psfm::ReprojectionStats(tracks, cameras, points);
  return o;
}

// A runner of the initialization `run` with `options`.
template <typename Options, typename Summary>
Runner Initialization(Summary (*run)(const Options&, const psfm::Tracks&, psfm::Cameras*,
                                     psfm::Points4*),
                      Options options) {
  return [run, options](const psfm::Tracks& t) {
    psfm::Cameras c;
    psfm::Points4 p;
    const Summary s = run(options, t, &c, &p);
    return Describe(s, t, c, p);
  };
}

Runner Blockwise(psfm::BlockwiseInitializationOptions options) {
  return Initialization(&psfm::RunBlockwiseInitialization, std::move(options));
}

Runner Incremental(psfm::IncrementalInitializationOptions options) {
  return Initialization(&psfm::RunIncrementalInitialization, std::move(options));
}

std::vector<std::pair<std::string, Runner>> Methods(bool variants) {
  std::vector<std::pair<std::string, Runner>> methods;
  methods.emplace_back("blockwise", Blockwise({}));
  if (variants) {
    // The paper's recipe alone: affine blocks registered point to point, the
    // rest resected and triangulated linearly, no final sweep.
    psfm::BlockwiseInitializationOptions paper;
    paper.registration = psfm::BlockRegistration::kPointDistance;
    paper.geometric_refinement = false;
    paper.final_sweeps = 0;
    methods.emplace_back("blockwise-paper", Blockwise(paper));
    psfm::BlockwiseInitializationOptions projective;
    projective.block_projective_iterations = 50;
    methods.emplace_back("blockwise-proj50", Blockwise(projective));
  }
  methods.emplace_back("incremental", Incremental({}));
  if (variants) {
    // The textbook loop: linear resection and triangulation only.
    psfm::IncrementalInitializationOptions linear;
    linear.growth.geometric_refinement = false;
    linear.growth.retriangulate_seen = false;
    linear.growth.sweep_interval = 0;
    methods.emplace_back("incremental-linear", Incremental(linear));
    psfm::IncrementalInitializationOptions nonrobust;
    nonrobust.growth.robust_resection = false;
    methods.emplace_back("incremental-nonrobust", Incremental(nonrobust));
  }
  return methods;
}

std::string Clean(std::string s) {
  std::replace(s.begin(), s.end(), ',', ';');
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s.size() > 160 ? s.substr(0, 157) + "..." : s;
}

void PrintRow(const std::string& set, const psfm::Tracks& tracks, const std::string& method,
              const Outcome& o) {
  std::printf("%s,%d,%d,%lld,%.1f,%s,%s,%.6f,%.6f,%.6f,%d,%.3f,%s\n", set.c_str(),
              tracks.num_frames(), tracks.num_tracks(),
              static_cast<long long>(tracks.num_observations()), 100.0 * tracks.missing_fraction(),
              method.c_str(), o.ok ? "ok" : "failed", o.stats.normalized_cost_px, o.stats.mean_px,
              o.stats.max_px, o.failed_tracks, o.time_s, Clean(o.message).c_str());
  std::fflush(stdout);
}

psfm::Result<psfm::Tracks> Load(const std::string& path, bool bal) {
  psfm::Result<psfm::RawTracks> raw =
      bal ? psfm::io::ReadRawTracks(path, psfm::io::TrackFormat::kBal) : psfm::io::ReadMatrix(path);
  if (!raw.ok()) return raw.status();
  psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, nullptr);
  if (!tracks.ok()) return tracks;
  return psfm::UndistortByTheirLenses(*tracks);  // BAL's own lenses
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(PSFM_SOURCE_DIR) + "/../shared/data";
  int seeds = 20;
  double noise = 0.5;
  std::string only;
  bool variants = false, real = true, synthetic = true, bal = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--seeds" && i + 1 < argc) seeds = std::atoi(argv[++i]);
    else if (a == "--noise" && i + 1 < argc) noise = std::atof(argv[++i]);
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--variants") variants = true;
    else if (a == "--no-real") real = false;
    else if (a == "--no-synthetic") synthetic = false;
    else if (a == "--no-bal") bal = false;
    else {
      std::cerr << "usage: bench_initialization_comparison [--data DIR] [--seeds N] [--noise PX] "
                   "[--only NAME] [--variants] [--no-real] [--no-synthetic] [--no-bal]\n";
      return 2;
    }
  }
  const auto methods = Methods(variants);
  std::printf("set,frames,tracks,observations,missing_pct,method,status,normalized_cost_px,"
              "mean_px,max_px,failed_tracks,time_s,message\n");

  struct RealSet {
    std::string name, file;
    bool bal;
  };
  const std::vector<RealSet> sets = {
      {"house", "oxford_house/house.measurements.txt", false},
      {"corridor", "oxford_corridor/corridor.measurements.txt", false},
      {"library", "oxford_library/library.measurements.txt", false},
      {"merton1", "oxford_merton1/merton_1.measurements.txt", false},
      {"dinosaur_trimmed", "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt", false},
      {"unwrap_mosaic_boy", "unwrap_mosaic_boy/um_boy.measurements.txt", false},
      {"ladybug49", "bal_ladybug49/problem-49-7776-pre.txt.bz2", true},
  };
  if (real) {
    for (const RealSet& set : sets) {
      if (!only.empty() && set.name != only) continue;
      if (set.bal && !bal) continue;
      const std::string path = data + "/" + set.file;
      if (!std::filesystem::exists(path)) {
        std::cerr << "skipping " << set.name << ": " << path << " absent\n";
        continue;
      }
      const psfm::Result<psfm::Tracks> tracks = Load(path, set.bal);
      if (!tracks.ok()) {
        std::cerr << set.name << ": " << tracks.status().ToString() << "\n";
        continue;
      }
      for (const auto& [name, run] : methods) PrintRow(set.name, *tracks, name, run(*tracks));
    }
  }

  if (synthetic && (only.empty() || only == "ring")) {
    std::vector<std::vector<Outcome>> outcomes(methods.size());
    for (int seed = 1; seed <= seeds; ++seed) {
      psfm::RingSceneOptions ring;
      ring.num_frames = 30;
      ring.num_tracks = 600;
      ring.visible_fraction = 0.3;
      ring.noise_px = noise;
      const psfm::SyntheticScene scene = psfm::MakeRingScene(ring, static_cast<std::uint64_t>(seed));
      for (std::size_t m = 0; m < methods.size(); ++m) {
        const Outcome o = methods[m].second(scene.tracks);
        outcomes[m].push_back(o);
        PrintRow("ring_seed" + std::to_string(seed), scene.tracks, methods[m].first, o);
      }
    }
    // Summary over seeds: mean, median and worst of each measure; failures.
    std::printf("# ring scene (c), 30 frames x 600 tracks, visible 0.3, noise %.2f px, %d seeds\n",
                noise, seeds);
    std::printf("# method,failures,median_normalized_cost_px,mean_normalized_cost_px,"
                "worst_normalized_cost_px,mean_mean_px,worst_max_px,mean_time_s\n");
    for (std::size_t m = 0; m < methods.size(); ++m) {
      std::vector<double> costs;
      double sum_mean = 0.0, worst_max = 0.0, sum_time = 0.0;
      int failures = 0;
      for (const Outcome& o : outcomes[m]) {
        sum_time += o.time_s;
        if (!o.ok) {
          ++failures;
          continue;
        }
        costs.push_back(o.stats.normalized_cost_px);
        sum_mean += o.stats.mean_px;
        worst_max = std::max(worst_max, o.stats.max_px);
      }
      std::sort(costs.begin(), costs.end());
      double mean_cost = 0.0;
      for (double c : costs) mean_cost += c;
      const double k = static_cast<double>(costs.size());
      std::printf("# %s,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f\n", methods[m].first.c_str(), failures,
                  costs.empty() ? NAN : costs[costs.size() / 2], costs.empty() ? NAN : mean_cost / k,
                  costs.empty() ? NAN : costs.back(), costs.empty() ? NAN : sum_mean / k, worst_max,
                  sum_time / static_cast<double>(outcomes[m].size()));
    }
  }
  return 0;
}
