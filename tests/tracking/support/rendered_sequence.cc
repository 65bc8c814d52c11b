#include "tracking/support/rendered_sequence.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "psfm/core/check.h"

namespace psfm::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kElevationDeg = 20;
constexpr double kBackground = 96;  // grey level of rays that hit nothing
// A ray must leave its origin by this much before a hit counts, so that a ray
// started on a surface does not find that surface again.
constexpr double kMinHit = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();

// splitmix64: a fixed, portable stream (std distributions differ between
// standard libraries, and the images should not).
class Stream {
 public:
  explicit Stream(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1p-53; }  // [0, 1)
  // Box-Muller; the second value of each pair is kept for the next call.
  double Gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - Uniform();  // (0, 1]: log stays finite
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * kPi * u2);
    has_spare_ = true;
    return r * std::cos(2 * kPi * u2);
  }

 private:
  std::uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// Independent streams for independent purposes: the textures do not change
// with the noise, nor one frame's noise with another's.
std::uint64_t SubSeed(std::uint64_t seed, std::uint64_t purpose) {
  return Stream(seed ^ (purpose * 0xd1b54a32d192ed03ULL)).Next();
}

// ---- Texture ---------------------------------------------------------------

// Scales of the texture. The finer ones give the corners a tracker needs at
// the depths of the boxes (about 100 px per unit); the coarse one keeps large
// areas from looking uniform once the fine ones fade out in the distance.
struct Octave {
  float cell;  // lattice spacing, world units
  float amplitude;
  bool sharp;  // tiles with soft edges rather than smooth blobs
};
constexpr std::array<Octave, 4> kOctaves = {{
    {0.80f, 0.50f, false},
    {0.25f, 1.00f, true},
    {0.10f, 0.80f, false},
    {0.045f, 0.60f, false},
}};
constexpr float kContrast = 0.8f;  // gain on the sum of the octaves

// The four octaves are evaluated side by side, one per lane: the texture is most
// of the render time. GCC/Clang vector extensions compile to SSE or NEON
// alike, unlike intrinsics.
typedef float Float4 __attribute__((vector_size(16)));
typedef std::int32_t Int4 __attribute__((vector_size(16)));
static_assert(kOctaves.size() == 4, "one octave per lane of Float4");
constexpr Float4 kInvCell = {1 / kOctaves[0].cell, 1 / kOctaves[1].cell, 1 / kOctaves[2].cell,
                             1 / kOctaves[3].cell};
constexpr Float4 kSharpLane = {kOctaves[0].sharp, kOctaves[1].sharp, kOctaves[2].sharp,
                               kOctaves[3].sharp};

constexpr int kTableBits = 8;
constexpr int kTableSize = 1 << kTableBits;  // lattice values repeat after this many cells
constexpr int kTableMask = kTableSize - 1;

// ---- Geometry --------------------------------------------------------------

// The scene is fixed (only its textures come from the seed), so its surfaces
// are constants and the hit tests unroll over them.
struct Rect {
  int axis;  // the plane x[axis] = level
  double level;
  int a1, a2;  // the two other axes, and the bounds on them
  double lo1, hi1, lo2, hi2;
};
struct Box {
  double lo[3], hi[3];
};
// Large enough that their outer borders stay out of view for the default
// camera; the wall's top is low enough to leave a background strip.
constexpr std::array<Rect, 2> kRects = {{
    {1, -1.0, 0, 2, -30, 30, -8, 30},   // ground y = -1
    {2, -8.0, 0, 1, -30, 30, -1, 1.8},  // back wall z = -8
}};
constexpr std::array<Box, 3> kBoxes = {{
    {{-1, -1, -1}, {1, 1, 1}},
    {{-3.3, -1, -2.8}, {-2.1, 0.5, -1.6}},  // behind, left: hidden by the first as the camera orbits
    {{1.2, -1, 1.1}, {2.0, -0.2, 1.9}},     // in front, right
}};
// Surfaces: the rectangles, then 6 faces per box (2 * axis + 1 for the face
// whose normal is +axis), so that a hit names its surface without a search.
constexpr std::size_t kNumSurfaces = kRects.size() + 6 * kBoxes.size();
constexpr unsigned kAllBoxes = (1u << kBoxes.size()) - 1;

