#include "initialization_internal.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <Eigen/Dense>

#include "psfm/core/check.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/resection.h"
#include "psfm/linalg/svd.h"

namespace psfm::initialization_internal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegenerateTolerance = 1e-9;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Union–find over frames.
FrameIndex Root(std::vector<FrameIndex>* parent, FrameIndex f) {
  while ((*parent)[f] != f) {
    (*parent)[f] = (*parent)[(*parent)[f]];
    f = (*parent)[f];
  }
  return f;
}

}  // namespace

int Sampler::Below(int n) {
  // 53 random bits to [0, 1), times n: no modulo bias worth the name, and the
  // same on every standard library.
  const double u = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
  return std::min(n - 1, static_cast<int>(u * n));
}

void Sampler::Sample(int n, int k, std::vector<int>* out) {
  PSFM_CHECK(k >= 0 && k <= n);
  out->clear();
  while (static_cast<int>(out->size()) < k) {
    const int v = Below(n);
    if (std::find(out->begin(), out->end(), v) == out->end()) out->push_back(v);
  }
}

std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ a) ^ (b * 0x632be59bd9b4e019ULL));
}

int RansacIterations(double inlier_fraction, int sample_size, double confidence, int cap) {
  if (!(inlier_fraction > 0.0)) return cap;
  const double all_inliers = std::pow(std::min(inlier_fraction, 1.0), sample_size);
  if (all_inliers >= 1.0) return 0;
  const double n = std::log(1.0 - confidence) / std::log(1.0 - all_inliers);
  if (!std::isfinite(n) || n > cap) return cap;
  return std::max(0, static_cast<int>(std::ceil(n)));
}

std::vector<std::vector<std::pair<FrameIndex, int>>> SharedTrackCounts(const Tracks& tracks) {
  const int F = tracks.num_frames();
  std::vector<std::vector<std::pair<FrameIndex, int>>> shared(F);
  std::vector<int> count(F, 0);
  std::vector<FrameIndex> touched;
  for (FrameIndex f = 0; f < F; ++f) {
    touched.clear();
    for (const Observation& o : tracks.frame_observations(f)) {
      for (std::int32_t k : tracks.track_observations(o.track)) {
        const FrameIndex g = tracks.observation(k).frame;
        if (g == f) continue;
        if (count[g]++ == 0) touched.push_back(g);
      }
    }
    std::sort(touched.begin(), touched.end());
    shared[f].reserve(touched.size());
    for (FrameIndex g : touched) {
      shared[f].emplace_back(g, count[g]);
      count[g] = 0;
    }
  }
  return shared;
}

std::string ListIndices(const std::vector<std::int32_t>& indices, int max_listed) {
  std::ostringstream out;
  const int n = static_cast<int>(indices.size());
  for (int i = 0; i < n && i < max_listed; ++i) out << (i ? ", " : "") << indices[i];
  if (n > max_listed) out << ", … (" << n - max_listed << " more)";
  return out.str();
}

std::string DescribeFrames(const Tracks& tracks, const std::vector<FrameIndex>& frames,
                           int max_listed) {
  std::ostringstream out;
  const int n = static_cast<int>(frames.size());
  out << (n == 1 ? "frame " : "frames ");
  for (int i = 0; i < n && i < max_listed; ++i) {
    if (i) out << (i + 1 == n ? " and " : ", ");
    out << frames[i];
    const std::int64_t label = tracks.frame_info(frames[i]).label;
    if (label != frames[i]) out << " (label " << label << ")";
  }
  if (n > max_listed) out << " and " << n - max_listed << " more";
  return out.str();
}

std::string DescribeFrameSet(const std::vector<FrameIndex>& frames) {
  std::vector<FrameIndex> sorted = frames;
  std::sort(sorted.begin(), sorted.end());
  std::ostringstream out;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    if (i) out << ", ";
    out << sorted[i];
    if (j > i) out << "-" << sorted[j];
    i = j + 1;
  }
  return out.str();
}

