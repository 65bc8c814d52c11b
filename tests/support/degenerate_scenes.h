// Small scenes whose geometry is degenerate for projective reconstruction, for
// the tests of screening/degeneracies.h and of what Reconstruct does with them: 8
// frames, 60 points in the unit cube (or on the plane z = 0), 0.5 px of noise,
// every point seen in every frame.
#pragma once

#include <cstdint>

#include "psfm/core/tracks.h"
#include "psfm/core/types.h"

namespace psfm::testing {

enum class DegenerateKind {
  kGeneral,         // centres on an arc, looking at the cube: not degenerate
  kPlanar,          // the general cameras, points on a plane
  kPureRotation,    // one centre, the cameras turning
  kForwardMotion,   // moving along the optical axis, toward the cube
  kRepeatedFirst,   // the general scene with frame 1 an exact copy of frame 0
};

struct DegenerateScene {
  Tracks tracks;
  Cameras cameras;
};

DegenerateScene MakeDegenerateScene(DegenerateKind kind, std::uint64_t seed);

}  // namespace psfm::testing
