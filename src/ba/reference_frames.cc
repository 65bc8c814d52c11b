#include "reference_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include <Eigen/SVD>

#include "adjusted_problem.h"
#include "psfm/ba/ortho_manifolds.h"

namespace psfm::ba_internal {

std::vector<std::array<FrameIndex, 2>> RankReferencePairs(
    const Tracks& tracks, const std::vector<char>& adjusted, const std::vector<int>& frame_terms) {
  constexpr std::int64_t kPairBudget = 20'000'000;
  constexpr int kMaxDenseFrames = 1500;
  const int F = tracks.num_frames();
  std::int64_t pair_work = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (!adjusted[t]) continue;
    const std::int64_t L = tracks.track_length(t);
    pair_work += L * (L - 1) / 2;
  }
  std::vector<std::pair<int, std::array<FrameIndex, 2>>> ranked;
  if (F <= kMaxDenseFrames && pair_work <= kPairBudget) {
    std::vector<int> shared(static_cast<std::size_t>(F) * F, 0);
    std::vector<FrameIndex> frames;
    for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
      if (!adjusted[t]) continue;
      frames.clear();
      for (std::int32_t k : tracks.track_observations(t)) frames.push_back(tracks.observation(k).frame);
      for (std::size_t a = 0; a < frames.size(); ++a) {
        for (std::size_t b = a + 1; b < frames.size(); ++b) {
          ++shared[static_cast<std::size_t>(frames[a]) * F + frames[b]];
        }
      }
    }
    for (FrameIndex a = 0; a < F; ++a) {
      for (FrameIndex b = a + 1; b < F; ++b) {
        const int n = shared[static_cast<std::size_t>(a) * F + b];
        if (n > 0) ranked.push_back({n, {a, b}});
      }
    }
  } else {
    const FrameIndex hub = static_cast<FrameIndex>(
        std::max_element(frame_terms.begin(), frame_terms.end()) - frame_terms.begin());
    std::vector<int> shared(F, 0);
    for (const Observation& o : tracks.frame_observations(hub)) {
      if (!adjusted[o.track]) continue;
      for (std::int32_t k : tracks.track_observations(o.track)) {
        const FrameIndex f = tracks.observation(k).frame;
        if (f != hub) ++shared[f];
      }
    }
    for (FrameIndex f = 0; f < F; ++f) {
      if (shared[f] > 0) ranked.push_back({shared[f], {std::min(hub, f), std::max(hub, f)}});
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::array<FrameIndex, 2>> pairs;
  pairs.reserve(ranked.size());
  for (const auto& r : ranked) pairs.push_back(r.second);
  return pairs;
}

double OrthoFrameScore(const CameraBlocks& m, const std::vector<int>& frame_terms, FrameIndex a,
                       FrameIndex b) {
  const int F = static_cast<int>(m.size());
  Cameras cameras(F);
  for (FrameIndex f = 0; f < F; ++f) cameras[f] = FromRowMajor<3, 4>(m[f]);
  Points4 none(4, 0);
  std::string why;
  if (!BringToOrthoGauge(a, b, &cameras, &none, &why)) return -1.0;
  std::vector<double> ratios;
  for (FrameIndex f = 0; f < F; ++f) {
    if (f == a || f == b || frame_terms[f] == 0) continue;
    const Vec3 sv = Eigen::JacobiSVD<Mat3>(cameras[f].leftCols<3>()).singularValues();
    ratios.push_back(sv(0) > 0.0 ? sv(2) / sv(0) : 0.0);
  }
  if (ratios.empty()) return 1.0;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

std::vector<std::array<FrameIndex, 2>> SpreadReferencePairs(const Tracks& tracks,
                                                            const std::vector<char>& adjusted,
                                                            const std::vector<int>& frame_terms,
                                                            FrameIndex with, int count,
                                                            int min_shared) {
  std::vector<FrameIndex> used;
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    if (frame_terms[f] > 0) used.push_back(f);
  }
  std::vector<FrameIndex> picked;
  const int n = static_cast<int>(used.size());
  for (int i = 0; i < count && n > 0; ++i) {
    picked.push_back(used[static_cast<std::size_t>(
        std::llround(static_cast<double>(i) * (n - 1) / std::max(1, count - 1)))]);
  }
  picked.push_back(with);
  std::sort(picked.begin(), picked.end());
  picked.erase(std::unique(picked.begin(), picked.end()), picked.end());
  std::vector<int> slot(tracks.num_frames(), -1);
  for (std::size_t i = 0; i < picked.size(); ++i) slot[picked[i]] = static_cast<int>(i);
  const std::size_t k = picked.size();
  std::vector<int> shared(k * k, 0);
  std::vector<int> seen;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (!adjusted[t]) continue;
    seen.clear();
    for (std::int32_t o : tracks.track_observations(t)) {
      const int s = slot[tracks.observation(o).frame];
      if (s >= 0) seen.push_back(s);
    }
    for (std::size_t i = 0; i < seen.size(); ++i) {
      for (std::size_t j = i + 1; j < seen.size(); ++j) ++shared[seen[i] * k + seen[j]];
    }
  }
  std::vector<std::array<FrameIndex, 2>> pairs;
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = i + 1; j < k; ++j) {
      if (shared[i * k + j] >= min_shared) pairs.push_back({picked[i], picked[j]});
    }
  }
  return pairs;
}

std::vector<std::array<FrameIndex, 2>> OrthoReferenceCandidates(
    const Tracks& tracks, const std::vector<char>& adjusted, const std::vector<int>& frame_terms,
    const CameraBlocks& m, std::vector<std::array<FrameIndex, 2>> ranked, double* score) {
  const std::array<FrameIndex, 2> top = ranked[0];
  double best = OrthoFrameScore(m, frame_terms, top[0], top[1]);
  *score = best;
  int top_shared = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    if (!adjusted[t]) continue;
    bool sa = false, sb = false;
    for (std::int32_t k : tracks.track_observations(t)) {
      sa = sa || tracks.observation(k).frame == top[0];
      sb = sb || tracks.observation(k).frame == top[1];
    }
    top_shared += sa && sb;
  }
  std::array<FrameIndex, 2> chosen = top;
  for (const auto& pair : SpreadReferencePairs(tracks, adjusted, frame_terms, top[0], 12,
                                               std::max(8, top_shared / 2))) {
    const double pair_score = OrthoFrameScore(m, frame_terms, pair[0], pair[1]);
    if (pair_score > best) {
      best = pair_score;
      chosen = pair;
    }
  }
  if (chosen != top) {
    ranked.insert(ranked.begin(), chosen);
    *score = best;
  }
  return ranked;
}

}  // namespace psfm::ba_internal
