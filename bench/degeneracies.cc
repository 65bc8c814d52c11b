// DetectDegeneracies (screening/degeneracies.h) on every shared real set: per set,
// the warnings it raises and, per tested pair, the homography's and the
// fundamental matrix's median errors and GRIC per point (H wins when its GRIC
// is lower), and whether an epipole is inside the image. docs/degeneracies.md.
//
//   bench_degeneracies [--data DIR]      (default ../shared/data of the source tree)
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "psfm/core/validation.h"
#include "psfm/screening/degeneracies.h"
#include "psfm/io/track_io.h"

int main(int argc, char** argv) {
  std::string data = std::string(PSFM_SOURCE_DIR) + "/../shared/data";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--data")) data = argv[i + 1];
  }
  std::vector<std::string> files = {
      "oxford_house/house.measurements.txt",         "oxford_merton1/merton_1.measurements.txt",
      "oxford_library/library.measurements.txt",     "oxford_corridor/corridor.measurements.txt",
      "oxford_dinosaur_trimmed/dinosaur_trimmed.measurements.txt",
      "blender_tracks/desktop_tracks.txt",           "blender_tracks/backyard_tracks.txt"};
  if (std::filesystem::is_directory(data + "/hopkins155")) {
    std::vector<std::string> hopkins;
    for (const auto& entry : std::filesystem::directory_iterator(data + "/hopkins155")) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 17 && name.substr(name.size() - 17) == ".measurements.txt") {
        hopkins.push_back("hopkins155/" + name);
      }
    }
    std::sort(hopkins.begin(), hopkins.end());
    files.insert(files.end(), hopkins.begin(), hopkins.end());
  }
  std::printf("set,warnings,pairs,H_px,F_px,gric_H_per_point,gric_F_per_point,epipole_inside\n");
  for (const std::string& file : files) {
    const std::string path = data + "/" + file;
    if (!std::filesystem::exists(path)) continue;
    psfm::Result<psfm::RawTracks> raw = psfm::io::ReadRawTracks(path);
    if (!raw.ok()) {
      std::printf("%s,read failed: %s\n", file.c_str(), raw.status().message().c_str());
      continue;
    }
    psfm::ValidationSummary validation;
    psfm::Result<psfm::Tracks> tracks = psfm::ValidateTracks(*raw, psfm::ValidationOptions(), &validation);
    if (!tracks.ok()) continue;
    const psfm::DegeneracySummary s = psfm::DetectDegeneracies(*tracks);
    std::string warnings;
    for (const psfm::Warning& w : s.warnings) warnings += (warnings.empty() ? "" : " ") + w.code;
    std::string pairs, h, f, gh, gf, inside;
    char buffer[64];
    for (const psfm::PairDiagnosis& d : s.pairs) {
      const char* sep = pairs.empty() ? "" : " ";
      std::snprintf(buffer, sizeof buffer, "%s%d-%d", sep, d.first, d.second);
      pairs += buffer;
      std::snprintf(buffer, sizeof buffer, "%s%.2f", sep, d.homography_error_px);
      h += buffer;
      std::snprintf(buffer, sizeof buffer, "%s%.2f", sep, d.fundamental_error_px);
      f += buffer;
      std::snprintf(buffer, sizeof buffer, "%s%.2f", sep, d.gric_homography / d.shared_tracks);
      gh += buffer;
      std::snprintf(buffer, sizeof buffer, "%s%.2f", sep, d.gric_fundamental / d.shared_tracks);
      gf += buffer;
      inside += std::string(sep) + (d.epipole_inside ? "1" : "0");
    }
    std::printf("%s,%s,%s,%s,%s,%s,%s,%s\n", file.c_str(), warnings.empty() ? "-" : warnings.c_str(),
                pairs.c_str(), h.c_str(), f.c_str(), gh.c_str(), gf.c_str(), inside.c_str());
  }
  return 0;
}
