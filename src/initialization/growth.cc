#include "growth.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/resection.h"
#include "psfm/geometry/transfer_error.h"
#include "psfm/geometry/triangulation.h"
#include "psfm/linalg/svd.h"

namespace psfm::initialization_internal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Shared by the point and camera refinements: Levenberg–Marquardt on the
// parameters v (the point, or the camera's rows stacked) with a scale gauge
// (J v = 0): Marquardt damping keeps the normal equations regular, v is
// renormalized after every step, and only steps that lower the cost are kept.
template <int D, typename Accumulate, typename Cost>
void LevenbergMarquardt(Eigen::Matrix<double, D, 1>* v, Accumulate accumulate, Cost cost,
                        int max_iterations) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using Mat = Eigen::Matrix<double, D, D>;
  double c = cost(*v);
  if (!std::isfinite(c)) return;
  double lambda = 1e-4;
  for (int it = 0; it < max_iterations && c > 0.0; ++it) {
    Mat JtJ = Mat::Zero();
    Vec Jtr = Vec::Zero();
    accumulate(*v, &JtJ, &Jtr);
    const double floor = 1e-12 * std::max(JtJ.diagonal().maxCoeff(), 1e-300);
    bool accepted = false;
    for (int attempt = 0; attempt < 8 && !accepted; ++attempt) {
      Mat A = JtJ;
      A.diagonal() += lambda * (JtJ.diagonal().array() + floor).matrix();
      const Vec step = A.ldlt().solve(-Jtr);
      const Vec candidate = (*v + step).normalized();
      const double candidate_cost = candidate.allFinite() ? cost(candidate) : c;
      if (candidate_cost < c) {
        const double decrease = (c - candidate_cost) / c;
        *v = candidate;
        c = candidate_cost;
        lambda = std::max(lambda / 10.0, 1e-12);
        accepted = true;
        if (decrease < 1e-10) return;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) return;
  }
}

constexpr int kRefinementIterations = 10;

}  // namespace

double PointCost(const std::vector<const Mat34*>& cameras, const std::vector<Vec2>& image_points,
                 const std::vector<double>& weights, const Vec4& X) {
  double c = 0.0;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const Vec3 y = *cameras[i] * X;
    if (y(2) == 0.0) return std::numeric_limits<double>::infinity();
    c += (weights[i] * (y.head<2>() / y(2) - image_points[i])).squaredNorm();
  }
  return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
}

void RefinePoint(const std::vector<const Mat34*>& cameras, const std::vector<Vec2>& image_points,
                 const std::vector<double>& weights, Vec4* X) {
  const std::size_t n = cameras.size();
  auto cost = [&](const Vec4& P) {
    double c = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 y = *cameras[i] * P;
      if (y(2) == 0.0) return std::numeric_limits<double>::infinity();
      c += (weights[i] * (y.head<2>() / y(2) - image_points[i])).squaredNorm();
    }
    return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
  };
  auto accumulate = [&](const Vec4& P, Mat4* JtJ, Vec4* Jtr) {
    for (std::size_t i = 0; i < n; ++i) {
      const Mat34& M = *cameras[i];
      const Vec3 y = M * P;
      const Vec2 p = y.head<2>() / y(2);
      const Vec2 r = weights[i] * (p - image_points[i]);
      Eigen::Matrix<double, 2, 4> J;
      J.row(0) = (M.row(0) - p(0) * M.row(2)) * (weights[i] / y(2));
      J.row(1) = (M.row(1) - p(1) * M.row(2)) * (weights[i] / y(2));
      JtJ->noalias() += J.transpose() * J;
      Jtr->noalias() += J.transpose() * r;
    }
  };
  Vec4 P = X->normalized();
  const double sign = P.dot(*X) >= 0.0 ? 1.0 : -1.0;
  LevenbergMarquardt<4>(&P, accumulate, cost, kRefinementIterations);
  *X = sign * P;
}