struct Surface {
  int u_axis, v_axis;  // world axes used as texture coordinates
  int normal_axis;
  float shade;  // Lambert factor of the face
  // Per octave, where the surface's (u, v) origin falls in the lattice, so
  // that faces do not look alike.
  Float4 offset_u, offset_v;
};

// Everything a ray of one frame needs that does not depend on the ray. Plain
// arrays rather than Eigen: the hot loop should not carry index checks.
struct View {
  double centre[3];
  // Direction of the ray through (x, y): first + x * per_x + y * per_y. Its
  // component along the optical axis is 1, so a hit's ray parameter is its
  // depth.
  double first[3], per_x[3], per_y[3];
  // Bounds relative to the centre: the same subtractions for every ray.
  double rect_level[kRects.size()];
  double box_lo[kBoxes.size()][3], box_hi[kBoxes.size()][3];
  // Image rectangle (x0, y0, x1, y1) outside which a box cannot be hit: the
  // renderer skips most box tests with it.
  int box_window[kBoxes.size()][4];
};

struct Hit {
  double t = kInf;
  int surface = -1;  // -1: background
};

void RayDirection(const View& v, double x, double y, double dir[3]) {
  // Written out: -O2 does not unroll, and a loop costs twice the arithmetic.
  dir[0] = v.first[0] + x * v.per_x[0] + y * v.per_y[0];
  dir[1] = v.first[1] + x * v.per_x[1] + y * v.per_y[1];
  dir[2] = v.first[2] + x * v.per_x[2] + y * v.per_y[2];
}

template <std::size_t I>
void HitRect(const View& view, const double dir[3], Hit* best) {
  constexpr Rect r = kRects[I];
  const double t = view.rect_level[I] / dir[r.axis];
  if (!(t > kMinHit && t < best->t)) return;
  const double p1 = view.centre[r.a1] + t * dir[r.a1];
  const double p2 = view.centre[r.a2] + t * dir[r.a2];
  if (p1 >= r.lo1 && p1 <= r.hi1 && p2 >= r.lo2 && p2 <= r.hi2) *best = {t, static_cast<int>(I)};
}

// Slabs: the entry parameter is the largest of the per-axis entries, and the
// axis that gives it is the face entered.
template <std::size_t B>
void HitBox(const View& view, const double dir[3], const double inv[3], Hit* best) {
  double enter[3], t_far = kInf;
  for (int a = 0; a < 3; ++a) {
    const double t0 = view.box_lo[B][a] * inv[a], t1 = view.box_hi[B][a] * inv[a];
    enter[a] = std::min(t0, t1);
    t_far = std::min(t_far, std::max(t0, t1));
  }
  const double t_near = std::max(enter[0], std::max(enter[1], enter[2]));
  if (!(t_near <= t_far && t_near > kMinHit && t_near < best->t)) return;
  const int axis = t_near == enter[0] ? 0 : t_near == enter[1] ? 1 : 2;
  // A ray going down the axis enters through the face whose normal is +axis.
  const int positive_face = dir[axis] < 0 ? 1 : 0;
  *best = {t_near, static_cast<int>(kRects.size() + 6 * B) + 2 * axis + positive_face};
}

template <std::size_t... I, std::size_t... B>
Hit IntersectAll(const View& view, const double dir[3], unsigned boxes,
                 std::index_sequence<I...>, std::index_sequence<B...>) {
  Hit best;
  (HitRect<I>(view, dir, &best), ...);
  if (boxes != 0) {
    const double inv[3] = {1 / dir[0], 1 / dir[1], 1 / dir[2]};
    ((boxes & (1u << B) ? HitBox<B>(view, dir, inv, &best) : void()), ...);
  }
  return best;
}

// The nearest hit of centre + t dir with t > kMinHit among the rectangles and
// the boxes in `boxes` (a bit mask). Culling boxes that cannot be hit changes
// nothing, so the render and BackProject agree exactly.
Hit Intersect(const View& view, const double dir[3], unsigned boxes) {
  return IntersectAll(view, dir, boxes, std::make_index_sequence<kRects.size()>(),
                      std::make_index_sequence<kBoxes.size()>());
}

