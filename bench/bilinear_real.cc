// The bilinear method on the shared real sets with missing data, from the
// default incremental start: normalized cost after 50, 200 and 1000
// iterations, time, and the iterations needed to come within 1 % of the final
// normalized cost — with the safeguarded extrapolation and without it, and
// with the paper's plain iteration (no conditioning, no extrapolation).
//
//   bench_bilinear_real [DATA_DIR] [--iterations 1000]
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/bilinear/bilinear.h"
#include "psfm/core/validation.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/initialization/incremental_initialization.h"
#include "psfm/io/track_io.h"

int main(int argc, char** argv) {
  std::string dir = std::string(PSFM_SOURCE_DIR) + "/../shared/data";
  int iterations = 1000;
  psfm_bench::ParseIntFlags(argc, argv, {{"--iterations", &iterations}}, &dir);
  const std::vector<std::string> sets = {
      "oxford_house/house.measurements.txt", "oxford_corridor/corridor.measurements.txt",
      "oxford_library/library.measurements.txt", "oxford_merton1/merton_1.measurements.txt",
      "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt",
      "unwrap_mosaic_boy/um_boy.measurements.txt", "bal_ladybug49/problem-49-7776-pre.txt.bz2"};
  std::printf("set,variant,start_px,at_50_px,at_200_px,final_px,iterations_to_1pct,time_s,warnings\n");
  for (const std::string& set : sets) {
    psfm::Result<psfm::RawTracks> raw = psfm::io::ReadRawTracks(dir + "/" + set);
    if (!raw.ok()) {
      std::fprintf(stderr, "%s\n", raw.status().ToString().c_str());
      continue;
    }
    psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, {}, nullptr);
    if (tracks.ok()) tracks = psfm::UndistortByTheirLenses(*tracks);
    if (!tracks.ok()) continue;
    psfm::Cameras start_cameras;
    psfm::Points4 start_points;
    psfm::RunIncrementalInitialization({}, *tracks, &start_cameras, &start_points);
    struct Variant {
      const char* name;
      bool extrapolation;
      int conditioning;
    };
    for (const Variant v : {Variant{"default", true, 1}, Variant{"no-extrapolation", false, 1},
                            Variant{"paper", false, 0}}) {
      psfm::Cameras cameras = start_cameras;
      psfm::Points4 points = start_points;
      psfm::BilinearOptions options;
      options.max_iterations = iterations;
      options.function_tolerance = 0;
      options.extrapolation = v.extrapolation;
      options.conditioning_interval = v.conditioning;
      // The paper's iteration has no safeguard either.
      if (v.conditioning == 0) options.max_reprojection_growth = std::numeric_limits<double>::infinity();
      const psfm::BilinearSummary s = psfm::RunBilinear(options, *tracks, &cameras, &points);
      auto at = [&](int k) {
        return k < static_cast<int>(s.history.size()) ? s.history[k].normalized_cost_px : NAN;
      };
      const double final_cost = s.history.back().normalized_cost_px;
      int to_1pct = -1;
      for (std::size_t k = 0; k < s.history.size(); ++k) {
        if (std::abs(s.history[k].normalized_cost_px - final_cost) <= 0.01 * final_cost) {
          to_1pct = static_cast<int>(k);
          break;
        }
      }
      std::string name = set.substr(0, set.find('/'));
      std::printf("%s,%s,%.6f,%.6f,%.6f,%.6f,%d,%.3f,%zu\n", name.c_str(), v.name, at(0), at(50),
                  at(200), final_cost, to_1pct, s.time_s, s.warnings.size());
      std::fflush(stdout);
    }
  }
  return 0;
}