void RefineCamera(const std::vector<Vec4>& points, const std::vector<Vec2>& image_points,
                  double weight, Mat34* M) {
  const std::size_t n = points.size();
  auto unpack = [](const Vec12& m) {
    Mat34 A;
    A << m.segment<4>(0).transpose(), m.segment<4>(4).transpose(), m.segment<4>(8).transpose();
    return A;
  };
  auto cost = [&](const Vec12& m) {
    const Mat34 A = unpack(m);
    double c = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 y = A * points[j];
      if (y(2) == 0.0) return std::numeric_limits<double>::infinity();
      c += (weight * (y.head<2>() / y(2) - image_points[j])).squaredNorm();
    }
    return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
  };
  auto accumulate = [&](const Vec12& m, Mat12* JtJ, Vec12* Jtr) {
    const Mat34 A = unpack(m);
    for (std::size_t j = 0; j < n; ++j) {
      const Vec4& P = points[j];
      const Vec3 y = A * P;
      const Vec2 p = y.head<2>() / y(2);
      const Vec2 r = weight * (p - image_points[j]);
      Eigen::Matrix<double, 2, 12> J = Eigen::Matrix<double, 2, 12>::Zero();
      const Eigen::RowVector4d Pt = P.transpose() * (weight / y(2));
      J.block<1, 4>(0, 0) = Pt;
      J.block<1, 4>(0, 8) = -p(0) * Pt;
      J.block<1, 4>(1, 4) = Pt;
      J.block<1, 4>(1, 8) = -p(1) * Pt;
      JtJ->noalias() += J.transpose() * J;
      Jtr->noalias() += J.transpose() * r;
    }
  };
  Vec12 m;
  m << M->row(0).transpose(), M->row(1).transpose(), M->row(2).transpose();
  const double norm = m.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return;
  m /= norm;
  LevenbergMarquardt<12>(&m, accumulate, cost, kRefinementIterations);
  *M = unpack(m);
}

