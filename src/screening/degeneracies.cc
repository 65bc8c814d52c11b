#include "psfm/screening/degeneracies.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "psfm/core/check.h"
#include "psfm/core/frame_pairs.h"
#include "psfm/geometry/fundamental.h"
#include "psfm/geometry/homography.h"

namespace psfm {

bool DegeneracyOptions::Check(std::string* why) const {
  auto fail = [&](const char* what) {
    if (why) *why = what;
    return false;
  };
  if (max_pairs < 1) return fail("degeneracies.max_pairs must be >= 1");
  if (min_shared_tracks < 8) return fail("degeneracies.min_shared_tracks must be >= 8");
  if (!(min_sigma_px > 0)) return fail("degeneracies.min_sigma_px must be > 0");
  if (!(zero_baseline_px >= 0)) return fail("degeneracies.zero_baseline_px must be >= 0");
  if (!(rotation_eigen_spread >= 0)) return fail("degeneracies.rotation_eigen_spread must be >= 0");
  return true;
}

namespace {

// The observations f and g share, as matched pixel lists.
void SharedPoints(const Tracks& tracks, FrameIndex f, FrameIndex g, std::vector<Vec2>* x1,
                  std::vector<Vec2>* x2) {
  x1->clear();
  x2->clear();
  for (const Observation& o : tracks.frame_observations(f)) {
    if (const Observation* p = tracks.Find(g, o.track)) {
      x1->emplace_back(o.x, o.y);
      x2->emplace_back(p->x, p->y);
    }
  }
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  auto middle = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), middle, v.end());
  return *middle;
}

bool Inside(const Vec3& e, const std::vector<Vec2>& points) {
  if (!(std::abs(e(2)) > 1e-12)) return false;
  const Vec2 p = e.head<2>() / e(2);
  Vec2 lo = points[0], hi = points[0];
  for (const Vec2& x : points) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}

double MedianSampson(const Mat3& F, const std::vector<Vec2>& x1, const std::vector<Vec2>& x2) {
  std::vector<double> d(x1.size());
  for (std::size_t j = 0; j < x1.size(); ++j) d[j] = std::sqrt(SampsonSquared(F, x1[j], x2[j]));
  return Median(d);
}

std::string Px(double v) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << v << " px";
  return out.str();
}

}  // namespace

