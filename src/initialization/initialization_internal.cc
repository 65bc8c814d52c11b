#include "initialization_internal.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/resection.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/linalg/svd.h"

namespace psfm::initialization_internal {

namespace {


std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Union–find over frames.
FrameIndex Root(std::vector<FrameIndex>* parent, FrameIndex f) {
  while ((*parent)[f] != f) {
    (*parent)[f] = (*parent)[(*parent)[f]];
    f = (*parent)[f];
  }
  return f;
}

}  // namespace

int Sampler::Below(int n) {
  // 53 random bits to [0, 1), times n: no modulo bias worth the name, and the
  // same on every standard library.
  const double u = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
  return std::min(n - 1, static_cast<int>(u * n));
}

void Sampler::Sample(int n, int k, std::vector<int>* out) {
  PSFM_CHECK(k >= 0 && k <= n);
  out->clear();
  while (static_cast<int>(out->size()) < k) {
    const int v = Below(n);
    if (std::find(out->begin(), out->end(), v) == out->end()) out->push_back(v);
  }
}

std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ a) ^ (b * 0x632be59bd9b4e019ULL));
}

int RansacIterations(double inlier_fraction, int sample_size, double confidence, int cap) {
  if (!(inlier_fraction > 0.0)) return cap;
  const double all_inliers = std::pow(std::min(inlier_fraction, 1.0), sample_size);
  if (all_inliers >= 1.0) return 0;
  const double n = std::log(1.0 - confidence) / std::log(1.0 - all_inliers);
  if (!std::isfinite(n) || n > cap) return cap;
  return std::max(0, static_cast<int>(std::ceil(n)));
}

std::vector<std::vector<std::pair<FrameIndex, int>>> SharedTrackCounts(const Tracks& tracks) {
  const int F = tracks.num_frames();
  std::vector<std::vector<std::pair<FrameIndex, int>>> shared(F);
  std::vector<int> count(F, 0);
  std::vector<FrameIndex> touched;
  for (FrameIndex f = 0; f < F; ++f) {
    touched.clear();
    for (const Observation& o : tracks.frame_observations(f)) {
      for (std::int32_t k : tracks.track_observations(o.track)) {
        const FrameIndex g = tracks.observation(k).frame;
        if (g == f) continue;
        if (count[g]++ == 0) touched.push_back(g);
      }
    }
    std::sort(touched.begin(), touched.end());
    shared[f].reserve(touched.size());
    for (FrameIndex g : touched) {
      shared[f].emplace_back(g, count[g]);
      count[g] = 0;
    }
  }
  return shared;
}

std::string ListIndices(const std::vector<std::int32_t>& indices, int max_listed) {
  std::ostringstream out;
  const int n = static_cast<int>(indices.size());
  for (int i = 0; i < n && i < max_listed; ++i) out << (i ? ", " : "") << indices[i];
  if (n > max_listed) out << ", … (" << n - max_listed << " more)";
  return out.str();
}

std::string DescribeFrames(const Tracks& tracks, const std::vector<FrameIndex>& frames,
                           int max_listed) {
  std::ostringstream out;
  const int n = static_cast<int>(frames.size());
  out << (n == 1 ? "frame " : "frames ");
  for (int i = 0; i < n && i < max_listed; ++i) {
    if (i) out << (i + 1 == n ? " and " : ", ");
    out << frames[i];
    const std::int64_t label = tracks.frame_info(frames[i]).label;
    if (label != frames[i]) out << " (label " << label << ")";
  }
  if (n > max_listed) out << " and " << n - max_listed << " more";
  return out.str();
}

std::string DescribeFrameSet(const std::vector<FrameIndex>& frames) {
  std::vector<FrameIndex> sorted = frames;
  std::sort(sorted.begin(), sorted.end());
  std::ostringstream out;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    if (i) out << ", ";
    out << sorted[i];
    if (j > i) out << "-" << sorted[j];
    i = j + 1;
  }
  return out.str();
}