Result<Mat34> ResectFrame(const Tracks& normalized, FrameIndex f, const Points4& points,
                          double pixel_scale, const GrowthRun& run, Sampler* sampler,
                          int* inliers, const Mat34* current) {
  std::vector<Vec2> x;
  std::vector<Vec4> P;
  for (const Observation& o : normalized.frame_observations(f)) {
    const Vec4 X = points.col(o.track);
    if (!X.allFinite()) continue;
    x.emplace_back(o.x, o.y);
    P.push_back(X);
  }
  const int n = static_cast<int>(x.size());
  if (inliers) *inliers = 0;
  const int min_points = std::max(run.options.min_resection_points, kMinResectionPoints);
  if (n < min_points) {
    return Status::Failed("frame " + std::to_string(f) + " sees " + std::to_string(n) +
                          " reconstructed points, fewer than " + std::to_string(min_points));
  }
  // Sign: most depths positive, as ResectLinear does.
  auto finish = [&](Mat34 M) {
    M = NormalizedCamera(M);
    int positive = 0;
    for (const Vec4& X : P) positive += ProjectiveDepth(M, X) > 0.0 ? 1 : -1;
    if (positive < 0) M = -M;
    return M;
  };
  auto polish = [&](const std::vector<char>* mask, Mat34* M) {
    if (!run.options.geometric_refinement) return;
    std::vector<Vec2> xi;
    std::vector<Vec4> Pi;
    for (int j = 0; j < n; ++j) {
      if (mask && !(*mask)[j]) continue;
      xi.push_back(x[j]);
      Pi.push_back(P[j]);
    }
    RefineCamera(Pi, xi, 1.0 / pixel_scale, M);
  };
  if (!run.options.robust_resection || n == kMinResectionPoints) {
    Result<Mat34> M = ResectLinear(x, P);
    if (!M.ok()) return M;
    Mat34 A = *M;
    polish(nullptr, &A);
    if (run.options.geometric_refinement && current && current->allFinite()) {
      Mat34 B = *current;
      polish(nullptr, &B);
      if (SumSquaredTransferError<2>(B, P, x) < SumSquaredTransferError<2>(A, P, x)) A = B;
    }
    if (inliers) *inliers = n;
    return finish(A);
  }
  const double threshold = run.options.resection_threshold_px * pixel_scale;
  const double threshold2 = threshold * threshold;
  auto count_inliers = [&](const Mat34& M, std::vector<char>* mask) {
    int count = 0;
    for (int j = 0; j < n; ++j) {
      const Vec2 r = Project(M, P[j]) - x[j];
      const bool in = r.allFinite() && r.squaredNorm() <= threshold2;
      if (mask) (*mask)[j] = in ? 1 : 0;
      count += in ? 1 : 0;
    }
    return count;
  };
  std::vector<char> best_mask(n, 0), mask(n, 0);
  int best = 0;
  if (current && current->allFinite()) {
    best = count_inliers(*current, &best_mask);
    if (2 * best < n || best < min_points) best = 0;
  }
  if (best == 0) {
    std::vector<int> sample;
    std::vector<Vec2> xs(kMinResectionPoints);
    std::vector<Vec4> Ps(kMinResectionPoints);
    const int cap = std::max(run.ransac_max_iterations, 1);
    int limit = cap;
    for (int it = 0; it < limit; ++it) {
      sampler->Sample(n, kMinResectionPoints, &sample);
      for (int k = 0; k < kMinResectionPoints; ++k) {
        xs[k] = x[sample[k]];
        Ps[k] = P[sample[k]];
      }
      const Result<Mat34> M = ResectLinear(xs, Ps);
      if (!M.ok()) continue;
      const int count = count_inliers(*M, &mask);
      if (count > best) {
        best = count;
        best_mask.swap(mask);
        limit = std::clamp(RansacIterations(static_cast<double>(best) / n, kMinResectionPoints,
                                            run.ransac_confidence, cap),
                           std::min(run.ransac_min_iterations, cap), cap);
      }
    }
  }
  if (best < kMinResectionPoints) {
    // No sample explains six points: the data are mostly outliers at this
    // threshold; least squares on everything is all that is left.
    Result<Mat34> M = ResectLinear(x, P);
    if (!M.ok()) return M;
    Mat34 A = *M;
    polish(nullptr, &A);
    if (inliers) *inliers = n;
    return finish(A);
  }
  // Least squares (and polish) on the inliers, twice: the set can grow once
  // the camera is better than the minimal sample's.
  Mat34 M_best = Mat34::Zero();
  bool have = false;
  for (int round = 0; round < 2; ++round) {
    std::vector<Vec2> xi;
    std::vector<Vec4> Pi;
    for (int j = 0; j < n; ++j) {
      if (!best_mask[j]) continue;
      xi.push_back(x[j]);
      Pi.push_back(P[j]);
    }
    const Result<Mat34> M = ResectLinear(xi, Pi);
    if (!M.ok()) break;
    Mat34 A = *M;
    polish(&best_mask, &A);
    if (run.options.geometric_refinement && current && current->allFinite() && round == 0) {
      Mat34 B = *current;
      polish(&best_mask, &B);
      if (SumSquaredTransferError<2>(B, Pi, xi) < SumSquaredTransferError<2>(A, Pi, xi)) A = B;
    }
    const int count = count_inliers(A, &mask);
    if (have && count < best) break;
    M_best = A;
    have = true;
    best = count;
    best_mask.swap(mask);
    if (count < kMinResectionPoints) break;
  }
  if (!have) return ResectLinear(x, P);
  if (inliers) *inliers = best;
  return finish(M_best);
}

