#include "psfm/core/frame_pairs.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace psfm {

namespace {

struct Partner {
  FrameIndex frame;
  int count;
  double moved;  // Σ of the shared tracks' image distances
};

// The frames f shares tracks with, ascending, and the count needed of them
// (min_shared, and half the most). Only those frames are touched: O(f's
// tracks' lengths), not O(frames), so that calling it for many frames of a
// long video stays linear.
std::vector<Partner> Partners(const Tracks& tracks, FrameIndex f, int min_shared, int* needed) {
  std::vector<Partner> partners;
  for (const Observation& o : tracks.frame_observations(f)) {
    for (std::int32_t k : tracks.track_observations(o.track)) {
      const Observation& p = tracks.observation(k);
      if (p.frame == f) continue;
      partners.push_back({p.frame, 1, std::hypot(p.x - o.x, p.y - o.y)});
    }
  }
  std::sort(partners.begin(), partners.end(),
            [](const Partner& a, const Partner& b) { return a.frame < b.frame; });
  std::vector<Partner> merged;
  for (const Partner& p : partners) {
    if (!merged.empty() && merged.back().frame == p.frame) {
      ++merged.back().count;
      merged.back().moved += p.moved;
    } else {
      merged.push_back(p);
    }
  }
  int most = 0;
  for (const Partner& p : merged) most = std::max(most, p.count);
  *needed = std::max(min_shared, (most + 1) / 2);
  return merged;
}

}  // namespace

FrameIndex WidestPartner(const Tracks& tracks, FrameIndex f, int min_shared) {
  int needed = 0;
  const std::vector<Partner> merged = Partners(tracks, f, min_shared, &needed);
  FrameIndex best = -1;
  double widest = -1.0;
  for (const Partner& p : merged) {
    if (p.count < needed) continue;
    const double mean = p.moved / p.count;
    if (mean > widest) {
      widest = mean;
      best = p.frame;
    }
  }
  return best;
}

FrameIndex FarthestLaterPartner(const Tracks& tracks, FrameIndex f, int min_shared) {
  int needed = 0;
  const std::vector<Partner> merged = Partners(tracks, f, min_shared, &needed);
  for (auto it = merged.rbegin(); it != merged.rend(); ++it) {
    if (it->frame <= f) break;
    if (it->count >= needed) return it->frame;
  }
  return -1;
}

}  // namespace psfm
