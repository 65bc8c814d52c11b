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
//   gaussian  replaced by gaussian noise of the same RMS per coordinate;
//   flipped   each track's residuals negated or not at random (their order
//             along the track kept, any pattern common to tracks gone);
//   detrended each track's linear trend in y (residual against frame) taken
//             out: what a tracker without that drift would give.
// Every set is reconstructed by psfm's default pipeline (--motion turntable:
// then refined as a turntable) and its camera centres compared with the
// truth after the 4 × 4 alignment.
//
// The drift statistics (docs/tracking.md, "Window size"): per track of 4
// observations or more, the slope b of its y residuals against the frame
// (px/frame; the x residuals' slope is mostly taken up by the point's
// depth); the correlation of consecutive residual steps along tracks of 8 or
// more (−0.5 for independent errors, 0 for a random walk, 1 for a steady
// drift); and the part of b common to all tracks, its regression on the
// track's mean image column (px/frame per 100 px from the image centre).
//
//   bench_track_errors --tracks FILE --cameras FILE [--remove-outliers yes|no] [--seeds N]
//                      [--motion general|turntable] [--subsets N]
// (--seeds 0: the error statistics and the real tracks' result only;
// --subsets N: also the quartiles of the real tracks' centre error over N
// random subsets of 70 % of the tracks, the spread of a weakly held optimum.)
//
// CAMERAS: one 3 × 4 matrix per frame, in the tracks' frame order. With
// --remove-outliers yes (the default) the observations psfm reconstruct
// --remove-outliers would remove are left out first.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "psfm/core/validation.h"
#include "psfm/eval/ground_truth.h"
#include "psfm/screening/outliers.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/track_io.h"
#include "psfm/motion/turntable.h"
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

// Slope of a track's y residuals against its frames (px/frame).
double SlopeY(const Tracks& tracks, const std::vector<Vec2>& residual, TrackIndex t) {
  const auto obs = tracks.track_observations(t);
  double fbar = 0, ybar = 0;
  for (std::int32_t k : obs) {
    fbar += tracks.observation(k).frame;
    ybar += residual[static_cast<std::size_t>(k)](1);
  }
  fbar /= static_cast<double>(obs.size());
  ybar /= static_cast<double>(obs.size());
  double num = 0, den = 0;
  for (std::int32_t k : obs) {
    const double u = tracks.observation(k).frame - fbar;
    num += u * (residual[static_cast<std::size_t>(k)](1) - ybar);
    den += u * u;
  }
  return den > 0 ? num / den : 0.0;
}

void PrintDrift(const Tracks& tracks, const std::vector<Vec2>& residual, const std::vector<char>& usable_track) {
  double sum_abs = 0, sum_abs_long = 0;
  int n = 0, n_long = 0;
  // Regression b = c (x̄ − centre) / 100 + d.
  double sxx = 0, sxb = 0, sx = 0, sb = 0;
  const double centre = tracks.num_frames() > 0 ? tracks.frame_info(0).width / 2.0 : 0.0;
  double step[2][2] = {{0, 0}, {0, 0}};  // per coordinate: Σ a b, Σ a²
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const auto obs = tracks.track_observations(t);
    if (!usable_track[static_cast<std::size_t>(t)] || obs.size() < 4) continue;
    const double b = SlopeY(tracks, residual, t);
    sum_abs += std::abs(b);
    ++n;
    double xbar = 0;
    for (std::int32_t k : obs) xbar += tracks.observation(k).x;
    xbar = (xbar / static_cast<double>(obs.size()) - centre) / 100;
    sxx += xbar * xbar, sxb += xbar * b, sx += xbar, sb += b;
    if (obs.size() < 8) continue;
    sum_abs_long += std::abs(b);
    ++n_long;
    for (std::size_t i = 0; i + 2 < obs.size(); ++i) {
      const Vec2 a = residual[static_cast<std::size_t>(obs[i + 1])] - residual[static_cast<std::size_t>(obs[i])];
      const Vec2 c = residual[static_cast<std::size_t>(obs[i + 2])] - residual[static_cast<std::size_t>(obs[i + 1])];
      for (int d = 0; d < 2; ++d) step[d][0] += a(d) * c(d), step[d][1] += a(d) * a(d);
    }
  }
  if (n == 0) return;
  const double c = (n * sxb - sx * sb) / (n * sxx - sx * sx);
  std::printf("drift: mean |slope of y| %.3f px/frame over %d tracks >= 4 (%.3f over %d tracks >= 8); "
              "consecutive steps correlate %.2f in x, %.2f in y; common part %.3f px/frame per 100 px\n",
              sum_abs / n, n, n_long ? sum_abs_long / n_long : std::nan(""), n_long,
              step[0][0] / step[0][1], step[1][0] / step[1][1], c);
}

}  // namespace