bool TriangulateTrack(const Tracks& normalized, TrackIndex t, const Cameras& cameras,
                      const std::vector<char>& registered, const std::vector<double>& scales,
                      const GrowthRun& run, bool drop_outliers, Vec4* X,
                      double* conditioning, double* max_error_px, const Vec4* previous) {
  std::vector<const Mat34*> views;
  std::vector<Vec2> image_points;
  std::vector<double> weights;
  for (std::int32_t k : normalized.track_observations(t)) {
    const Observation& o = normalized.observation(k);
    if (!registered[o.frame]) continue;
    views.push_back(&cameras[o.frame]);
    image_points.emplace_back(o.x, o.y);
    weights.push_back(1.0 / scales[o.frame]);
  }
  while (true) {
    Vec4 P;
    double c = 0.0;
    if (!TriangulateLinear(views, image_points, &P, &c)) return false;
    if (run.options.geometric_refinement) {
      RefinePoint(views, image_points, weights, &P);
      if (previous && previous->allFinite()) {
        // The linear solution can start in another basin than the current
        // point (with inconsistent cameras the algebraic minimizer may sit
        // near a principal plane): keep the better of the two.
        Vec4 Q = *previous;
        RefinePoint(views, image_points, weights, &Q);
        if (PointCost(views, image_points, weights, Q) < PointCost(views, image_points, weights, P)) {
          P = Q;
        }
      }
    }
    double worst = 0.0;
    std::size_t worst_view = 0;
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Vec2 r = Project(*views[i], P) - image_points[i];
      const double e = r.allFinite() ? r.norm() * weights[i] : std::numeric_limits<double>::infinity();
      if (!(e <= worst)) {
        worst = e;
        worst_view = i;
      }
    }
    if (drop_outliers && views.size() > 2 && worst > run.options.outlier_threshold_px) {
      views.erase(views.begin() + static_cast<std::ptrdiff_t>(worst_view));
      image_points.erase(image_points.begin() + static_cast<std::ptrdiff_t>(worst_view));
      weights.erase(weights.begin() + static_cast<std::ptrdiff_t>(worst_view));
      continue;
    }
    *X = P;
    if (conditioning) *conditioning = c;
    if (max_error_px) *max_error_px = worst;
    return true;
  }
}

GrowthReport Grow(const Tracks& normalized, const HartleyNormalization& normalization,
                  const GrowthRun& run, Cameras* cameras, Points4* points) {
  const int F = normalized.num_frames(), N = normalized.num_tracks();
  PSFM_CHECK(static_cast<int>(cameras->size()) == F && points->cols() == N);
  GrowthReport report;
  const std::vector<double> scales = PixelScales(normalization);
  std::vector<char> registered = RegisteredFrames(*cameras);
  std::vector<char> placed(N, 0);
  for (TrackIndex t = 0; t < N; ++t) placed[t] = points->col(t).allFinite() ? 1 : 0;
  Sampler sampler(run.seed);

  auto try_triangulate = [&](TrackIndex t) {
    Vec4 X;
    double conditioning = 0.0, error = 0.0;
    const Vec4 previous = points->col(t);
    if (!TriangulateTrack(normalized, t, *cameras, registered, scales, run, false, &X,
                          &conditioning, &error, &previous)) {
      return false;
    }
    if (conditioning < run.options.min_triangulation_conditioning ||
        !(error <= run.options.max_triangulation_error_px)) {
      ++report.rejected_triangulations;
      return false;
    }
    points->col(t) = X;
    if (!placed[t]) ++report.triangulated_tracks;
    placed[t] = 1;
    return true;
  };

  for (TrackIndex t = 0; t < N; ++t) {
    if (!placed[t]) try_triangulate(t);
  }
  std::vector<int> counts(F, 0);
  auto recount = [&]() {
    std::fill(counts.begin(), counts.end(), 0);
    for (const Observation& o : normalized.observations()) counts[o.frame] += placed[o.track];
  };
  recount();
  auto run_refine = [&]() {
    Cameras pixels(F);
    for (FrameIndex f = 0; f < F; ++f) {
      pixels[f] = registered[f] ? normalization.DenormalizeCamera(f, (*cameras)[f])
                                : Mat34::Constant(kNaN);
    }
    run.refine(&pixels, points, registered);
    PSFM_CHECK_MSG(static_cast<int>(pixels.size()) == F && points->cols() == N,
                   "the refine callback must keep one camera per frame and one point per track");
    for (FrameIndex f = 0; f < F; ++f) {
      (*cameras)[f] =
          registered[f] ? normalization.NormalizeCamera(f, pixels[f]) : Mat34::Constant(kNaN);
    }
    registered = RegisteredFrames(*cameras);
    for (TrackIndex t = 0; t < N; ++t) placed[t] = points->col(t).allFinite() ? 1 : 0;
    recount();
  };
  if (run.refine) run_refine();
  std::vector<int> attempted(F, -1);
  const int min_points = std::max(run.options.min_resection_points, kMinResectionPoints);
  int since_sweep = 0;
  while (true) {
    FrameIndex next = -1;
    for (FrameIndex f = 0; f < F; ++f) {
      if (registered[f] || counts[f] < min_points || counts[f] <= attempted[f]) continue;
      if (next < 0 || counts[f] > counts[next]) next = f;
    }
    if (next < 0) break;
    attempted[next] = counts[next];
    const Result<Mat34> M =
        ResectFrame(normalized, next, *points, scales[next], run, &sampler, nullptr);
    if (!M.ok()) {
      ++report.failed_resections;
      continue;
    }
    (*cameras)[next] = *M;
    registered[next] = 1;
    report.added_frames.push_back(next);
    for (const Observation& o : normalized.frame_observations(next)) {
      if (placed[o.track]) {
        if (run.options.retriangulate_seen) try_triangulate(o.track);
        continue;
      }
      if (!try_triangulate(o.track)) continue;
      for (std::int32_t k : normalized.track_observations(o.track)) {
        ++counts[normalized.observation(k).frame];
      }
    }
    if (run.options.sweep_interval > 0 && ++since_sweep >= run.options.sweep_interval) {
      since_sweep = 0;
      ++report.sweeps;
      ResectAndTriangulateAll(normalized, normalization, run, cameras, points, true);
    }
    if (run.refine) run_refine();
  }
  return report;
}

