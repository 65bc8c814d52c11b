#include "psfm/geometry/radial_distortion.h"

#include "psfm/core/check.h"

#include <algorithm>
#include <cstdio>
#include <string>

namespace psfm {

void DistortJacobians(const RadialDistortion& d, const Vec2& undistorted, Eigen::Matrix2d* d_point,
                      Eigen::Matrix2d* d_k) {
  const Vec2 delta = undistorted - d.centre;
  const double u2 = d.unit * d.unit;
  const double s = delta.squaredNorm() / u2;
  if (d_point) {
    // x_d = c + δ f(s): f I + δ (∂f/∂δ)ᵀ, ∂f/∂δ = (k1 + 2 k2 s) 2 δ / unit².
    const double factor = RadialFactor(d.k1, d.k2, s);
    const Vec2 df = (d.k1 + 2.0 * d.k2 * s) * 2.0 * delta / u2;
    *d_point = factor * Eigen::Matrix2d::Identity() + delta * df.transpose();
  }
  if (d_k) {
    d_k->col(0) = delta * s;
    d_k->col(1) = delta * (s * s);
  }
}

double MonotoneRadius(double k1, double k2) {
  // g(s) = 1 + 3 k1 s + 5 k2 s², s = ρ² >= 0, g(0) = 1: its first positive
  // root, if any.
  const double infinity = std::numeric_limits<double>::infinity();
  const double a = 5.0 * k2, b = 3.0 * k1;
  double root = infinity;
  if (a == 0.0) {
    if (b < 0.0) root = -1.0 / b;
  } else {
    const double discriminant = b * b - 4.0 * a;
    if (discriminant >= 0.0) {
      // Both roots without cancellation: q / a and 1 / q.
      const double q = -0.5 * (b + std::copysign(std::sqrt(discriminant), b));
      for (const double s : {q / a, q != 0.0 ? 1.0 / q : infinity}) {
        if (s > 0.0) root = std::min(root, s);
      }
    }
  }
  return std::sqrt(root);
}

bool UndistortRadius(double distorted, double k1, double k2, double* radius) {
  if (!std::isfinite(distorted) || !std::isfinite(k1) || !std::isfinite(k2) || distorted < 0.0) {
    return false;
  }
  const double limit = MonotoneRadius(k1, k2);
  // From inside the fold, where the map increases.
  double r = std::min(distorted, 0.99 * limit);
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double r2 = r * r;
    const double value = r * RadialFactor(k1, k2, r2) - distorted;
    const double slope = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2;
    if (!(slope > 0.0)) return false;
    const double step = value / slope;
    r -= step;
    if (!std::isfinite(r) || r < 0.0) return false;
    if (std::abs(step) <= 1e-15 * std::max(r, 1e-300)) break;
  }
  const double residual = r * RadialFactor(k1, k2, r * r) - distorted;
  if (!(std::abs(residual) <= 1e-12 * std::max(distorted, 1e-300)) || !(r < limit)) return false;
  *radius = r;
  return true;
}

bool Undistort(const RadialDistortion& d, const Vec2& distorted, Vec2* undistorted) {
  const Vec2 delta = distorted - d.centre;
  const double rho = delta.norm() / d.unit;
  if (!std::isfinite(rho)) return false;
  if (rho == 0.0) {
    *undistorted = distorted;
    return true;
  }
  double r = 0.0;
  if (!UndistortRadius(rho, d.k1, d.k2, &r)) return false;
  *undistorted = d.centre + delta * (r / rho);
  return true;
}

void ToFocalNormalized(const RadialDistortion& d, double focal, double* k1, double* k2) {
  const double ratio2 = (focal / d.unit) * (focal / d.unit);
  *k1 = d.k1 * ratio2;
  *k2 = d.k2 * ratio2 * ratio2;
}

RadialDistortion FromFocalNormalized(double k1, double k2, double focal, const Vec2& centre,
                                     double unit) {
  RadialDistortion d;
  d.centre = centre;
  d.unit = unit;
  const double ratio2 = (unit / focal) * (unit / focal);
  d.k1 = k1 * ratio2;
  d.k2 = k2 * ratio2 * ratio2;
  return d;
}