Status CheckInitializationInput(const Tracks& tracks, int min_tracks, const std::string& method,
                                std::vector<FrameIndex>* weak_frames) {
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  if (weak_frames) weak_frames->clear();
  if (F < 2) {
    return Status::Failed(method + " needs at least 2 frames, the input has " + std::to_string(F));
  }
  int usable = 0;
  for (TrackIndex t = 0; t < N; ++t) usable += tracks.track_length(t) >= 2 ? 1 : 0;
  if (usable < min_tracks) {
    return Status::Failed(method + " needs at least " + std::to_string(min_tracks) +
                          " tracks seen in 2 frames or more, the input has " +
                          std::to_string(usable) + " (of " + std::to_string(N) + " tracks)");
  }
  std::vector<FrameIndex> weak;
  std::vector<int> weak_counts;
  for (FrameIndex f = 0; f < F; ++f) {
    int shared = 0;
    for (const Observation& o : tracks.frame_observations(f)) {
      shared += tracks.track_length(o.track) >= 2 ? 1 : 0;
    }
    if (shared < kMinResectionPoints) {
      weak.push_back(f);
      weak_counts.push_back(shared);
    }
  }
  if (!weak.empty()) {
    if (weak_frames) *weak_frames = weak;
    std::ostringstream m;
    m << method << ": " << DescribeFrames(tracks, weak) << " share"
      << (weak.size() == 1 ? "s " : " ") << "fewer than " << kMinResectionPoints
      << " tracks with the other frames (";
    for (std::size_t i = 0; i < weak.size() && i < 10; ++i) {
      m << (i ? ", " : "") << weak_counts[i];
    }
    if (weak.size() > 10) m << ", …";
    m << "), so no camera can be resected for "
      << (weak.size() == 1 ? "it" : "them")
      << "; drop such frames (ValidationOptions::drop_weak_frames) and reconstruct the rest";
    return Status::Failed(m.str());
  }
  // Connectivity through shared tracks.
  std::vector<FrameIndex> parent(F);
  std::iota(parent.begin(), parent.end(), 0);
  for (TrackIndex t = 0; t < N; ++t) {
    const Span<std::int32_t> obs = tracks.track_observations(t);
    for (std::size_t k = 1; k < obs.size(); ++k) {
      const FrameIndex a = Root(&parent, tracks.observation(obs[0]).frame);
      const FrameIndex b = Root(&parent, tracks.observation(obs[k]).frame);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<FrameIndex> roots;
  std::vector<std::vector<FrameIndex>> groups(F);
  for (FrameIndex f = 0; f < F; ++f) {
    const FrameIndex r = Root(&parent, f);
    if (groups[r].empty()) roots.push_back(r);
    groups[r].push_back(f);
  }
  if (roots.size() > 1) {
    std::ostringstream m;
    m << method << ": the frames fall into " << roots.size()
      << " groups that share no track with each other (";
    for (std::size_t i = 0; i < roots.size() && i < 5; ++i) {
      std::vector<char> in_group(F, 0);
      for (FrameIndex f : groups[roots[i]]) in_group[f] = 1;
      int group_tracks = 0;
      for (TrackIndex t = 0; t < N; ++t) {
        const Span<std::int32_t> obs = tracks.track_observations(t);
        group_tracks += !obs.empty() && in_group[tracks.observation(obs[0]).frame] ? 1 : 0;
      }
      m << (i ? "; " : "") << "frames " << DescribeFrameSet(groups[roots[i]]) << " with "
        << group_tracks << " tracks";
    }
    if (roots.size() > 5) m << "; …";
    m << "): one projective reconstruction cannot span disconnected sequences; reconstruct each "
         "group on its own";
    return Status::Failed(m.str());
  }
  return Status::Ok();
}

std::string DescribeUnreachedFrames(const Tracks& tracks, const Points4& points,
                                    const std::vector<FrameIndex>& unreached, int min_points) {
  const int F = tracks.num_frames();
  std::vector<char> in_unreached(F, 0);
  for (FrameIndex f : unreached) in_unreached[f] = 1;
  int bridging = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    bool seen_in = false, seen_out = false;
    for (std::int32_t k : tracks.track_observations(t)) {
      (in_unreached[tracks.observation(k).frame] ? seen_in : seen_out) = true;
    }
    bridging += seen_in && seen_out ? 1 : 0;
  }
  int too_few = 0;
  std::vector<int> seen(unreached.size(), 0);
  for (std::size_t i = 0; i < unreached.size(); ++i) {
    for (const Observation& o : tracks.frame_observations(unreached[i])) {
      seen[i] += points.cols() > o.track && points.col(o.track).allFinite() ? 1 : 0;
    }
    too_few += seen[i] < min_points ? 1 : 0;
  }
  const bool one = unreached.size() == 1;
  std::ostringstream m;
  m << DescribeFrames(tracks, unreached) << " (seeing ";
  for (std::size_t i = 0; i < unreached.size() && i < 10; ++i) {
    if (i) m << (i + 1 == unreached.size() ? " and " : ", ");
    m << seen[i];
  }
  if (unreached.size() > 10) m << ", …";
  m << " reconstructed points; ";
  if (too_few > 0) {
    m << (one ? "it sees" : std::to_string(too_few) + " see") << " fewer than the " << min_points
      << " a resection needs";
  }
  const int resection_failed = static_cast<int>(unreached.size()) - too_few;
  if (resection_failed > 0) {
    m << (too_few > 0 ? ", " : "")
      << (one ? "it" : std::to_string(resection_failed))
      << " could not be resected from " << (resection_failed == 1 && one ? "its" : "theirs")
      << " (a degenerate or inconsistent configuration)";
  }
  m << "); " << (one ? "it shares " : "they share ") << bridging
    << " tracks with the reached frames";
  if (bridging < kMinResectionPoints) {
    m << ": the sequence is (nearly) disconnected there; reconstruct the parts on their own";
  }
  return m.str();
}

Status CheckPlacedTracks(const Tracks& tracks, const std::vector<TrackIndex>& failed,
                         const std::string& method) {
  int usable = 0, usable_failed = 0;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) usable += tracks.track_length(t) >= 2;
  for (TrackIndex t : failed) usable_failed += tracks.track_length(t) >= 2;
  if (2 * usable_failed <= usable) return Status::Ok();
  return Status::Failed(method + ": " + std::to_string(usable_failed) + " of " +
                        std::to_string(usable) +
                        " tracks could not be triangulated from the cameras (their rays "
                        "coincide): the frames have no baseline between them (repeated "
                        "images, a camera rotating about its centre) or the configuration is "
                        "degenerate");
}

