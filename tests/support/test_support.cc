#include "support/test_support.h"

#include <cstdlib>
#include <filesystem>

#include "psfm/core/validation.h"
#include "psfm/geometry/radial_distortion.h"
#include "psfm/io/track_io.h"

namespace psfm::testing {

std::mt19937_64& Rng() {
  static std::mt19937_64 rng(TestSeed());
  return rng;
}

std::uint64_t TestSeed() {
  if (const char* s = std::getenv("PSFM_TEST_SEED")) return std::strtoull(s, nullptr, 10);
  return 20261213u;
}

bool SharedDataRequired() {
  const char* value = std::getenv("PSFM_REQUIRE_SHARED_DATA");
  return value != nullptr && std::string(value) != "" && std::string(value) != "0";
}

std::string SharedDataPath(const std::string& relative) {
  if (const char* dir = std::getenv("PSFM_SHARED_DATA_DIR")) return std::string(dir) + "/" + relative;
  return std::string(PSFM_SHARED_DATA_DIR) + "/" + relative;
}

Result<Tracks> ReadSharedTracks(const std::string& relative) {
  Result<RawTracks> raw = io::ReadRawTracks(SharedDataPath(relative));
  if (!raw.ok()) return raw.status();
  Result<Tracks> tracks = ValidateTracks(*raw, {}, nullptr);
  if (!tracks.ok()) return tracks;
  // Pinhole tracks (BAL's undistorted by its own lenses): what the stages take.
  return UndistortByTheirLenses(*tracks);
}

std::string BundledDataPath(const std::string& relative) {
  return std::string(PSFM_SOURCE_DIR) + "/data/" + relative;
}

std::string SourcePath(const std::string& relative) {
  return std::string(PSFM_SOURCE_DIR) + "/" + relative;
}

Mat4 RandomProjectiveTransform() {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-1, 1);
  Mat4 A;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) A(r, c) = g(Rng());
  const Eigen::JacobiSVD<Mat4> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec4 s;
  for (int i = 0; i < 4; ++i) s(i) = std::exp(u(Rng()));
  return svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
}

std::string TempDir(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "psfm_tests";
  if (info) dir /= std::string(info->test_suite_name()) + "." + info->name();
  dir /= name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

bool PathExists(const std::string& path) { return std::filesystem::exists(path); }

double DistanceUpToScale(const MatX& a, const MatX& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return std::numeric_limits<double>::infinity();
  const double na = a.norm(), nb = b.norm();
  if (na == 0.0 || nb == 0.0) return (na == nb) ? 0.0 : std::numeric_limits<double>::infinity();
  const MatX ua = a / na, ub = b / nb;
  return std::min((ua - ub).norm(), (ua + ub).norm());
}

}  // namespace psfm::testing
