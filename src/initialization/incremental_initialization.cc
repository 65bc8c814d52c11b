#include "psfm/initialization/incremental_initialization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "growth.h"
#include "initialization_internal.h"
#include "psfm/core/check.h"
#include "psfm/core/format.h"
#include "psfm/core/frame_pairs.h"
#include "psfm/core/stopwatch.h"
#include "psfm/geometry/fundamental.h"
#include "psfm/geometry/homography.h"
#include "psfm/geometry/normalization.h"

namespace psfm {

namespace ii = initialization_internal;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFundamentalSample = 8;
constexpr int kHomographySample = 4;
constexpr int kHomographyIterations = 200;


struct PairEvaluation {
  FrameIndex a = -1, b = -1;
  int shared = 0;
  bool valid = false;  // a fundamental matrix was found
  Mat3 F = Mat3::Zero();  // pixels, x_bᵀ F x_a = 0
  int inliers = 0;
  int parallax = 0;
  double homography_median_px = 0.0;
};

// RANSAC over minimal samples of `sample_size`: fit(indices) gives a model or
// false, residual2(model, j) its squared residual for correspondence j. Then
// least squares on the inliers while the inlier count does not drop. Returns
// the inlier count (0 when no model was found).
template <typename Model, typename Fit, typename Residual2>
int Ransac(int n, int sample_size, double threshold2, const IncrementalInitializationOptions& o,
           ii::Sampler* sampler, Fit fit, Residual2 residual2, Model* best_model,
           std::vector<char>* best_mask) {
  best_mask->assign(n, 0);
  if (n < sample_size) return 0;
  std::vector<int> sample, all;
  std::vector<char> mask(n, 0);
  int best = 0;
  auto count = [&](const Model& model, std::vector<char>* m) {
    int c = 0;
    for (int j = 0; j < n; ++j) {
      const bool in = residual2(model, j) <= threshold2;
      (*m)[j] = in ? 1 : 0;
      c += in ? 1 : 0;
    }
    return c;
  };
  const int cap = std::max(o.ransac_max_iterations, 1);
  int limit = cap;
  Model model;
  for (int it = 0; it < limit; ++it) {
    sampler->Sample(n, sample_size, &sample);
    if (!fit(sample, &model)) continue;
    const int c = count(model, &mask);
    if (c > best) {
      best = c;
      *best_model = model;
      best_mask->swap(mask);
      limit = std::clamp(ii::RansacIterations(static_cast<double>(best) / n, sample_size,
                                              o.ransac_confidence, cap),
                         std::min(o.ransac_min_iterations, cap), cap);
    }
  }
  if (best < sample_size) return best;
  for (int round = 0; round < 3; ++round) {
    all.clear();
    for (int j = 0; j < n; ++j) {
      if ((*best_mask)[j]) all.push_back(j);
    }
    if (!fit(all, &model)) break;
    const int c = count(model, &mask);
    if (c < best) break;
    const bool grew = c > best;
    best = c;
    *best_model = model;
    best_mask->swap(mask);
    if (!grew) break;
  }
  return best;
}

// The correspondences (x1[k], x2[k]) of the picked k, into *s1, *s2.
void GatherCorrespondences(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2,
                           const std::vector<int>& picks, std::vector<Vec2>* s1,
                           std::vector<Vec2>* s2) {
  s1->clear();
  s2->clear();
  for (int k : picks) {
    s1->push_back(x1[k]);
    s2->push_back(x2[k]);
  }
}

PairEvaluation EvaluatePair(const Tracks& tracks, FrameIndex a, FrameIndex b, int shared,
                            const IncrementalInitializationOptions& options) {
  PairEvaluation e;
  e.a = a;
  e.b = b;
  e.shared = shared;
  std::vector<Vec2> x1, x2;
  {
    const Span<Observation> oa = tracks.frame_observations(a), ob = tracks.frame_observations(b);
    std::size_t i = 0, j = 0;
    while (i < oa.size() && j < ob.size()) {
      if (oa[i].track < ob[j].track) {
        ++i;
      } else if (ob[j].track < oa[i].track) {
        ++j;
      } else {
        x1.emplace_back(oa[i].x, oa[i].y);
        x2.emplace_back(ob[j].x, ob[j].y);
        ++i;
        ++j;
      }
    }
  }
  const int n = static_cast<int>(x1.size());
  ii::Sampler sampler(ii::MixSeed(options.seed, static_cast<std::uint64_t>(a),
                                  static_cast<std::uint64_t>(b)));
  std::vector<Vec2> s1, s2;
  auto fit_f = [&](const std::vector<int>& idx, Mat3* F) {
    GatherCorrespondences(x1, x2, idx, &s1, &s2);
    const Result<Mat3> r = EstimateFundamental8Point(s1, s2);
    if (!r.ok()) return false;
    *F = *r;
    return true;
  };
  auto sampson = [&](const Mat3& F, int j) { return SampsonSquared(F, x1[j], x2[j]); };
  std::vector<char> f_mask;
  const double tf = options.epipolar_threshold_px;
  e.inliers = Ransac<Mat3>(n, kFundamentalSample, tf * tf, options, &sampler, fit_f, sampson,
                           &e.F, &f_mask);
  if (e.inliers < kFundamentalSample) {
    e.inliers = 0;
    return e;
  }
  e.valid = true;

  // The best homography of the F inliers.
  std::vector<Vec2> y1, y2;
  for (int j = 0; j < n; ++j) {
    if (!f_mask[j]) continue;
    y1.push_back(x1[j]);
    y2.push_back(x2[j]);
  }
  const int m = static_cast<int>(y1.size());
  auto fit_h = [&](const std::vector<int>& idx, Mat3* H) {
    GatherCorrespondences(y1, y2, idx, &s1, &s2);
    return EstimateHomography2D(s1, s2, H);
  };
  auto transfer = [&](const Mat3& H, int j) { return TransferSquared(H, y1[j], y2[j]); };
  Mat3 H = Mat3::Identity();
  std::vector<char> h_mask;
  const double th = options.homography_threshold_px;
  // The score needs the dominant homography only roughly: when homographies
  // explain little (the pairs worth having) the adaptive count would run to
  // the cap, so the homography search gets at most kHomographyIterations.
  IncrementalInitializationOptions h_options = options;
  h_options.ransac_max_iterations = std::min(options.ransac_max_iterations, kHomographyIterations);
  const int explained = Ransac<Mat3>(m, kHomographySample, th * th, h_options, &sampler, fit_h,
                                     transfer, &H, &h_mask);
  if (explained < kHomographySample) {
    // No homography at all (every sample degenerate): nothing is explained.
    e.parallax = m;
    e.homography_median_px = std::numeric_limits<double>::infinity();
    return e;
  }
  e.parallax = m - explained;
  std::vector<double> residuals(m);
  for (int j = 0; j < m; ++j) residuals[j] = std::sqrt(TransferSquared(H, y1[j], y2[j]));
  std::nth_element(residuals.begin(), residuals.begin() + m / 2, residuals.end());
  e.homography_median_px = residuals[m / 2];
  return e;
}

// The better of two candidates: more parallax tracks, then more inliers, then
// the lower pair.
bool BetterByParallax(const PairEvaluation& x, const PairEvaluation& y) {
  if (x.parallax != y.parallax) return x.parallax > y.parallax;
  if (x.inliers != y.inliers) return x.inliers > y.inliers;
  if (x.a != y.a) return x.a < y.a;
  return x.b < y.b;
}

bool BetterByMedian(const PairEvaluation& x, const PairEvaluation& y) {
  if (x.homography_median_px != y.homography_median_px) {
    return x.homography_median_px > y.homography_median_px;
  }
  return BetterByParallax(x, y);
}

std::string Number(double v) { return SignificantDigits(v, 4); }

}  // namespace