std::vector<double> PixelScales(const HartleyNormalization& normalization) {
  std::vector<double> scales(normalization.num_frames());
  for (FrameIndex f = 0; f < normalization.num_frames(); ++f) {
    scales[f] = normalization.transform(f)(0, 0);
  }
  return scales;
}

bool TriangulateWithConditioning(const std::vector<const Mat34*>& cameras,
                                 const std::vector<Vec2>& image_points, Vec4* X,
                                 double* conditioning) {
  PSFM_CHECK(cameras.size() == image_points.size());
  const Eigen::Index views = static_cast<Eigen::Index>(cameras.size());
  if (views < 2) return false;
  Eigen::Matrix<double, Eigen::Dynamic, 4> A(2 * views, 4);
  for (Eigen::Index i = 0; i < views; ++i) {
    const Mat34& M = *cameras[i];
    const Vec2& x = image_points[i];
    const Eigen::RowVector4d rows[2] = {x.x() * M.row(2) - M.row(0), x.y() * M.row(2) - M.row(1)};
    for (int k = 0; k < 2; ++k) {
      const double norm = rows[k].norm();
      if (!(norm > 0.0) || !std::isfinite(norm)) return false;
      A.row(2 * i + k) = rows[k] / norm;
    }
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  const double c = sigma(2) / sigma(0);
  if (!(c > kDegenerateTolerance)) return false;
  Vec4 P = svd.V.col(3);
  int positive = 0;
  for (Eigen::Index i = 0; i < views; ++i) positive += cameras[i]->row(2).dot(P) > 0.0 ? 1 : -1;
  if (positive < 0 || (positive == 0 && P(3) < 0.0)) P = -P;
  if (!P.allFinite()) return false;
  *X = P;
  if (conditioning) *conditioning = c;
  return true;
}

Result<Mat4> EstimateHomography3D(const std::vector<Vec4>& from, const std::vector<Vec4>& to) {
  PSFM_CHECK(from.size() == to.size());
  const std::size_t n = from.size();
  if (n < 5) {
    return Status::Failed("a homography of P^3 needs at least 5 common points, got " +
                          std::to_string(n));
  }
  double spread_from = 0.0, spread_to = 0.0;
  const Mat4 T_from = ProjectiveConditioning3D(from, &spread_from);
  const Mat4 T_to = ProjectiveConditioning3D(to, &spread_to);
  if (spread_from < kDegenerateTolerance || spread_to < kDegenerateTolerance) {
    return Status::Failed("the " + std::to_string(n) +
                          " common points are coplanar: they do not determine a homography of "
                          "P^3");
  }
  static constexpr int kPairs[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  Eigen::Matrix<double, Eigen::Dynamic, 16> A(6 * static_cast<Eigen::Index>(n), 16);
  A.setZero();
  for (std::size_t j = 0; j < n; ++j) {
    const Vec4 a = (T_from * from[j]).normalized();
    const Vec4 b = (T_to * to[j]).normalized();
    if (!a.allFinite() || !b.allFinite()) {
      return Status::Failed("homography of P^3: point " + std::to_string(j) +
                            " is zero or not finite");
    }
    for (int e = 0; e < 6; ++e) {
      const int i = kPairs[e][0], k = kPairs[e][1];
      // b_i (H a)_k - b_k (H a)_i = 0.
      const Eigen::Index r = 6 * static_cast<Eigen::Index>(j) + e;
      A.block<1, 4>(r, 4 * k) += b(i) * a.transpose();
      A.block<1, 4>(r, 4 * i) -= b(k) * a.transpose();
    }
  }
  const Svd svd = ComputeSvd(A, Eigen::ComputeFullV);
  const auto& sigma = svd.singular_values;
  if (!(sigma(14) > kDegenerateTolerance * sigma(0))) {
    return Status::Failed("homography of P^3: the " + std::to_string(n) +
                          " common points do not determine it (degenerate configuration)");
  }
  const Eigen::Matrix<double, 16, 1> h = svd.V.col(15);
  Mat4 H;
  for (int r = 0; r < 4; ++r) H.row(r) = h.segment<4>(4 * r).transpose();
  H = T_to.fullPivLu().solve(H * T_from);
  const double norm = H.norm();
  if (!(norm > 0.0) || !H.allFinite()) {
    return Status::Failed("homography of P^3: non-finite result");
  }
  return Mat4(H / norm);
}

std::vector<char> RegisteredFrames(const Cameras& cameras) {
  std::vector<char> registered(cameras.size(), 0);
  for (std::size_t f = 0; f < cameras.size(); ++f) registered[f] = cameras[f].allFinite() ? 1 : 0;
  return registered;
}

namespace {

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

namespace {
double CameraCost(const std::vector<Vec2>& x, const std::vector<Vec4>& P, const Mat34& M) {
  double c = 0.0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const Vec3 y = M * P[j];
    if (y(2) == 0.0) return std::numeric_limits<double>::infinity();
    c += (y.head<2>() / y(2) - x[j]).squaredNorm();
  }
  return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
}
}  // namespace

Result<Mat34> ResectFrame(const Tracks& normalized, FrameIndex f, const Points4& points,
                          double pixel_scale, const GrowthOptions& options, Sampler* sampler,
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
  const int min_points = std::max(options.min_resection_points, kMinResectionPoints);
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
    if (!options.geometric) return;
    std::vector<Vec2> xi;
    std::vector<Vec4> Pi;
    for (int j = 0; j < n; ++j) {
      if (mask && !(*mask)[j]) continue;
      xi.push_back(x[j]);
      Pi.push_back(P[j]);
    }
    RefineCamera(Pi, xi, 1.0 / pixel_scale, M);
  };
  if (!options.robust_resection || n == kMinResectionPoints) {
    Result<Mat34> M = ResectLinear(x, P);
    if (!M.ok()) return M;
    Mat34 A = *M;
    polish(nullptr, &A);
    if (options.geometric && current && current->allFinite()) {
      Mat34 B = *current;
      polish(nullptr, &B);
      if (CameraCost(x, P, B) < CameraCost(x, P, A)) A = B;
    }
    if (inliers) *inliers = n;
    return finish(A);
  }
  const double threshold = options.resection_threshold_px * pixel_scale;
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
    const int cap = std::max(options.ransac_max_iterations, 1);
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
                                            options.ransac_confidence, cap),
                           std::min(options.ransac_min_iterations, cap), cap);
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
    if (options.geometric && current && current->allFinite() && round == 0) {
      Mat34 B = *current;
      polish(&best_mask, &B);
      if (CameraCost(xi, Pi, B) < CameraCost(xi, Pi, A)) A = B;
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
                      const GrowthOptions& options, bool drop_outliers, Vec4* X,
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
    if (!TriangulateWithConditioning(views, image_points, &P, &c)) return false;
    if (options.geometric) {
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
    if (drop_outliers && views.size() > 2 && worst > options.outlier_threshold_px) {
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
                  const GrowthOptions& options, Cameras* cameras, Points4* points) {
  const int F = normalized.num_frames(), N = normalized.num_tracks();
  PSFM_CHECK(static_cast<int>(cameras->size()) == F && points->cols() == N);
  GrowthReport report;
  const std::vector<double> scales = PixelScales(normalization);
  std::vector<char> registered = RegisteredFrames(*cameras);
  std::vector<char> placed(N, 0);
  for (TrackIndex t = 0; t < N; ++t) placed[t] = points->col(t).allFinite() ? 1 : 0;
  Sampler sampler(options.seed);

  auto try_triangulate = [&](TrackIndex t) {
    Vec4 X;
    double conditioning = 0.0, error = 0.0;
    const Vec4 previous = points->col(t);
    if (!TriangulateTrack(normalized, t, *cameras, registered, scales, options, false, &X,
                          &conditioning, &error, &previous)) {
      return false;
    }
    if (conditioning < options.min_triangulation_conditioning ||
        !(error <= options.max_triangulation_error_px)) {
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
    options.refine(&pixels, points, registered);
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
  if (options.refine) run_refine();
  std::vector<int> attempted(F, -1);
  const int min_points = std::max(options.min_resection_points, kMinResectionPoints);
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
        ResectFrame(normalized, next, *points, scales[next], options, &sampler, nullptr);
    if (!M.ok()) {
      ++report.failed_resections;
      continue;
    }
    (*cameras)[next] = *M;
    registered[next] = 1;
    report.added_frames.push_back(next);
    for (const Observation& o : normalized.frame_observations(next)) {
      if (placed[o.track]) {
        if (options.retriangulate_seen) try_triangulate(o.track);
        continue;
      }
      if (!try_triangulate(o.track)) continue;
      for (std::int32_t k : normalized.track_observations(o.track)) {
        ++counts[normalized.observation(k).frame];
      }
    }
    if (options.sweep_interval > 0 && ++since_sweep >= options.sweep_interval) {
      since_sweep = 0;
      ++report.sweeps;
      ResectAndTriangulateAll(normalized, normalization, options, cameras, points, true);
    }
    if (options.refine) run_refine();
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
    if (TriangulateWithConditioning(views, image_points, &X, nullptr)) {
      points->col(t) = X;
    } else {
      points->col(t).setConstant(kNaN);
      if (failed) failed->push_back(t);
    }
  }
}

FinalPassReport ResectAndTriangulateAll(const Tracks& normalized,
                                        const HartleyNormalization& normalization,
                                        const GrowthOptions& options, Cameras* cameras,
                                        Points4* points, bool keep_failed) {
  FinalPassReport report;
  const std::vector<double> scales = PixelScales(normalization);
  const std::vector<char> registered = RegisteredFrames(*cameras);
  Sampler sampler(MixSeed(options.seed, 0x66696e616cULL));
  Cameras updated = *cameras;
  for (FrameIndex f = 0; f < normalized.num_frames(); ++f) {
    if (!registered[f]) continue;
    int inliers = 0, seen = 0;
    for (const Observation& o : normalized.frame_observations(f)) {
      seen += points->col(o.track).allFinite() ? 1 : 0;
    }
    const Result<Mat34> M = ResectFrame(normalized, f, *points, scales[f], options, &sampler,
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
    if (TriangulateTrack(normalized, t, *cameras, registered, scales, options, true, &X, nullptr,
                         nullptr, &previous)) {
      points->col(t) = X;
    } else if (!keep_failed || !points->col(t).allFinite()) {
      points->col(t).setConstant(kNaN);
      report.failed_tracks.push_back(t);
    }
  }
  return report;
}

IterationRecord MakeRecord(const Tracks& tracks, const Cameras& cameras, const Points4& points,
                           double time_s) {
  IterationRecord record;
  const ErrorStats stats = ReprojectionStats(tracks, cameras, points);
  record.cost = stats.sum_squared_px2;
  record.normalized_cost_px = stats.normalized_cost_px;
  record.mean_error_px = stats.mean_px;
  record.max_error_px = stats.max_px;
  record.time_s = time_s;
  return record;
}

}  // namespace psfm::initialization_internal