Status CheckInitializationInput(const Tracks& tracks, int min_tracks, const std::string& method,
                                std::vector<FrameIndex>* weak_frames) {
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  if (weak_frames) weak_frames->clear();
  if (F < 2) {
    return Status::Failed(method + " needs at least 2 frames, the input has " + std::to_string(F));
  }
  int usable = 0;
  for (TrackIndex t = 0; t < N; ++t) usable += tracks.track_length(t) >= 2 ? 1 : 0;
  if (usable < min_tracks) {
    return Status::Failed(method + " needs at least " + std::to_string(min_tracks) +
                          " tracks seen in 2 frames or more, the input has " +
                          std::to_string(usable) + " (of " + std::to_string(N) + " tracks)");
  }
  std::vector<FrameIndex> weak;
  std::vector<int> weak_counts;
  for (FrameIndex f = 0; f < F; ++f) {
    int shared = 0;
    for (const Observation& o : tracks.frame_observations(f)) {
      shared += tracks.track_length(o.track) >= 2 ? 1 : 0;
    }
    if (shared < kMinResectionPoints) {
      weak.push_back(f);
      weak_counts.push_back(shared);
    }
  }
  if (!weak.empty()) {
    if (weak_frames) *weak_frames = weak;
    std::ostringstream m;
    m << method << ": " << DescribeFrames(tracks, weak) << " share"
      << (weak.size() == 1 ? "s " : " ") << "fewer than " << kMinResectionPoints
      << " tracks with the other frames (";
    for (std::size_t i = 0; i < weak.size() && i < 10; ++i) {
      m << (i ? ", " : "") << weak_counts[i];
    }
    if (weak.size() > 10) m << ", …";
    m << "), so no camera can be resected for "
      << (weak.size() == 1 ? "it" : "them")
      << "; drop such frames (ValidationOptions::drop_weak_frames) and reconstruct the rest";
    return Status::Failed(m.str());
  }
  // Connectivity through shared tracks.
  std::vector<FrameIndex> parent(F);
  std::iota(parent.begin(), parent.end(), 0);
  for (TrackIndex t = 0; t < N; ++t) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    for (std::size_t k = 1; k < obs.size(); ++k) {
      const FrameIndex a = Root(&parent, tracks.observation(obs[0]).frame);
      const FrameIndex b = Root(&parent, tracks.observation(obs[k]).frame);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<FrameIndex> roots;
  std::vector<std::vector<FrameIndex>> groups(F);
  for (FrameIndex f = 0; f < F; ++f) {
    const FrameIndex r = Root(&parent, f);
    if (groups[r].empty()) roots.push_back(r);
    groups[r].push_back(f);
  }
  if (roots.size() > 1) {
    std::ostringstream m;
    m << method << ": the frames fall into " << roots.size()
      << " groups that share no track with each other (";
    for (std::size_t i = 0; i < roots.size() && i < 5; ++i) {
      std::vector<char> in_group(F, 0);
      for (FrameIndex f : groups[roots[i]]) in_group[f] = 1;
      int group_tracks = 0;
      for (TrackIndex t = 0; t < N; ++t) {
        const Span<std::int32_t> obs = tracks.track_observations(t);
        group_tracks += !obs.empty() && in_group[tracks.observation(obs[0]).frame] ? 1 : 0;
      }
      m << (i ? "; " : "") << "frames " << DescribeFrameSet(groups[roots[i]]) << " with "
        << group_tracks << " tracks";
    }
    if (roots.size() > 5) m << "; …";
    m << "): one projective reconstruction cannot span disconnected sequences; reconstruct each "
         "group on its own";
    return Status::Failed(m.str());
  }
  return Status::Ok();
}

std::string DescribeUnreachedFrames(const Tracks& tracks, const Points4& points,
                                    const std::vector<FrameIndex>& unreached, int min_points) {
  const int F = tracks.num_frames();
  std::vector<char> in_unreached(F, 0);
  for (FrameIndex f : unreached) in_unreached[f] = 1;
  int bridging = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    bool seen_in = false, seen_out = false;
    for (std::int32_t k : tracks.track_observations(t)) {
      (in_unreached[tracks.observation(k).frame] ? seen_in : seen_out) = true;
    }
    bridging += seen_in && seen_out ? 1 : 0;
  }
  int too_few = 0;
  std::vector<int> seen(unreached.size(), 0);
  for (std::size_t i = 0; i < unreached.size(); ++i) {
    for (const Observation& o : tracks.frame_observations(unreached[i])) {
      seen[i] += points.cols() > o.track && points.col(o.track).allFinite() ? 1 : 0;
    }
    too_few += seen[i] < min_points ? 1 : 0;
  }
  const bool one = unreached.size() == 1;
  std::ostringstream m;
  m << DescribeFrames(tracks, unreached) << " (seeing ";
  for (std::size_t i = 0; i < unreached.size() && i < 10; ++i) {
    if (i) m << (i + 1 == unreached.size() ? " and " : ", ");
    m << seen[i];
  }
  if (unreached.size() > 10) m << ", …";
  m << " reconstructed points; ";
  if (too_few > 0) {
    m << (one ? "it sees" : std::to_string(too_few) + " see") << " fewer than the " << min_points
      << " a resection needs";
  }
  const int resection_failed = static_cast<int>(unreached.size()) - too_few;
  if (resection_failed > 0) {
    m << (too_few > 0 ? ", " : "")
      << (one ? "it" : std::to_string(resection_failed))
      << " could not be resected from " << (resection_failed == 1 && one ? "its" : "theirs")
      << " (a degenerate or inconsistent configuration)";
  }
  m << "); " << (one ? "it shares " : "they share ") << bridging
    << " tracks with the reached frames";
  if (bridging < kMinResectionPoints) {
    m << ": the sequence is (nearly) disconnected there; reconstruct the parts on their own";
  }
  return m.str();
}