bool IncrementalInitializationOptions::Check(std::string* why) const {
  const auto fail = OptionsRefusal(why, "IncrementalInitializationOptions::");
  if (min_pair_tracks < 8) return fail("min_pair_tracks must be >= 8 (the 8-point algorithm)");
  if (max_pair_candidates < 1) return fail("max_pair_candidates must be >= 1");
  if (spread_pair_candidates < 0) return fail("spread_pair_candidates must be >= 0");
  if (!(epipolar_threshold_px > 0.0) || !std::isfinite(epipolar_threshold_px)) {
    return fail("epipolar_threshold_px must be > 0 and finite");
  }
  if (!(homography_threshold_px > 0.0) || !std::isfinite(homography_threshold_px)) {
    return fail("homography_threshold_px must be > 0 and finite");
  }
  if (min_parallax_tracks < 0) return fail("min_parallax_tracks must be >= 0");
  if (ransac_max_iterations < 1) return fail("ransac_max_iterations must be >= 1");
  if (ransac_min_iterations < 0) return fail("ransac_min_iterations must be >= 0");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    return fail("ransac_confidence must be in (0, 1)");
  }
  if (!growth.Check(why, "IncrementalInitializationOptions::growth.")) return false;
  if (final_sweeps < 0) return fail("final_sweeps must be >= 0");
  return true;
}