Result<Tracks> UndistortTracks(const Tracks& tracks, const std::vector<RadialDistortion>& lenses) {
  if (lenses.empty()) return tracks;
  PSFM_CHECK_MSG(static_cast<int>(lenses.size()) == tracks.num_frames(),
                 lenses.size() << " lenses for " << tracks.num_frames() << " frames");
  std::vector<Observation> observations(tracks.observations().begin(), tracks.observations().end());
  for (Observation& o : observations) {
    const RadialDistortion& lens = lenses[o.frame];
    if (lens.IsIdentity()) continue;
    Vec2 x;
    if (!Undistort(lens, Vec2(o.x, o.y), &x)) {
      return Status::InvalidInput(
          "the observation of track " + std::to_string(tracks.track_label(o.track)) +
          " in frame " + std::to_string(tracks.frame_info(o.frame).label) +
          " lies beyond the fold of its lens (k1 " + std::to_string(lens.k1) + ", k2 " +
          std::to_string(lens.k2) + "): the distortion has no inverse there");
    }
    o.x = x.x();
    o.y = x.y();
  }
  Tracks undistorted(tracks.num_frames(), tracks.num_tracks(), std::move(observations));
  std::vector<FrameInfo> infos = tracks.frame_infos();
  for (FrameInfo& info : infos) info.lens.reset();
  undistorted.set_frame_infos(std::move(infos));
  undistorted.set_track_labels(tracks.track_labels());
  return undistorted;
}

Result<Tracks> UndistortByTheirLenses(const Tracks& tracks) {
  if (!HasLens(tracks)) return tracks;
  return UndistortTracks(tracks, StartingLenses(tracks));
}

std::vector<UndeterminedLens> UndeterminedLenses(const Tracks& observed,
                                                 const std::vector<RadialDistortion>& lenses) {
  std::vector<UndeterminedLens> out;
  std::vector<double> radii;
  for (FrameIndex f = 0; f < observed.num_frames(); ++f) {
    const RadialDistortion& lens = lenses[f];
    radii.clear();
    for (const Observation& o : observed.frame_observations(f)) {
      radii.push_back((Vec2(o.x, o.y) - lens.centre).norm() / lens.unit);
    }
    if (static_cast<int>(radii.size()) < kMinLensObservations) {
      out.push_back({f, std::to_string(radii.size()) + " observations"});
      continue;
    }
    auto at = radii.begin() + static_cast<std::ptrdiff_t>(radii.size() * 9 / 10);
    std::nth_element(radii.begin(), at, radii.end());
    if (*at < kMinLensRadius) {
      char text[64];
      std::snprintf(text, sizeof text, "points within rho %.3f of the centre", *at);
      out.push_back({f, text});
    }
  }
  return out;
}

std::vector<FrameIndex> FoldingLenses(const Tracks& observed,
                                      const std::vector<RadialDistortion>& lenses) {
  std::vector<FrameIndex> out;
  for (FrameIndex f = 0; f < observed.num_frames(); ++f) {
    const RadialDistortion& lens = lenses[f];
    const double fold = MonotoneRadius(lens.k1, lens.k2);
    if (!std::isfinite(fold)) continue;
    const double highest = fold * RadialFactor(lens.k1, lens.k2, fold * fold);
    double extent = 0.0;
    for (const Observation& o : observed.frame_observations(f)) {
      extent = std::max(extent, (Vec2(o.x, o.y) - lens.centre).norm() / lens.unit);
    }
    if (extent >= highest) out.push_back(f);
  }
  return out;
}

bool HasLens(const Tracks& tracks) {
  for (const FrameInfo& info : tracks.frame_infos()) {
    if (info.lens) return true;
  }
  return false;
}

std::vector<RadialDistortion> StartingLenses(const Tracks& tracks) {
  // Frames of unknown size: the box around every observation stands in for
  // the image.
  Vec2 low = Vec2::Constant(std::numeric_limits<double>::infinity()), high = -low;
  for (const Observation& o : tracks.observations()) {
    low = low.cwiseMin(Vec2(o.x, o.y));
    high = high.cwiseMax(Vec2(o.x, o.y));
  }
  if (!low.allFinite()) low = high = Vec2::Zero();
  std::vector<RadialDistortion> lenses(static_cast<std::size_t>(tracks.num_frames()));
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    const FrameInfo& info = tracks.frame_info(f);
    RadialDistortion& lens = lenses[f];
    if (info.lens) {
      lens = *info.lens;
    } else if (info.width > 0 && info.height > 0) {
      lens.centre = Vec2(0.5 * (info.width - 1), 0.5 * (info.height - 1));
      lens.unit = 0.5 * std::hypot(info.width, info.height);
    } else {
      lens.centre = 0.5 * (low + high);
      lens.unit = std::max(1.0, 0.5 * (high - low).norm());
    }
  }
  return lenses;
}

}  // namespace psfm
