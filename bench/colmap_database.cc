// Reading a COLMAP database of a photo collection's size (issue "Photo
// collections"): a synthetic ring of --images images, a keypoint per
// observation and every two images' common tracks as verified matches,
// written with sqlite (io/colmap_database_writer.h); then timed:
// ReadColmapDatabase and validation, end to end from the file. The tracks
// read are compared with a reference union–find over the same matches (the
// plainest one: no ordering, no conflict handling; the scene has no
// conflicts), which they must equal exactly.
//
//   bench_colmap_database [--images 500] [--tracks 100000] [--visible 0.02] [--seed 1]
//
// The defaults: 2000 keypoints an image, each track in 10 images (45 matches).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "bench_support.h"
#include "psfm/core/validation.h"
#include "psfm/io/colmap_database.h"
#include "psfm/io/colmap_database_writer.h"
#include "psfm/synthetic/scenes.h"

namespace {

using psfm::io::ColmapDatabaseContents;

// Tracks as sets of (image index, keypoint index), from the contents directly.
std::set<std::vector<std::pair<int, std::uint32_t>>> ReferenceTracks(
    const ColmapDatabaseContents& contents) {
  std::vector<std::int64_t> first(contents.images.size() + 1, 0);
  for (std::size_t i = 0; i < contents.images.size(); ++i) {
    first[i + 1] = first[i] + static_cast<std::int64_t>(contents.images[i].xy.size() / 2);
  }
  std::vector<std::int64_t> parent(static_cast<std::size_t>(first.back()));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int64_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  std::vector<bool> matched(parent.size(), false);
  for (const auto& pair : contents.pairs) {
    for (const auto& [a, b] : pair.matches) {
      const std::int64_t ka = first[pair.image_id1 - 1] + a, kb = first[pair.image_id2 - 1] + b;
      matched[ka] = matched[kb] = true;
      parent[find(ka)] = find(kb);
    }
  }
  std::map<std::int64_t, std::vector<std::pair<int, std::uint32_t>>> components;
  for (std::size_t i = 0; i < contents.images.size(); ++i) {
    for (std::int64_t k = first[i]; k < first[i + 1]; ++k) {
      if (matched[k]) {
        components[find(k)].emplace_back(static_cast<int>(i), static_cast<std::uint32_t>(k - first[i]));
      }
    }
  }
  std::set<std::vector<std::pair<int, std::uint32_t>>> out;
  for (auto& [root, track] : components) out.insert(track);
  return out;
}

// The tracks read, in the same terms: each observation's keypoint is found by
// its position among its image's keypoints (they are distinct).
std::set<std::vector<std::pair<int, std::uint32_t>>> ReadTracksAsKeypoints(
    const psfm::Tracks& tracks, const ColmapDatabaseContents& contents) {
  std::vector<std::map<std::pair<float, float>, std::uint32_t>> index(contents.images.size());
  for (std::size_t i = 0; i < contents.images.size(); ++i) {
    const auto& xy = contents.images[i].xy;
    for (std::size_t k = 0; k < xy.size() / 2; ++k) index[i][{xy[2 * k], xy[2 * k + 1]}] = static_cast<std::uint32_t>(k);
  }
  std::set<std::vector<std::pair<int, std::uint32_t>>> out;
  for (psfm::TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    std::vector<std::pair<int, std::uint32_t>> track;
    for (std::int32_t k : tracks.track_observations(t)) {
      const psfm::Observation& o = tracks.observation(k);
      // Back to COLMAP's float32 pixels, as written.
      const std::pair<float, float> key(static_cast<float>(o.x + 0.5), static_cast<float>(o.y + 0.5));
      const auto it = index[static_cast<std::size_t>(o.frame)].find(key);
      track.emplace_back(o.frame, it == index[static_cast<std::size_t>(o.frame)].end() ? ~0u : it->second);
    }
    out.insert(track);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int images = 500, tracks = 100000;
  double visible = 0.02;
  std::uint64_t seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--images")) images = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--tracks")) tracks = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--visible")) visible = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: bench_colmap_database [--images N] [--tracks N] [--visible F] [--seed S]\n");
      return 2;
    }
  }
  psfm::RingSceneOptions scene;
  scene.num_frames = images;
  scene.num_tracks = tracks;
  scene.visible_fraction = visible;
  scene.visibility = psfm::RingVisibility::kTrackerLifetime;
  const psfm::Tracks truth = psfm::MakeRingScene(scene, seed).tracks;
  const ColmapDatabaseContents contents = psfm::io::ColmapDatabaseFromTracks(truth, 800.0);
  std::size_t matches = 0;
  for (const auto& p : contents.pairs) matches += p.matches.size();

  const std::string path = (std::filesystem::temp_directory_path() /
                            ("psfm_bench_colmap_" + std::to_string(images) + ".db")).string();
  std::filesystem::remove(path);
  auto t0 = std::chrono::steady_clock::now();
  if (psfm::Status s = psfm::io::WriteColmapDatabase(path, contents); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  const double write_s = psfm_bench::Since(t0);

  t0 = std::chrono::steady_clock::now();
  psfm::Result<psfm::RawTracks> raw = psfm::io::ReadColmapDatabase(path);
  if (!raw.ok()) {
    std::fprintf(stderr, "%s\n", raw.status().ToString().c_str());
    return 1;
  }
  const double read_s = psfm_bench::Since(t0);
  psfm::ValidationSummary summary;
  psfm::Result<psfm::Tracks> read = psfm::ValidateTracks(*raw, psfm::ValidationOptions(), &summary);
  const double total_s = psfm_bench::Since(t0);
  if (!read.ok()) {
    std::fprintf(stderr, "%s\n", read.status().ToString().c_str());
    return 1;
  }
  const bool exact = ReadTracksAsKeypoints(*read, contents) == ReferenceTracks(contents);
  std::printf("images %d, keypoints %lld, image pairs %zu, matches %zu, database %.1f MiB\n", images,
              static_cast<long long>(truth.num_observations()), contents.pairs.size(), matches,
              static_cast<double>(std::filesystem::file_size(path)) / (1 << 20));
  std::printf("write %.3f s; read %.3f s, read + validate %.3f s; tracks %d (%lld observations); "
              "equal to the reference union-find: %s; peak memory %.0f MiB\n",
              write_s, read_s, total_s, read->num_tracks(),
              static_cast<long long>(read->num_observations()), exact ? "yes" : "NO",
              psfm_bench::PeakResidentMiB());
  std::filesystem::remove(path);
  return exact ? 0 : 1;
}