Status CheckPlacedTracks(const Tracks& tracks, const std::vector<TrackIndex>& failed,
                         const std::string& method) {
  int usable = 0, usable_failed = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) usable += tracks.track_length(t) >= 2;
  for (TrackIndex t : failed) usable_failed += tracks.track_length(t) >= 2;
  if (2 * usable_failed <= usable) return Status::Ok();
  return Status::Failed(method + ": " + std::to_string(usable_failed) + " of " +
                        std::to_string(usable) +
                        " tracks could not be triangulated from the cameras (their rays "
                        "coincide): the frames have no baseline between them (repeated "
                        "images, a camera rotating about its centre) or the configuration is "
                        "degenerate");
}

bool StartInitialization(const Tracks& tracks, int min_tracks, const std::string& method,
                         SteadyTime start, Cameras* cameras, Points4* points,
                         std::vector<FrameIndex>* weak_frames, SolverSummary* summary) {
  cameras->clear();
  points->resize(4, 0);
  const Status input = CheckInitializationInput(tracks, min_tracks, method, weak_frames);
  if (input.ok()) return true;
  summary->message = input.message();
  summary->time_s = SecondsSince(start);
  return false;
}

bool FinishInitialization(const Tracks& tracks, const std::vector<TrackIndex>& failed,
                          const std::string& method, SteadyTime start, const Cameras& cameras,
                          const Points4& points, SolverSummary* summary) {
  if (const Status placed = CheckPlacedTracks(tracks, failed, method); !placed.ok()) {
    summary->message = placed.message();
    summary->time_s = SecondsSince(start);
    return false;
  }
  if (!failed.empty()) {
    summary->warnings.push_back({"failed_tracks", std::to_string(failed.size()) +
                                                      " tracks could not be triangulated (NaN "
                                                      "columns): " + ListIndices(failed)});
  }
  summary->termination = Termination::kClosedForm;
  summary->time_s = SecondsSince(start);
  summary->history.push_back(MakeRecord(tracks, cameras, points, summary->time_s));
  return true;
}

std::vector<double> PixelScales(const HartleyNormalization& normalization) {
  std::vector<double> scales(normalization.num_frames());
  for (FrameIndex f = 0; f < normalization.num_frames(); ++f) {
    scales[f] = normalization.transform(f)(0, 0);
  }
  return scales;
}

std::vector<char> RegisteredFrames(const Cameras& cameras) {
  std::vector<char> registered(cameras.size(), 0);
  for (std::size_t f = 0; f < cameras.size(); ++f) registered[f] = cameras[f].allFinite() ? 1 : 0;
  return registered;
}

IterationRecord MakeRecord(const Tracks& tracks, const Cameras& cameras, const Points4& points,
                           double time_s) {
  IterationRecord record;
  const ErrorStats stats = ReprojectionStats(tracks, cameras, points);
  record.cost = stats.sum_squared_px2;
  record.SetErrors(stats);
  record.time_s = time_s;
  return record;
}

}  // namespace psfm::initialization_internal