// The image rectangle that holds a box in a view, or the whole plane when the
// box reaches behind the camera.
void BoxWindow(const View& v, std::size_t b, const Vec3& right, const Vec3& down,
               const Vec3& forward, double focal, double cx, double cy, int window[4]) {
  double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
  // The box is the convex hull of its corners, so their image bounds hold all
  // of it as long as every corner is in front of the camera.
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 rel(corner & 1 ? v.box_hi[b][0] : v.box_lo[b][0],
                   corner & 2 ? v.box_hi[b][1] : v.box_lo[b][1],
                   corner & 4 ? v.box_hi[b][2] : v.box_lo[b][2]);
    const double depth = forward.dot(rel);
    if (!(depth > 0)) {
      window[0] = window[1] = std::numeric_limits<int>::min();
      window[2] = window[3] = std::numeric_limits<int>::max();
      return;
    }
    const double x = cx + focal * right.dot(rel) / depth;
    const double y = cy + focal * down.dot(rel) / depth;
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  // Two pixels of margin: samples reach half a pixel beyond their pixel, and
  // rounding must never cull a hit.
  auto to_int = [](double value) { return static_cast<int>(std::clamp(value, -1e6, 1e6)); };
  window[0] = to_int(std::floor(x0) - 2), window[1] = to_int(std::floor(y0) - 2);
  window[2] = to_int(std::ceil(x1) + 2), window[3] = to_int(std::ceil(y1) + 2);
}

unsigned BoxesAt(const View& view, int x, int y) {
  unsigned mask = 0;
  for (std::size_t b = 0; b < kBoxes.size(); ++b) {
    const int* w = view.box_window[b];
    if (x >= w[0] && y >= w[1] && x <= w[2] && y <= w[3]) mask |= 1u << b;
  }
  return mask;
}

}  // namespace

// The surfaces' looks and the frames' views; the geometry itself is kRects and
// kBoxes.
class RenderedScene {
 public:
  RenderedScene(const RenderedSequenceOptions& options, std::uint64_t seed);

  // How much of each octave survives band-limiting at a hit, times its
  // amplitude.
  Float4 OctaveWeights(const View& view, const double dir[3], const Hit& hit) const;
  // The grey level (0..255 scale, before noise) seen along dir at the hit.
  double Grey(const View& view, const double dir[3], const Hit& hit,
              const Float4& weights) const;
  void Render(int frame, double noise_sigma, int supersampling, std::uint64_t noise_seed,
              cv::Mat* image) const;

  const View& view(int frame) const {
    PSFM_CHECK_MSG(frame >= 0 && frame < static_cast<int>(views_.size()), "frame " << frame);
    return views_[static_cast<std::size_t>(frame)];
  }
  Hit Cast(int frame, double x, double y, double dir[3]) const {
    const View& v = view(frame);
    RayDirection(v, x, y, dir);
    return Intersect(v, dir, kAllBoxes);
  }

 private:
  std::array<Surface, kNumSurfaces> surfaces_;
  std::vector<View> views_;
  // Per lattice cell (kTableSize^2, wrapping), the values in [0, 1] at its
  // corners (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1): one load per octave.
  std::vector<Float4> cells_;
  double focal_;
  // The band-limiting is worked out for the first camera and used for all:
  // the texture is then a fixed function on the surfaces, seen alike by every
  // frame (brightness constancy), not faded differently per view.
  Vec3 reference_centre_;
};