DegeneracySummary DetectDegeneracies(const Tracks& tracks, const DegeneracyOptions& options) {
  CheckOptions(__func__, options);
  DegeneracySummary summary;
  const int F = tracks.num_frames();
  std::vector<Vec2> x1, x2;

  // Consecutive frames that are the same view.
  for (FrameIndex f = 0; f + 1 < F; ++f) {
    SharedPoints(tracks, f, f + 1, &x1, &x2);
    if (static_cast<int>(x1.size()) < options.min_shared_tracks) continue;
    std::vector<double> motion(x1.size());
    for (std::size_t k = 0; k < x1.size(); ++k) motion[k] = (x2[k] - x1[k]).norm();
    if (Median(motion) <= options.zero_baseline_px) summary.zero_baseline.emplace_back(f, f + 1);
  }
  if (!summary.zero_baseline.empty()) {
    std::ostringstream m;
    m << "frames ";
    for (std::size_t k = 0; k < summary.zero_baseline.size() && k < 10; ++k) {
      const auto& [f, g] = summary.zero_baseline[k];
      m << (k ? ", " : "") << tracks.frame_info(f).label << " and " << tracks.frame_info(g).label;
    }
    if (summary.zero_baseline.size() > 10) m << " and " << summary.zero_baseline.size() - 10 << " more pairs";
    m << " are the same view (their shared tracks move by at most " << Px(options.zero_baseline_px)
      << " in the median): no baseline between them, so they fix no depth";
    summary.warnings.push_back({"zero_baseline", m.str()});
  }

  // Wide pairs spread over the sequence.
  const int tested = std::min(options.max_pairs, F);
  for (int k = 0; k < tested; ++k) {
    const FrameIndex f =
        tested == 1 ? 0 : static_cast<FrameIndex>(std::lround(k * (F - 1.0) / tested));
    const FrameIndex partner = FarthestLaterPartner(tracks, f, options.min_shared_tracks);
    if (partner < 0) continue;
    SharedPoints(tracks, f, partner, &x1, &x2);
    // The 8-point F, unless the Sampson-refined one fits its own data more
    // than twice as well: on nearly affine views the 8-point F can lie pixels
    // off (a video ring: 7.5 px at 0.5 px noise, the epipole inside the image),
    // which gave false planar_scene and forward_motion verdicts.
    // Elsewhere the refined F is kept out of GRIC: on degenerate pairs it
    // overfits (a family of F explains a homography's points), and the
    // verdicts below were measured with the 8-point F (on Hopkins, refining
    // every pair turned 7 of 11 pure_rotation and all 4 planar_scene verdicts
    // off, camera-rotation groups among them; docs/degeneracies.md).
    Result<Mat3> Fm = EstimateFundamental8Point(x1, x2);
    if (const Result<Mat3> refined = EstimateFundamentalSampson(x1, x2); refined.ok()) {
      if (!Fm.ok() || MedianSampson(*Fm, x1, x2) > 2.0 * MedianSampson(*refined, x1, x2)) {
        Fm = refined;
      }
    }
    Mat3 H;
    if (!Fm.ok() || !EstimateHomography2D(x1, x2, &H)) continue;
    PairDiagnosis d;
    d.first = f;
    d.second = partner;
    d.shared_tracks = static_cast<int>(x1.size());
    std::vector<double> ef(x1.size()), eh(x1.size());
    for (std::size_t j = 0; j < x1.size(); ++j) {
      ef[j] = std::sqrt(SampsonSquared(*Fm, x1[j], x2[j]));
      eh[j] = std::sqrt(TransferSquared(H, x1[j], x2[j]));
    }
    d.fundamental_error_px = Median(ef);
    d.homography_error_px = Median(eh);
    // The noise level each model implies: 0.6745 is the median of |N(0, 1)|
    // (F's Sampson distance has one degree), 1.1774 = √(2 ln 2) that of a 2D
    // gaussian's norm (H's distance, the transfer error / √2, has two). On
    // degenerate data F overfits (a family of F fits a homography's points),
    // so F's level is low there: H's is used when it is plausible, within
    // twice F's.
    const double sigma_f = d.fundamental_error_px / 0.6745;
    const double sigma_h = d.homography_error_px / std::sqrt(2.0) / 1.1774;
    d.sigma_px = std::max(options.min_sigma_px, sigma_h <= 2.0 * sigma_f ? sigma_h : sigma_f);
    const double n = static_cast<double>(x1.size());
    const double ln4 = std::log(4.0), ln4n = std::log(4.0 * n);
    d.gric_fundamental = 3 * n * ln4 + 7 * ln4n;
    d.gric_homography = 2 * n * ln4 + 8 * ln4n;
    const double s2 = d.sigma_px * d.sigma_px;
    for (std::size_t j = 0; j < x1.size(); ++j) {
      d.gric_fundamental += std::min(ef[j] * ef[j] / s2, 2.0);
      d.gric_homography += std::min(eh[j] * eh[j] / (2.0 * s2), 4.0);
    }
    d.homography = d.gric_homography < d.gric_fundamental;
    const Eigen::Vector3cd lambda = H.eigenvalues();
    const double lo = lambda.cwiseAbs().minCoeff(), hi = lambda.cwiseAbs().maxCoeff();
    d.eigen_spread = lo > 0 ? hi / lo - 1.0 : std::numeric_limits<double>::infinity();
    std::vector<Vec2> seen_f, seen_g;
    for (const Observation& o : tracks.frame_observations(f)) seen_f.emplace_back(o.x, o.y);
    for (const Observation& o : tracks.frame_observations(partner)) seen_g.emplace_back(o.x, o.y);
    d.epipole_inside = Inside(EpipoleInFirstView(*Fm), seen_f) ||
                       Inside(EpipoleInSecondView(*Fm), seen_g);
    summary.pairs.push_back(d);
  }
  if (summary.pairs.empty()) return summary;

  const auto& pairs = summary.pairs;
  const bool all_homography =
      std::all_of(pairs.begin(), pairs.end(), [](const PairDiagnosis& d) { return d.homography; });
  auto describe = [&](const PairDiagnosis& d) {
    std::ostringstream m;
    m << "frames " << tracks.frame_info(d.first).label << " and " << tracks.frame_info(d.second).label
      << ": H " << Px(d.homography_error_px) << ", F " << Px(d.fundamental_error_px) << " over "
      << d.shared_tracks << " tracks";
    return m.str();
  };
  if (all_homography) {
    const bool rotation = std::all_of(pairs.begin(), pairs.end(), [&](const PairDiagnosis& d) {
      return d.eigen_spread <= options.rotation_eigen_spread;
    });
    std::ostringstream m;
    m << "a homography explains every tested pair of views as well as a fundamental matrix ("
      << describe(pairs.front()) << (pairs.size() > 1 ? ", and " + std::to_string(pairs.size() - 1) + " more pairs" : "")
      << "): "
      << (rotation ? "the views share one centre of projection (pure rotation)"
                   : "the points lie on a plane")
      << ", so the tracks do not determine a 3D reconstruction; the result fits the pixels but its "
         "points and cameras are arbitrary";
    summary.warnings.push_back({rotation ? "pure_rotation" : "planar_scene", m.str()});
    return summary;
  }
  const long inside = std::count_if(pairs.begin(), pairs.end(),
                                    [](const PairDiagnosis& d) { return d.epipole_inside; });
  if (2 * inside > static_cast<long>(pairs.size())) {
    std::ostringstream m;
    m << "the epipoles lie inside the images in " << inside << " of " << pairs.size()
      << " tested pairs of views (forward motion): points near the focus of expansion have "
         "little parallax and are placed poorly";
    summary.warnings.push_back({"forward_motion", m.str()});
  }
  return summary;
}

}  // namespace psfm
