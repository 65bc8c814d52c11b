#include "psfm/core/lens.h"

#include <numeric>

#include "psfm/core/tracks.h"

namespace psfm {

const char* ToString(DistortionModel model) { return EnumToName(model); }

bool ParseDistortionModel(const std::string& name, DistortionModel* model) {
  return ParseEnumName(name, model);
}

std::vector<int> LensOwners(const Tracks& tracks, DistortionModel model) {
  const int F = tracks.num_frames();
  std::vector<int> owner(static_cast<std::size_t>(F), 0);
  if (model == DistortionModel::kShared) return owner;
  std::iota(owner.begin(), owner.end(), 0);
  if (model != DistortionModel::kPerCamera) return owner;
  int groups = 0;
  const std::vector<int> group = CameraGroups(tracks, &groups);
  std::vector<int> first(static_cast<std::size_t>(groups), -1);
  for (int f = 0; f < F; ++f) {
    int& g = first[static_cast<std::size_t>(group[f])];
    if (g < 0) g = f;
    owner[f] = g;
  }
  return owner;
}

}  // namespace psfm