RenderedScene::RenderedScene(const RenderedSequenceOptions& options, std::uint64_t seed)
    : focal_(options.focal_px) {
  Stream texture_stream(SubSeed(seed, 1));
  std::vector<float> lattice(kTableSize * kTableSize);
  for (float& value : lattice) value = static_cast<float>(texture_stream.Uniform());
  cells_.resize(lattice.size());
  for (int y = 0; y < kTableSize; ++y) {
    for (int x = 0; x < kTableSize; ++x) {
      const int x1 = (x + 1) & kTableMask, y1 = (y + 1) & kTableMask;
      cells_[static_cast<std::size_t>(y * kTableSize + x)] =
          Float4{lattice[static_cast<std::size_t>(y * kTableSize + x)],
                 lattice[static_cast<std::size_t>(y * kTableSize + x1)],
                 lattice[static_cast<std::size_t>(y1 * kTableSize + x)],
                 lattice[static_cast<std::size_t>(y1 * kTableSize + x1)]};
    }
  }

  const Vec3 light = Vec3(0.4, 1.0, 0.6).normalized();
  auto make_surface = [&](int normal_axis, double normal_sign) {
    Surface s;
    s.normal_axis = normal_axis;
    s.u_axis = normal_axis == 0 ? 2 : 0;
    s.v_axis = normal_axis == 1 ? 2 : 1;
    // Ambient plus diffuse: no face is black, and faces at different angles
    // keep different brightness, like real boxes.
    const double cosine = normal_sign * light[normal_axis];
    s.shade = static_cast<float>(0.55 + 0.45 * std::max(0.0, cosine));
    for (int k = 0; k < 4; ++k) {
      s.offset_u[k] = static_cast<float>(texture_stream.Uniform()) * kTableSize;
      s.offset_v[k] = static_cast<float>(texture_stream.Uniform()) * kTableSize;
    }
    return s;
  };
  std::size_t next = 0;
  for (const Rect& r : kRects) surfaces_[next++] = make_surface(r.axis, 1);  // both face the cameras
  for (std::size_t b = 0; b < kBoxes.size(); ++b) {
    for (int axis = 0; axis < 3; ++axis) {
      surfaces_[next++] = make_surface(axis, -1);
      surfaces_[next++] = make_surface(axis, 1);
    }
  }

  const double elevation = kElevationDeg * kPi / 180;
  const double f = options.focal_px;
  const double cx = (options.width - 1) / 2.0, cy = (options.height - 1) / 2.0;
  for (int frame = 0; frame < options.num_frames; ++frame) {
    const double azimuth = frame * options.degrees_per_frame * kPi / 180;
    const Vec3 centre = options.distance * Vec3(std::cos(elevation) * std::sin(azimuth),
                                                std::sin(elevation),
                                                std::cos(elevation) * std::cos(azimuth));
    const Vec3 forward = -centre.normalized();
    const Vec3 right = forward.cross(Vec3::UnitY()).normalized();
    const Vec3 down = forward.cross(right);
    // R's rows are right, down, forward; the ray through (x, y) is
    // R^T K^-1 (x, y, 1).
    const Vec3 first = forward - (cx / f) * right - (cy / f) * down;
    View v;
    for (int a = 0; a < 3; ++a) {
      v.centre[a] = centre[a];
      v.first[a] = first[a];
      v.per_x[a] = right[a] / f;
      v.per_y[a] = down[a] / f;
    }
    for (std::size_t i = 0; i < kRects.size(); ++i) {
      v.rect_level[i] = kRects[i].level - centre[kRects[i].axis];
    }
    for (std::size_t b = 0; b < kBoxes.size(); ++b) {
      for (int a = 0; a < 3; ++a) {
        v.box_lo[b][a] = kBoxes[b].lo[a] - centre[a];
        v.box_hi[b][a] = kBoxes[b].hi[a] - centre[a];
      }
      BoxWindow(v, b, right, down, forward, f, cx, cy, v.box_window[b]);
    }
    views_.push_back(v);
    if (frame == 0) reference_centre_ = centre;
  }
}

Float4 RenderedScene::OctaveWeights(const View& view, const double dir[3],
                                    const Hit& hit) const {
  const Surface& s = surfaces_[static_cast<std::size_t>(hit.surface)];
  Vec3 ray;  // from the reference camera to the hit
  for (int a = 0; a < 3; ++a) ray[a] = view.centre[a] + hit.t * dir[a] - reference_centre_[a];
  const double distance = ray.norm();
  // Pixels per world unit on the surface in the reference camera: the focal
  // length over the distance, shrunk by obliquity. The square root of the
  // cosine is a compromise between the short and the long axis of the
  // footprint, so that the ground far away neither aliases nor goes flat.
  const double cosine = std::max(std::abs(ray[s.normal_axis]) / distance, 1e-3);
  const float pixels_per_unit = static_cast<float>(focal_ * std::sqrt(cosine) / distance);
  Float4 weights;
  for (int k = 0; k < 4; ++k) {
    // Full contrast from 4 pixels per cell, none below 2: finer cells would
    // only alias, and at their mean they leave the brightness unchanged.
    const float ramp = kOctaves[k].cell * pixels_per_unit * 0.5f - 1.0f;
    weights[k] = kOctaves[k].amplitude * std::min(1.0f, std::max(0.0f, ramp));
  }
  return weights;
}