int main(int argc, char** argv) {
  std::string tracks_path, cameras_path;
  bool remove_outliers = true;
  int seeds = 3;
  int subsets = 0;
  ReconstructionOptions reconstruct_options;
  for (int k = 1; k + 1 < argc; k += 2) {
    const std::string flag = argv[k], value = argv[k + 1];
    if (flag == "--tracks") tracks_path = value;
    else if (flag == "--cameras") cameras_path = value;
    else if (flag == "--remove-outliers") remove_outliers = value != "no";
    else if (flag == "--seeds") seeds = std::stoi(value);
    else if (flag == "--subsets") subsets = std::stoi(value);
    else if (flag == "--motion") {
      if (!ParseMotionModel(value, &reconstruct_options.motion)) {
        std::fprintf(stderr, "--motion must be general or turntable\n");
        return 2;
      }
    }
    else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  if (tracks_path.empty() || cameras_path.empty()) {
    std::fprintf(stderr, "usage: bench_track_errors --tracks FILE --cameras FILE [--remove-outliers yes|no] [--seeds N] "
                         "[--motion general|turntable] [--subsets N]\n");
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
  {
    std::vector<char> usable_track(static_cast<std::size_t>(tracks.num_tracks()), 0);
    for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) usable_track[static_cast<std::size_t>(t)] = X.col(t).allFinite();
    PrintDrift(tracks, residual, usable_track);
  }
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
    const ReconstructionSummary s = Reconstruct(reconstruct_options, moved, &result);
    if (!s.IsSolutionUsable()) {
      std::printf("%-8s seed %d: failed: %s\n", mode.c_str(), seed, s.message.c_str());
      return;
    }
    const Result<GroundTruthEvaluation> e = EvaluateProjective(result.cameras, result.points, *truth);
    std::printf("%-9s seed %d: normalized cost %.3f px, centre error %.2f %%%s\n", mode.c_str(), seed,
                s.final_stats.normalized_cost_px, e.ok() ? 100 * e->camera_centre_error_rel : std::nan(""),
                s.has_turntable && !s.turntable.success ? " (turntable refused)" : "");
  };
  run("kept", residual, 0);
  {
    std::vector<Vec2> detrended = residual;
    for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
      const auto obs = tracks.track_observations(t);
      // Tracks without a point have no residuals.
      if (obs.size() < 3 || !X.col(t).allFinite()) continue;
      const double b = SlopeY(tracks, residual, t);
      double fbar = 0;
      for (std::int32_t k : obs) fbar += tracks.observation(k).frame;
      fbar /= static_cast<double>(obs.size());
      for (std::int32_t k : obs) detrended[static_cast<std::size_t>(k)](1) -= b * (tracks.observation(k).frame - fbar);
    }
    run("detrended", detrended, 0);
  }
  if (subsets > 0) {
    std::vector<double> centre_errors;
    for (int rep = 1; rep <= subsets; ++rep) {
      std::mt19937 rng(static_cast<std::mt19937::result_type>(rep));
      std::bernoulli_distribution keep(0.7);
      std::vector<int> index(static_cast<std::size_t>(tracks.num_tracks()), -1);
      int kept = 0;
      for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
        if (keep(rng)) index[static_cast<std::size_t>(t)] = kept++;
      }
      std::vector<Observation> observations;
      for (const Observation& o : all) {
        if (index[static_cast<std::size_t>(o.track)] < 0) continue;
        Observation p = o;
        p.track = index[static_cast<std::size_t>(o.track)];
        observations.push_back(p);
      }
      Reconstruction result;
      const ReconstructionSummary s =
          Reconstruct(reconstruct_options, Tracks(tracks.num_frames(), kept, observations), &result);
      const Result<GroundTruthEvaluation> e =
          s.IsSolutionUsable() ? EvaluateProjective(result.cameras, result.points, *truth)
                               : Result<GroundTruthEvaluation>(Status::Failed(s.message));
      centre_errors.push_back(e.ok() ? 100 * e->camera_centre_error_rel : std::numeric_limits<double>::infinity());
    }
    std::sort(centre_errors.begin(), centre_errors.end());
    const std::size_t m = centre_errors.size();
    std::printf("subsets of 70 %% of the tracks (%zu): centre error quartiles %.2f / %.2f / %.2f %%, "
                "range %.2f-%.2f %%\n", m, centre_errors[m / 4], centre_errors[m / 2], centre_errors[3 * m / 4],
                centre_errors[0], centre_errors[m - 1]);
  }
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
    std::bernoulli_distribution coin(0.5);
    std::vector<Vec2> flipped = residual;
    for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
      if (!coin(rng)) continue;
      for (std::int32_t k : tracks.track_observations(t)) flipped[static_cast<std::size_t>(k)] *= -1;
    }
    run("flipped", flipped, seed);
  }
  return 0;
}
