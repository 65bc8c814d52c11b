#include "support/degenerate_scenes.h"

#include <random>
#include <vector>

namespace psfm::testing {
namespace {

Mat34 LookAt(const Vec3& centre, const Vec3& target) {
  const Vec3 z = (target - centre).normalized();
  const Vec3 x = Vec3::UnitY().cross(z).normalized();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  Mat3 K;
  K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  Mat34 Rt;
  Rt << R, -R * centre;
  return K * Rt;
}

}  // namespace

DegenerateScene MakeDegenerateScene(DegenerateKind kind, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  const int num_frames = 8, num_points = 60;
  std::vector<Vec3> points(num_points);
  for (Vec3& X : points) {
    X = Vec3(unit(rng), unit(rng), kind == DegenerateKind::kPlanar ? 0.0 : unit(rng));
  }
  DegenerateScene scene;
  for (int i = 0; i < num_frames; ++i) {
    const double a = 0.08 * i;
    switch (kind) {
      case DegenerateKind::kPureRotation:
        scene.cameras.push_back(LookAt(Vec3(0, 0, -6), Vec3(0.3 * std::sin(2 * a), 0.1 * i, 0)));
        break;
      case DegenerateKind::kForwardMotion:
        scene.cameras.push_back(LookAt(Vec3(0.01 * i, 0, -6 + 0.4 * i), Vec3(0.01 * i, 0, 10)));
        break;
      default:
        scene.cameras.push_back(LookAt(Vec3(6 * std::sin(a), 0.3 * i, -6 * std::cos(a)), Vec3::Zero()));
    }
  }
  if (kind == DegenerateKind::kRepeatedFirst) scene.cameras[1] = scene.cameras[0];
  std::vector<Observation> observations;
  for (int i = 0; i < num_frames; ++i) {
    for (int j = 0; j < num_points; ++j) {
      const Vec3 x = scene.cameras[i] * points[j].homogeneous();
      observations.push_back({x(0) / x(2) + noise(rng), x(1) / x(2) + noise(rng), i, j});
    }
  }
  if (kind == DegenerateKind::kRepeatedFirst) {
    // The same image twice: the same measurements, noise included.
    for (int j = 0; j < num_points; ++j) observations[num_points + j] = {observations[j].x, observations[j].y, 1, j};
  }
  scene.tracks = Tracks(num_frames, num_points, std::move(observations));
  return scene;
}

}  // namespace psfm::testing