// Value noise per octave: the lattice values around the point, interpolated
// with a smoothstep (C1, so the image gradients a tracker sees are continuous).
double RenderedScene::Grey(const View& view, const double dir[3], const Hit& hit,
                           const Float4& weights) const {
  if (hit.surface < 0) return kBackground;
  const Surface& s = surfaces_[static_cast<std::size_t>(hit.surface)];
  const float u = static_cast<float>(view.centre[s.u_axis] + hit.t * dir[s.u_axis]);
  const float v = static_cast<float>(view.centre[s.v_axis] + hit.t * dir[s.v_axis]);
  const Float4 x = u * kInvCell + s.offset_u, y = v * kInvCell + s.offset_v;
  // Floor: truncation, less one where it rounded a negative value up (a true
  // comparison is -1). Small lattice coordinates keep float precision: a
  // large shift to make them positive would quantize the coarse octave.
  Int4 ix = __builtin_convertvector(x, Int4), iy = __builtin_convertvector(y, Int4);
  ix += __builtin_convertvector(ix, Float4) > x;
  iy += __builtin_convertvector(iy, Float4) > y;
  Float4 fx = x - __builtin_convertvector(ix, Float4);
  Float4 fy = y - __builtin_convertvector(iy, Float4);
  fx = fx * fx * (3 - 2 * fx);
  fy = fy * fy * (3 - 2 * fy);
  // The smoothstep applied twice is steeper in the middle and flatter at the
  // ends: flat tiles with soft edges, still C1.
  fx += kSharpLane * (fx * fx * (3 - 2 * fx) - fx);
  fy += kSharpLane * (fy * fy * (3 - 2 * fy) - fy);
  const Int4 index = (iy & kTableMask) * kTableSize + (ix & kTableMask);
  const Float4 c0 = cells_[static_cast<std::size_t>(index[0])];
  const Float4 c1 = cells_[static_cast<std::size_t>(index[1])];
  const Float4 c2 = cells_[static_cast<std::size_t>(index[2])];
  const Float4 c3 = cells_[static_cast<std::size_t>(index[3])];
  // Transposed so that each corner holds the four octaves, in one expression
  // each: filling lanes one at a time goes through memory and stalls.
  const Float4 t00 = {c0[0], c1[0], c2[0], c3[0]};
  const Float4 t10 = {c0[1], c1[1], c2[1], c3[1]};
  const Float4 t01 = {c0[2], c1[2], c2[2], c3[2]};
  const Float4 t11 = {c0[3], c1[3], c2[3], c3[3]};
  const Float4 top = t00 + fx * (t10 - t00), bottom = t01 + fx * (t11 - t01);
  const Float4 terms = weights * (top + fy * (bottom - top) - 0.5f);
  const float sum = terms[0] + terms[1] + terms[2] + terms[3];
  // min/max rather than std::clamp, whose references compile to branches.
  const float value = std::min(1.0f, std::max(0.0f, 0.5f + kContrast * sum));
  return s.shade * (16 + 224 * value);
}

