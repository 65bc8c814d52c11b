// Which structure of a track file's errors moves its reconstruction away from
// the true cameras (docs/tracking.md, "What the centre error measures here").
//
// Each track is triangulated with the true cameras; its observations are then
// that point's projections plus their own residuals, re-assigned:
//   kept      the real tracks again (a check: the plain result);
//   global    shuffled over all observations (the distribution kept, any
//             structure gone);
//   frame     shuffled within each frame (each frame's distribution kept);
//   track     shuffled within each track (each track's residuals kept, their
//             order along the track gone);
//   gaussian  replaced by gaussian noise of the same RMS per coordinate.
// Every set is reconstructed by psfm's default pipeline and its camera
// centres compared with the truth after the 4 × 4 alignment.
//
//   bench_track_errors --tracks FILE --cameras FILE [--remove-outliers yes|no] [--seeds N]
// (--seeds 0: the error statistics and the real tracks' result only.)
//
// CAMERAS: one 3 × 4 matrix per frame, in the tracks' frame order. With
// --remove-outliers yes (the default) the observations psfm reconstruct
// --remove-outliers would remove are left out first.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "psfm/core/validation.h"
#include "psfm/eval/ground_truth.h"
#include "psfm/eval/outliers.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"

using namespace psfm;

namespace {

// The errors' median and 90th percentile over all observations, and along
// tracks at least 8 long by position (first, middle, last): the shape drift
// gives.
void PrintByPosition(const Tracks& tracks, const std::vector<double>& error) {
  std::vector<double> finite;
  for (double e : error) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  std::sort(finite.begin(), finite.end());
  if (!finite.empty()) {
    std::printf("residuals against the true cameras, %zu observations: median %.3f, 90 %% %.3f px\n",
                finite.size(), finite[finite.size() / 2], finite[finite.size() * 9 / 10]);
  }
  std::vector<double> first, middle, last;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const auto obs = tracks.track_observations(t);
    if (obs.size() < 8 || !std::isfinite(error[static_cast<std::size_t>(obs[0])])) continue;
    first.push_back(error[static_cast<std::size_t>(obs[0])]);
    middle.push_back(error[static_cast<std::size_t>(obs[obs.size() / 2])]);
    last.push_back(error[static_cast<std::size_t>(obs[obs.size() - 1])]);
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf("residuals against the true cameras, tracks >= 8 long (%zu): median first %.3f, "
              "middle %.3f, last %.3f px\n",
              first.size(), median(first), median(middle), median(last));
}

}  // namespace

int main(int argc, char** argv) {
  std::string tracks_path, cameras_path;
  bool remove_outliers = true;
  int seeds = 3;
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string flag = argv[k], value = argv[k + 1];
    if (flag == "--tracks") tracks_path = value;
    else if (flag == "--cameras") cameras_path = value;
    else if (flag == "--remove-outliers") remove_outliers = value != "no";
    else if (flag == "--seeds") seeds = std::stoi(value);
    else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  if (tracks_path.empty() || cameras_path.empty()) {
    std::fprintf(stderr, "usage: bench_track_errors --tracks FILE --cameras FILE [--remove-outliers yes|no] [--seeds N]\n");
    return 2;
  }
  Result<RawTracks> raw = io::ReadRawTracks(tracks_path);
  if (!raw.ok()) {
    std::fprintf(stderr, "%s\n", raw.status().ToString().c_str());
    return 1;
  }
  Result<Tracks> read = ValidateTracks(*raw, {}, nullptr);
  Result<Cameras> truth = io::ReadCameras(cameras_path);
  if (!read.ok() || !truth.ok()) {
    std::fprintf(stderr, "%s\n", (!read.ok() ? read.status() : truth.status()).ToString().c_str());
    return 1;
  }
  Tracks tracks = *read;
  if (static_cast<int>(truth->size()) != tracks.num_frames()) {
    std::fprintf(stderr, "%zu cameras for %d frames\n", truth->size(), tracks.num_frames());
    return 1;
  }
  if (remove_outliers) {
    ReconstructionOptions options;
    options.outliers.remove = true;
    Reconstruction r;
    if (!Reconstruct(options, tracks, &r).IsSolutionUsable()) return 1;
    std::vector<std::int64_t> removed = r.removed_observations;
    tracks = RemoveObservations(tracks, &removed);
    std::printf("%zu observations removed as outliers\n", removed.size());
  }

  const Points4 X = TriangulateTracks(tracks, *truth);
  const Span<Observation> all = tracks.observations();
  const std::size_t n = all.size();
  std::vector<Vec2> projection(n), residual(n);
  std::vector<double> error(n, std::nan(""));
  std::vector<std::size_t> usable;
  for (std::size_t k = 0; k < n; ++k) {
    const Observation& o = all[k];
    if (!X.col(o.track).allFinite()) continue;
    const Vec3 x = (*truth)[o.frame] * Vec4(X.col(o.track));
    projection[k] = Vec2(x(0) / x(2), x(1) / x(2));
    residual[k] = Vec2(o.x, o.y) - projection[k];
    error[k] = residual[k].norm();
    usable.push_back(k);
  }
  PrintByPosition(tracks, error);
  double sum_squares = 0;
  for (std::size_t k : usable) sum_squares += residual[k].squaredNorm();
  const double rms = std::sqrt(sum_squares / (2.0 * static_cast<double>(usable.size())));

  auto run = [&](const std::string& mode, const std::vector<Vec2>& r, int seed) {
    std::vector<Observation> observations;
    for (std::size_t k : usable) {
      Observation o = all[k];
      o.x = projection[k](0) + r[k](0);
      o.y = projection[k](1) + r[k](1);
      observations.push_back(o);
    }
    Tracks moved(tracks.num_frames(), tracks.num_tracks(), observations);
    Reconstruction result;
    const ReconstructionSummary s = Reconstruct({}, moved, &result);
    if (!s.IsSolutionUsable()) {
      std::printf("%-8s seed %d: failed: %s\n", mode.c_str(), seed, s.message.c_str());
      return;
    }
    const Result<GroundTruthEvaluation> e = EvaluateProjective(result.cameras, result.points, *truth);
    std::printf("%-8s seed %d: normalized cost %.3f px, centre error %.2f %%\n", mode.c_str(), seed,
                s.final_stats.normalized_cost_px, e.ok() ? 100 * e->camera_centre_error_rel : std::nan(""));
  };
  run("kept", residual, 0);
  for (int seed = 1; seed <= seeds; ++seed) {
    std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
    for (const std::string mode : {"global", "frame", "track"}) {
      std::map<int, std::vector<std::size_t>> groups;
      for (std::size_t k : usable) {
        groups[mode == "global" ? 0 : mode == "frame" ? all[k].frame : all[k].track].push_back(k);
      }
      std::vector<Vec2> shuffled = residual;
      for (auto& [key, members] : groups) {
        std::vector<std::size_t> order = members;
        std::shuffle(order.begin(), order.end(), rng);
        for (std::size_t i = 0; i < members.size(); ++i) shuffled[members[i]] = residual[order[i]];
      }
      run(mode, shuffled, seed);
    }
    std::normal_distribution<double> gauss(0.0, rms);
    std::vector<Vec2> noise = residual;
    for (std::size_t k : usable) noise[k] = Vec2(gauss(rng), gauss(rng));
    run("gaussian", noise, seed);
  }
  return 0;
}