void TriangulateAll(const Tracks& normalized, const Cameras& cameras, Points4* points,
                    std::vector<TrackIndex>* failed) {
  const std::vector<char> registered = RegisteredFrames(cameras);
  const TrackIndex N = normalized.num_tracks();
  points->resize(4, N);
  if (failed) failed->clear();
  std::vector<const Mat34*> views;
  std::vector<Vec2> image_points;
  for (TrackIndex t = 0; t < N; ++t) {
    views.clear();
    image_points.clear();
    for (std::int32_t k : normalized.track_observations(t)) {
      const Observation& o = normalized.observation(k);
      if (!registered[o.frame]) continue;
      views.push_back(&cameras[o.frame]);
      image_points.emplace_back(o.x, o.y);
    }
    Vec4 X;
    if (TriangulateLinear(views, image_points, &X, nullptr)) {
      points->col(t) = X;
    } else {
      points->col(t).setConstant(kNaN);
      if (failed) failed->push_back(t);
    }
  }
}

FinalPassReport ResectAndTriangulateAll(const Tracks& normalized,
                                        const HartleyNormalization& normalization,
                                        const GrowthRun& run, Cameras* cameras,
                                        Points4* points, bool keep_failed) {
  FinalPassReport report;
  const std::vector<double> scales = PixelScales(normalization);
  const std::vector<char> registered = RegisteredFrames(*cameras);
  Sampler sampler(MixSeed(run.seed, 0x66696e616cULL));
  Cameras updated = *cameras;
  for (FrameIndex f = 0; f < normalized.num_frames(); ++f) {
    if (!registered[f]) continue;
    int inliers = 0, seen = 0;
    for (const Observation& o : normalized.frame_observations(f)) {
      seen += points->col(o.track).allFinite() ? 1 : 0;
    }
    const Result<Mat34> M = ResectFrame(normalized, f, *points, scales[f], run, &sampler,
                                        &inliers, &(*cameras)[f]);
    if (M.ok()) {
      updated[f] = *M;
      report.resection_outliers += seen - inliers;
    } else {
      report.kept_cameras.push_back(f);
    }
  }
  *cameras = std::move(updated);
  for (TrackIndex t = 0; t < normalized.num_tracks(); ++t) {
    Vec4 X;
    const Vec4 previous = points->col(t);
    if (TriangulateTrack(normalized, t, *cameras, registered, scales, run, true, &X, nullptr,
                         nullptr, &previous)) {
      points->col(t) = X;
    } else if (!keep_failed || !points->col(t).allFinite()) {
      points->col(t).setConstant(kNaN);
      report.failed_tracks.push_back(t);
    }
  }
  return report;
}

}  // namespace psfm::initialization_internal
