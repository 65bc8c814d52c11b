// Runs Sturm–Triggs and the convergent factorization, from unit and from
// epipolar depths, on every rigid motion group of Hopkins 155 (complete
// tracks) and prints, per group and method, the final normalized cost and
// mean reprojection error (pixels) and the iterations to convergence.
//
//   bench_hopkins_factorization [DATA_DIR] [--iterations N]
//
// DATA_DIR defaults to ../shared/data/hopkins155 of the source tree.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/core/validation.h"
#include "psfm/factorization/projective_factorization.h"
#include "psfm/io/matrix_format.h"

int main(int argc, char** argv) {
  std::string dir = std::string(PSFM_SOURCE_DIR) + "/../shared/data/hopkins155";
  int iterations = 1000;
  psfm_bench::ParseIntFlags(argc, argv, {{"--iterations", &iterations}}, &dir);
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().string().size() > 17 &&
        entry.path().filename().string().find(".measurements.txt") != std::string::npos) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  using Runner = psfm::ProjectiveFactorizationSummary (*)(const psfm::ProjectiveFactorizationOptions&,
                                                          const psfm::Tracks&, psfm::Cameras*,
                                                          psfm::Points4*);
  const std::vector<std::pair<std::string, Runner>> methods = {
      {"st", psfm::RunSturmTriggs}, {"f", psfm::RunConvergentFactorization}};
  std::printf("group,frames,tracks,method,start,iterations,termination,normalized_cost_px,mean_px,max_px,warnings,time_s\n");
  for (const std::string& file : files) {
    psfm::Result<psfm::RawTracks> raw = psfm::io::ReadMatrix(file);
    if (!raw.ok()) {
      std::cerr << raw.status().ToString() << "\n";
      return 1;
    }
    psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, nullptr);
    if (!tracks.ok()) {
      std::cerr << tracks.status().ToString() << "\n";
      return 1;
    }
    const std::string group = std::filesystem::path(file).filename().string();
    for (const auto& [name, run] : methods) {
      for (psfm::InitialDepths start : {psfm::InitialDepths::kUnit, psfm::InitialDepths::kEpipolar}) {
        psfm::ProjectiveFactorizationOptions options;
        options.max_iterations = iterations;
        options.initial_depths = start;
        options.record_reprojection_errors = false;
        psfm::Cameras cameras;
        psfm::Points4 points;
        const auto s = run(options, *tracks, &cameras, &points);
        const psfm::IterationRecord& last = s.history.back();
        std::printf("%s,%d,%d,%s,%s,%d,%s,%.6f,%.6f,%.6f,%zu,%.4f\n",
                    group.substr(0, group.find('.')).c_str(), tracks->num_frames(),
                    tracks->num_tracks(), name.c_str(), psfm::ToString(start), s.iterations,
                    psfm::ToString(s.termination), last.normalized_cost_px, last.mean_error_px,
                    last.max_error_px, s.warnings.size(), s.time_s);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