std::string IncrementalInitializationSummary::BriefReport() const {
  std::ostringstream out;
  out << "incremental initialization: " << ToString(termination);
  if (first_frame >= 0) {
    out << ", initial pair " << first_frame << "-" << second_frame << " (" << pair_shared_tracks
        << " shared, " << pair_inliers << " F inliers, " << pair_parallax_tracks << " with parallax)";
  }
  out << ", " << registered_frames << " frames registered";
  if (!unregistered_frames.empty()) out << ", " << unregistered_frames.size() << " not";
  out << ", " << triangulated_tracks << " tracks triangulated";
  if (failed_tracks) out << ", " << failed_tracks << " failed";
  out << ResultTail();
  return out.str();
}

IncrementalInitializationSummary RunIncrementalInitialization(
    const IncrementalInitializationOptions& options, const Tracks& tracks, Cameras* cameras,
    Points4* points) {
  const SteadyTime start = StartStage(__func__, options, cameras, points);
  auto elapsed = [&]() { return SecondsSince(start); };
  IncrementalInitializationSummary summary;
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  const std::string method = "incremental initialization";
  if (!ii::StartInitialization(tracks, options.min_pair_tracks, method, start, cameras, points,
                               &summary.unregistered_frames, &summary)) {
    return summary;
  }

  // --- the initial pair
  struct Candidate {
    FrameIndex a, b;
    int shared;
  };
  std::vector<Candidate> candidates;
  Candidate most{-1, -1, 0};
  const auto shared = ii::SharedTrackCounts(tracks);
  for (FrameIndex a = 0; a < F; ++a) {
    for (const auto& [b, count] : shared[a]) {
      if (b <= a) continue;
      if (count > most.shared) most = {a, b, count};
      if (count >= options.min_pair_tracks) candidates.push_back({a, b, count});
    }
  }
  if (candidates.empty()) {
    std::ostringstream m;
    m << method << ": no two frames share " << options.min_pair_tracks
      << " tracks (IncrementalInitializationOptions::min_pair_tracks)";
    if (most.a >= 0) {
      m << "; the most, " << most.shared << ", are shared by frames " << most.a << " and "
        << most.b;
    }
    summary.message = m.str();
    summary.time_s = elapsed();
    return summary;
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) { return x.shared > y.shared; });
  if (static_cast<int>(candidates.size()) > options.max_pair_candidates) {
    candidates.resize(options.max_pair_candidates);
  }
  // The pairs sharing the most tracks are, on a video, neighbours with little
  // parallax: each of spread_pair_candidates frames spread over the sequence
  // also brings its widest partner (core/frame_pairs.h).
  {
    const int spread = std::min(options.spread_pair_candidates, F);
    for (int k = 0; k < spread; ++k) {
      const FrameIndex f =
          spread == 1 ? 0 : static_cast<FrameIndex>(std::lround(k * (F - 1.0) / (spread - 1.0)));
      const FrameIndex g = WidestPartner(tracks, f, options.min_pair_tracks);
      if (g < 0) continue;
      const FrameIndex a = std::min(f, g), b = std::max(f, g);
      const bool known = std::any_of(candidates.begin(), candidates.end(),
                                     [&](const Candidate& c) { return c.a == a && c.b == b; });
      if (known) continue;
      const auto it = std::lower_bound(
          shared[a].begin(), shared[a].end(), b,
          [](const std::pair<FrameIndex, int>& e, FrameIndex frame) { return e.first < frame; });
      if (it != shared[a].end() && it->first == b) candidates.push_back({a, b, it->second});
    }
  }
  std::vector<PairEvaluation> evaluations;
  for (const Candidate& c : candidates) {
    evaluations.push_back(EvaluatePair(tracks, c.a, c.b, c.shared, options));
  }
  summary.pairs_evaluated = static_cast<int>(evaluations.size());
  const PairEvaluation* best = nullptr;
  for (const PairEvaluation& e : evaluations) {
    if (e.valid && (!best || BetterByParallax(e, *best))) best = &e;
  }
  if (!best) {
    summary.message = method + ": none of the " + std::to_string(evaluations.size()) +
                      " frame pairs sharing the most tracks gives a fundamental matrix (zero "
                      "baselines, a planar scene, or mostly outliers at epipolar_threshold_px " +
                      Number(options.epipolar_threshold_px) + ")";
    summary.time_s = elapsed();
    return summary;
  }
  if (best->parallax < options.min_parallax_tracks) {
    for (const PairEvaluation& e : evaluations) {
      if (e.valid && BetterByMedian(e, *best)) best = &e;
    }
    summary.warnings.push_back(
        {"low_parallax",
         "no candidate pair has " + std::to_string(options.min_parallax_tracks) +
             " correspondences a homography does not explain within " +
             Number(options.homography_threshold_px) + " px; frames " + std::to_string(best->a) +
             " and " + std::to_string(best->b) +
             " (the largest median homography residual, " + Number(best->homography_median_px) +
             " px) start the reconstruction, which may be poorly conditioned"});
  }
  summary.first_frame = best->a;
  summary.second_frame = best->b;
  summary.pair_shared_tracks = best->shared;
  summary.pair_inliers = best->inliers;
  summary.pair_parallax_tracks = best->parallax;
  summary.pair_homography_median_px = best->homography_median_px;

  // --- canonic cameras in normalized coordinates
  const HartleyNormalization normalization = HartleyNormalization::Compute(tracks);
  const Tracks normalized = normalization.Apply(tracks);
  const Mat3 Ta_inverse = normalization.inverse_transform(best->a);
  const Mat3 Tb_inverse = normalization.inverse_transform(best->b);
  Mat3 Fn = Tb_inverse.transpose() * best->F * Ta_inverse;
  Fn /= Fn.norm();
  const Vec3 e2 = EpipoleInSecondView(Fn);
  Cameras normalized_cameras(F, Mat34::Constant(kNaN));
  normalized_cameras[best->a] << Mat3::Identity(), Vec3::Zero();
  normalized_cameras[best->b] << CrossProductMatrix(e2) * Fn, e2;
  Points4 P = Points4::Constant(4, N, kNaN);

  // --- growth
  ii::GrowthRun growth;
  growth.options = options.growth;
  growth.ransac_max_iterations = options.ransac_max_iterations;
  growth.ransac_min_iterations = options.ransac_min_iterations;
  growth.ransac_confidence = options.ransac_confidence;
  growth.seed = ii::MixSeed(options.seed, 0x67726f77ULL);
  growth.refine = options.refine;
  const ii::GrowthReport grown = ii::Grow(normalized, normalization, growth, &normalized_cameras, &P);
  summary.registration_order = {best->a, best->b};
  summary.registration_order.insert(summary.registration_order.end(), grown.added_frames.begin(),
                                    grown.added_frames.end());
  summary.rejected_triangulations = grown.rejected_triangulations;

  std::vector<char> registered = ii::RegisteredFrames(normalized_cameras);
  summary.unregistered_frames.clear();
  for (FrameIndex f = 0; f < F; ++f) {
    if (!registered[f]) summary.unregistered_frames.push_back(f);
  }
  summary.registered_frames = F - static_cast<int>(summary.unregistered_frames.size());

  std::vector<TrackIndex> failed;
  summary.sweeps = grown.sweeps;
  if (summary.unregistered_frames.empty() && options.final_sweeps > 0) {
    ii::FinalPassReport final_pass;
    for (int k = 0; k < options.final_sweeps; ++k) {
      final_pass =
          ii::ResectAndTriangulateAll(normalized, normalization, growth, &normalized_cameras, &P);
    }
    failed = final_pass.failed_tracks;
    summary.resection_outliers = final_pass.resection_outliers;
    if (!final_pass.kept_cameras.empty()) {
      summary.warnings.push_back(
          {"resection_failed",
           "the final re-resection failed for " + ii::DescribeFrames(tracks, final_pass.kept_cameras) +
               "; the camera from the growth was kept"});
    }
  } else {
    // Place what the growth's checks refused, without checks.
    Points4 all;
    ii::TriangulateAll(normalized, normalized_cameras, &all, nullptr);
    for (TrackIndex t = 0; t < N; ++t) {
      if (!P.col(t).allFinite()) P.col(t) = all.col(t);
      if (!P.col(t).allFinite()) failed.push_back(t);
    }
  }
  summary.failed_tracks = static_cast<int>(failed.size());
  summary.failed_track_indices = failed;
  summary.triangulated_tracks = N - summary.failed_tracks;

  cameras->resize(F);
  for (FrameIndex f = 0; f < F; ++f) {
    (*cameras)[f] = registered[f] ? normalization.DenormalizeCamera(f, normalized_cameras[f])
                                  : Mat34::Constant(kNaN);
  }
  *points = std::move(P);

  if (!summary.unregistered_frames.empty()) {
    summary.message = method + ": " + std::to_string(summary.unregistered_frames.size()) +
                      " of " + std::to_string(F) + " frames could not be reached from the " +
                      "initial pair " + std::to_string(best->a) + "-" + std::to_string(best->b) +
                      ": " +
                      ii::DescribeUnreachedFrames(tracks, *points, summary.unregistered_frames,
                                                  options.growth.min_resection_points);
    summary.time_s = elapsed();
    return summary;
  }
  if (!ii::FinishInitialization(tracks, failed, method, start, *cameras, *points, &summary)) {
    return summary;
  }
  if (summary.resection_outliers > 0) {
    summary.warnings.push_back(
        {"outliers", std::to_string(summary.resection_outliers) +
                         " observations were left out of the final robust resections (more than " +
                         Number(options.growth.resection_threshold_px) + " px off)"});
  }
  return summary;
}

}  // namespace psfm