void RenderedScene::Render(int frame, double noise_sigma, int supersampling,
                           std::uint64_t noise_seed, cv::Mat* image) const {
  const View& v = view(frame);
  const int s = supersampling;
  const double inv_samples = 1.0 / (s * s);
  // Sample positions within a pixel: the centres of an s x s grid of cells.
  std::vector<double> offsets(static_cast<std::size_t>(s));
  for (int i = 0; i < s; ++i) offsets[static_cast<std::size_t>(i)] = (i + 0.5) / s - 0.5;
  Stream noise(noise_seed);
  for (int y = 0; y < image->rows; ++y) {
    std::uint8_t* row = image->ptr<std::uint8_t>(y);
    for (int x = 0; x < image->cols; ++x) {
      const unsigned boxes = BoxesAt(v, x, y);
      // Distance and obliquity change little within a pixel: the band-limiting
      // of the texture is worked out once per surface per pixel.
      Float4 weights = {};
      int weights_surface = -1;
      double sum = 0;
      for (const double offset_y : offsets) {
        const double sy = y + offset_y;
        for (const double offset_x : offsets) {
          const double sx = x + offset_x;
          double dir[3];
          RayDirection(v, sx, sy, dir);
          const Hit hit = Intersect(v, dir, boxes);
          if (hit.surface >= 0 && hit.surface != weights_surface) {
            weights = OctaveWeights(v, dir, hit);
            weights_surface = hit.surface;
          }
          sum += Grey(v, dir, hit, weights);
        }
      }
      const double grey = sum * inv_samples + noise_sigma * noise.Gaussian();
      // Non-negative once clamped, so truncation after + 0.5 rounds.
      row[x] = static_cast<std::uint8_t>(std::min(255.0, std::max(0.0, grey)) + 0.5);
    }
  }
}

bool RenderedSequence::BackProject(int frame, double x, double y, Vec3* X) const {
  double dir[3];
  const Hit hit = scene_->Cast(frame, x, y, dir);
  if (hit.surface < 0) return false;
  const View& v = scene_->view(frame);
  for (int a = 0; a < 3; ++a) (*X)[a] = v.centre[a] + hit.t * dir[a];
  return true;
}

int RenderedSequence::SurfaceAt(int frame, double x, double y) const {
  double dir[3];
  return scene_->Cast(frame, x, y, dir).surface;
}

bool RenderedSequence::OnOneSurface(int frame, double x, double y, double radius) const {
  PSFM_CHECK(radius >= 0);
  const int first = SurfaceAt(frame, x, y);
  if (first < 0) return false;
  const int steps = static_cast<int>(std::ceil(2 * radius));
  for (int i = 0; i <= steps; ++i) {
    for (int j = 0; j <= steps; ++j) {
      const double dx = steps == 0 ? 0 : -radius + 2 * radius * i / steps;
      const double dy = steps == 0 ? 0 : -radius + 2 * radius * j / steps;
      if (SurfaceAt(frame, x + dx, y + dy) != first) return false;
    }
  }
  return true;
}

RenderedSequence RenderSequence(const RenderedSequenceOptions& options, std::uint64_t seed) {
  PSFM_CHECK(options.num_frames >= 1);
  PSFM_CHECK(options.width >= 1 && options.height >= 1);
  PSFM_CHECK(options.focal_px > 0);
  PSFM_CHECK(options.supersampling >= 1);
  PSFM_CHECK(options.noise_sigma >= 0);
  // At 20 degrees elevation the camera then stays above the tallest box (top
  // y = 1), hence outside every box.
  PSFM_CHECK_MSG(options.distance >= 3, "distance " << options.distance);

  auto scene = std::make_shared<RenderedScene>(options, seed);
  RenderedSequence sequence;
  const double f = options.focal_px;
  const double cx = (options.width - 1) / 2.0, cy = (options.height - 1) / 2.0;
  Mat3 K;
  K << f, 0, cx, 0, f, cy, 0, 0, 1;
  for (int frame = 0; frame < options.num_frames; ++frame) {
    const View& v = scene->view(frame);
    const Vec3 per_x(v.per_x[0], v.per_x[1], v.per_x[2]);
    const Vec3 per_y(v.per_y[0], v.per_y[1], v.per_y[2]);
    const Vec3 first(v.first[0], v.first[1], v.first[2]);
    const Vec3 centre(v.centre[0], v.centre[1], v.centre[2]);
    Mat3 R;
    R.row(0) = f * per_x.transpose();
    R.row(1) = f * per_y.transpose();
    R.row(2) = (first + cx * per_x + cy * per_y).transpose();
    Mat34 Rt;
    Rt << R, -R * centre;
    sequence.cameras.push_back(K * Rt);

    cv::Mat image(options.height, options.width, CV_8UC1);
    scene->Render(frame, options.noise_sigma, options.supersampling,
                  SubSeed(seed, 1000 + static_cast<std::uint64_t>(frame)), &image);
    sequence.images.push_back(image);
  }
  sequence.scene_ = std::move(scene);
  return sequence;
}

}  // namespace psfm::testing
