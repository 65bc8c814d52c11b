#include "adjusted_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include <Eigen/LU>

#include "psfm/ba/ortho_manifolds.h"
#include "psfm/geometry/camera.h"
#include "psfm/geometry/radial_distortion.h"
#include "reference_frames.h"

namespace psfm::ba_internal {

void AdjustedProblem::UpdateFromCharts() {
  for (FrameIndex f = 0; f < num_frames(); ++f) {
    if (charted(f)) m[f] = charts[f].At(chart_coordinates[f].data());
  }
}

void AdjustedProblem::Distort(FrameIndex f, double* x, double* y) const {
  if (lens_block.empty()) return;
  const double u[2] = {*x, *y};
  double d[2];
  DistortPoint(k[lens_block[f]].data(), lens_centre[f].data(), lens_unit[f], u, d);
  *x = d[0];
  *y = d[1];
}

void AdjustedProblem::Errors(IterationRecord* record) const {
  double sum = 0.0, sum_squared = 0.0, max = 0.0;
  bool invalid = false;
  for (const ReprojectionTerm& t : terms) {
    const Vec12& c = m[t.frame];
    const double* p = P.col(t.track).data();
    const double u = c(0) * p[0] + c(1) * p[1] + c(2) * p[2] + c(3) * p[3];
    const double v = c(4) * p[0] + c(5) * p[1] + c(6) * p[2] + c(7) * p[3];
    const double w = c(8) * p[0] + c(9) * p[1] + c(10) * p[2] + c(11) * p[3];
    double x = u / w, y = v / w;
    Distort(t.frame, &x, &y);
    const double dx = (x - t.x) / scale[t.frame];
    const double dy = (y - t.y) / scale[t.frame];
    const double e2 = dx * dx + dy * dy;
    if (!std::isfinite(e2)) {
      invalid = true;
      continue;
    }
    sum += std::sqrt(e2);
    sum_squared += e2;
    max = std::max(max, std::sqrt(e2));
  }
  const double n = static_cast<double>(terms.size());
  if (invalid) {
    record->normalized_cost_px = record->mean_error_px = record->max_error_px =
        std::numeric_limits<double>::infinity();
  } else if (n > 0) {
    record->normalized_cost_px = std::sqrt(sum_squared / (2.0 * n));
    record->mean_error_px = sum / n;
    record->max_error_px = max;
  }
}

namespace {

// The lenses in each frame's normalized coordinates, and their blocks of
// (k1, k2): a block per lens group (every frame one for kShared, a frame's
// input camera for kPerCamera, else one per frame), started from the
// group's first adjusted frame.
void AddLensBlocks(const BundleAdjustmentOptions& options, const Tracks& tracks,
                   const std::vector<RadialDistortion>& lenses, AdjustedProblem* problem) {
  const int F = tracks.num_frames();
  problem->lens_centre.resize(F);
  problem->lens_unit.resize(F);
  problem->lens_block.assign(F, 0);
  for (FrameIndex f = 0; f < F; ++f) {
    const RadialDistortion& lens = lenses[f];
    problem->lens_centre[f] = problem->normalization.NormalizePoint(f, lens.centre);
    problem->lens_unit[f] = lens.unit * problem->scale[f];
  }
  int groups = F;
  if (options.distortion == DistortionModel::kShared) {
    groups = 1;
  } else if (options.distortion == DistortionModel::kPerCamera) {
    problem->lens_block = CameraGroups(tracks, &groups);
  } else {
    std::iota(problem->lens_block.begin(), problem->lens_block.end(), 0);
  }
  std::vector<FrameIndex> start_frame(static_cast<std::size_t>(groups), -1);
  for (FrameIndex f = 0; f < F; ++f) {
    FrameIndex& first = start_frame[static_cast<std::size_t>(problem->lens_block[f])];
    if (first < 0 || (problem->frame_terms[first] == 0 && problem->frame_terms[f] > 0)) first = f;
  }
  for (FrameIndex first : start_frame) problem->k.push_back({lenses[first].k1, lenses[first].k2});
}

std::string FrameLabel(const Tracks& tracks, FrameIndex f) {
  return std::to_string(tracks.frame_info(f).label);
}

}  // namespace

bool CheckStartIsFinite(const Tracks& tracks, const Cameras& cameras,
                        const std::vector<RadialDistortion>* lenses, std::string* failure) {
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    const Mat34& M = cameras[f];
    if (!M.allFinite() || M.isZero(0.0)) {
      *failure = "the camera of frame " + FrameLabel(tracks, f) +
                 (M.allFinite() ? " is zero" : " is not finite");
      return false;
    }
  }
  for (FrameIndex f = 0; lenses != nullptr && f < tracks.num_frames(); ++f) {
    const RadialDistortion& lens = (*lenses)[f];
    if (!lens.centre.allFinite() || !std::isfinite(lens.k1) || !std::isfinite(lens.k2) ||
        !(lens.unit > 0.0 && std::isfinite(lens.unit))) {
      *failure = "the lens of frame " + FrameLabel(tracks, f) +
                 " is not finite (or its unit is not > 0)";
      return false;
    }
  }
  return true;
}

bool BuildAdjustedProblem(const BundleAdjustmentOptions& options, const Tracks& tracks,
                          const Cameras& cameras, const Points4& points,
                          const std::vector<RadialDistortion>* lenses, AdjustedProblem* problem,
                          BundleAdjustmentSummary* summary, std::string* failure) {
  const int F = tracks.num_frames();
  const int N = tracks.num_tracks();
  const HartleyNormalization& normalization = problem->normalization;
  problem->m.resize(F);
  problem->scale.resize(F);
  for (FrameIndex f = 0; f < F; ++f) {
    problem->m[f] = RowMajorVector(NormalizedCamera(normalization.NormalizeCamera(f, cameras[f])));
    problem->scale[f] = normalization.transform(f)(0, 0);
  }

  problem->adjusted.assign(N, 0);
  problem->P = points;
  for (TrackIndex t = 0; t < N; ++t) {
    const Vec4 P = points.col(t);
    const double norm = P.norm();
    if (!P.allFinite() || !(norm > 0.0) || !std::isfinite(norm)) {
      ++summary->tracks_nonfinite;
      summary->observations_left_out += tracks.track_length(t);
      continue;
    }
    problem->P.col(t) = P / norm;
    if (tracks.track_length(t) < 2) {
      ++summary->tracks_single_view;
      summary->observations_left_out += tracks.track_length(t);
      continue;
    }
    bool at_infinity = false;
    for (std::int32_t k : tracks.track_observations(t)) {
      const Vec12& m = problem->m[tracks.observation(k).frame];
      const double w = m.segment<4>(8).dot(problem->P.col(t));
      const double u = m.segment<4>(0).dot(problem->P.col(t));
      const double v = m.segment<4>(4).dot(problem->P.col(t));
      if (w == 0.0 || !std::isfinite(u / w) || !std::isfinite(v / w)) at_infinity = true;
    }
    if (at_infinity) {
      ++summary->tracks_at_infinity;
      summary->observations_left_out += tracks.track_length(t);
      continue;
    }
    problem->adjusted[t] = 1;
  }
  problem->frame_terms.assign(F, 0);
  for (const Observation& o : tracks.observations()) {
    if (!problem->adjusted[o.track]) continue;
    const Vec2 p = normalization.NormalizePoint(o.frame, Vec2(o.x, o.y));
    problem->terms.push_back({o.frame, o.track, p.x(), p.y()});
    ++problem->frame_terms[o.frame];
  }
  if (lenses != nullptr) AddLensBlocks(options, tracks, *lenses, problem);

  for (char a : problem->adjusted) summary->num_adjusted_tracks += a;
  summary->num_adjusted_observations = static_cast<std::int64_t>(problem->terms.size());
  for (int n : problem->frame_terms) summary->num_adjusted_frames += n > 0;
  const int left_out = summary->tracks_nonfinite + summary->tracks_single_view +
                       summary->tracks_at_infinity;
  if (left_out > 0) {
    summary->warnings.push_back(
        {"tracks_left_out", std::to_string(left_out) + " tracks not adjusted (" +
                                std::to_string(summary->tracks_nonfinite) + " without a finite point, " +
                                std::to_string(summary->tracks_single_view) + " seen once, " +
                                std::to_string(summary->tracks_at_infinity) +
                                " projecting to infinity at the start)"});
  }
  if (summary->num_adjusted_frames < 2) {
    *failure = "needs at least 2 frames with adjusted tracks, the input has " +
               std::to_string(summary->num_adjusted_frames);
    return false;
  }
  for (FrameIndex f = 0; f < F; ++f) {
    const int n = problem->frame_terms[f];
    if (n > 0 && n < 6) {
      summary->warnings.push_back(
          {"weak_frame", "frame " + FrameLabel(tracks, f) + " has only " + std::to_string(n) +
                             " adjusted observations: its camera is not determined"});
    }
  }
  return true;
}

bool MoveToOrthoFrame(const std::array<FrameIndex, 2>& pair, AdjustedProblem* problem,
                      std::string* refusal) {
  const int F = problem->num_frames();
  std::vector<TrackIndex> finite_tracks;
  for (TrackIndex t = 0; t < problem->num_tracks(); ++t) {
    if (problem->P.col(t).allFinite() && !problem->P.col(t).isZero(0.0)) finite_tracks.push_back(t);
  }
  Cameras gauge_cameras(F);
  for (FrameIndex f = 0; f < F; ++f) gauge_cameras[f] = FromRowMajor<3, 4>(problem->m[f]);
  Points4 gauge_points(4, static_cast<Eigen::Index>(finite_tracks.size()));
  for (std::size_t j = 0; j < finite_tracks.size(); ++j) {
    gauge_points.col(static_cast<Eigen::Index>(j)) = problem->P.col(finite_tracks[j]);
  }
  if (!BringToOrthoGauge(pair[0], pair[1], &gauge_cameras, &gauge_points, refusal)) return false;
  bool finite = true;
  for (const Mat34& M : gauge_cameras) finite = finite && M.allFinite();
  if (!finite || !gauge_points.allFinite()) {
    *refusal = "the gauge transform gave non-finite values";
    return false;
  }
  for (FrameIndex f = 0; f < F; ++f) problem->m[f] = RowMajorVector(gauge_cameras[f]);
  for (std::size_t j = 0; j < finite_tracks.size(); ++j) {
    problem->P.col(finite_tracks[j]) = gauge_points.col(static_cast<Eigen::Index>(j)).normalized();
  }
  return true;
}

namespace {

// The first of the candidates (at most kMaxPairsTried) whose ORTHO frame is
// accepted; a warning names the refused ones before it.
bool PlaceInOrthoFrame(const Tracks& tracks,
                       const std::vector<std::array<FrameIndex, 2>>& candidates,
                       AdjustedProblem* problem, BundleAdjustmentSummary* summary,
                       std::string* failure) {
  constexpr std::size_t kMaxPairsTried = 10;
  std::string refusals;
  for (std::size_t c = 0; c < candidates.size() && c < kMaxPairsTried; ++c) {
    std::string refusal;
    if (!MoveToOrthoFrame(candidates[c], problem, &refusal)) {
      refusals += (refusals.empty() ? "" : "; ") + std::string("frames ") +
                  FrameLabel(tracks, candidates[c][0]) + ", " +
                  FrameLabel(tracks, candidates[c][1]) + ": " + refusal;
      continue;
    }
    problem->reference_frames = candidates[c];
    if (c > 0) {
      summary->warnings.push_back({"reference_pair_refused", "the ortho gauge refused " + refusals});
    }
    return true;
  }
  *failure = "no reference pair for the ortho gauge: " + refusals;
  return false;
}

// The free gauges' starting frame: T P³ conditioning the adjusted points
// (ProjectiveConditioning3D). Coplanar points leave T clamped, nearly
// singular: the frame is kept then.
void ConditionProjectiveFrame(AdjustedProblem* problem, int num_adjusted_tracks) {
  std::vector<Vec4> unit;
  unit.reserve(static_cast<std::size_t>(num_adjusted_tracks));
  for (TrackIndex t = 0; t < problem->num_tracks(); ++t) {
    if (problem->adjusted[t]) unit.push_back(problem->P.col(t));
  }
  double spread = 0.0;
  const Mat4 T = ProjectiveConditioning3D(unit, &spread);
  if (!(spread > 1e-8 && T.allFinite())) return;
  const Mat4 T_inverse = T.fullPivLu().inverse();
  if (!T_inverse.allFinite()) return;
  problem->conditioning = T;
  problem->conditioned = true;
  for (TrackIndex t = 0; t < problem->num_tracks(); ++t) {
    if (problem->adjusted[t]) problem->P.col(t) = (T * problem->P.col(t)).normalized();
  }
  for (FrameIndex f = 0; f < problem->num_frames(); ++f) {
    problem->m[f] = RowMajorVector(NormalizedCamera(FromRowMajor<3, 4>(problem->m[f]) * T_inverse));
  }
}

}  // namespace

bool PlaceInGauge(const BundleAdjustmentOptions& options, const Tracks& tracks,
                  AdjustedProblem* problem, BundleAdjustmentSummary* summary,
                  std::string* failure) {
  std::vector<std::array<FrameIndex, 2>> candidates;
  if (options.gauge == Gauge::kOrtho || options.gauge == Gauge::kParfree) {
    if (options.reference_frames[0] >= 0) {
      const std::array<FrameIndex, 2> given = options.reference_frames;
      const int needed = options.gauge == Gauge::kOrtho ? 2 : 1;
      for (int k = 0; k < needed; ++k) {
        if (problem->frame_terms[given[k]] == 0) {
          *failure = "reference frame " + FrameLabel(tracks, given[k]) +
                     " has no adjusted observations";
          return false;
        }
      }
      candidates.push_back(given);
    } else {
      candidates = RankReferencePairs(tracks, problem->adjusted, problem->frame_terms);
      if (candidates.empty()) {
        *failure = "no two frames share an adjusted track";
        return false;
      }
      if (options.gauge == Gauge::kOrtho) {
        candidates = OrthoReferenceCandidates(tracks, problem->adjusted, problem->frame_terms,
                                              problem->m, std::move(candidates),
                                              &summary->ortho_frame_score);
      }
    }
  }

  if (options.gauge == Gauge::kOrtho) {
    if (!PlaceInOrthoFrame(tracks, candidates, problem, summary, failure)) return false;
  } else {
    if (options.gauge == Gauge::kParfree) problem->reference_frames = {candidates[0][0], -1};
    if (options.condition_projective_frame) {
      ConditionProjectiveFrame(problem, summary->num_adjusted_tracks);
    }
  }
  summary->reference_frames = problem->reference_frames;

  const int F = problem->num_frames();
  problem->affine = options.gauge == Gauge::kOrtho && options.ortho_chart == OrthoChart::kAffine;
  problem->charts.resize(problem->affine ? F : 0);
  problem->chart_coordinates.resize(problem->affine ? F : 0);
  for (FrameIndex f = 0; f < F; ++f) {
    if (!problem->charted(f)) continue;
    problem->chart_coordinates[f].fill(0.0);
    const bool made = f == problem->reference_frames[1]
                          ? MakeTwoViewChart(problem->m[f], &problem->charts[f])
                          : MakeViewChart(problem->m[f], &problem->charts[f]);
    if (!made) {
      *failure = "no affine chart at camera " + FrameLabel(tracks, f) + " in the ortho frame";
      return false;
    }
  }
  return true;
}

void LeaveAffineCharts(const Tracks& tracks, AdjustedProblem* problem,
                       BundleAdjustmentSummary* summary) {
  // A chart stretches as its camera turns away from the anchor: the metric
  // LM used is off by the factor the held entries shrank by.
  for (FrameIndex f = 0; f < problem->num_frames(); ++f) {
    if (!problem->charted(f)) continue;
    const double stretch = problem->charts[f].Stretch(problem->m[f]);
    if (stretch > 2.0) {
      summary->warnings.push_back(
          {"chart_stretched", "camera " + FrameLabel(tracks, f) +
                                  " turned far from its start: its affine chart is stretched " +
                                  std::to_string(stretch) +
                                  " times; --ortho-chart smooth does not stretch"});
    }
  }
  // Back onto Bartoli's canonical set (the affine plane of the second camera
  // is only tangent to it): a change of frame, so no projection moves.
  std::string refusal;
  if (!MoveToOrthoFrame(problem->reference_frames, problem, &refusal)) {
    summary->warnings.push_back(
        {"ortho_frame_not_restored", "the result stays in the affine chart's frame: " + refusal});
  }
}

void WriteBack(const BundleAdjustmentOptions& options, const AdjustedProblem& problem,
               Cameras* cameras, Points4* points, std::vector<RadialDistortion>* lenses) {
  const Mat4& T = problem.conditioning;
  for (FrameIndex f = 0; f < problem.num_frames(); ++f) {
    Mat34 M = FromRowMajor<3, 4>(problem.m[f]);
    if (problem.conditioned) M = M * T;
    (*cameras)[f] = problem.normalization.DenormalizeCamera(f, M);
    if (lenses != nullptr) {
      (*lenses)[f].k1 = problem.k[problem.lens_block[f]][0];
      (*lenses)[f].k2 = problem.k[problem.lens_block[f]][1];
    }
  }
  const Mat4 T_inverse = problem.conditioned ? Mat4(T.fullPivLu().inverse()) : Mat4::Identity();
  for (TrackIndex t = 0; t < problem.num_tracks(); ++t) {
    const auto P = problem.P.col(t);
    if (problem.adjusted[t]) {
      points->col(t) = problem.conditioned ? Vec4((T_inverse * P).normalized()) : Vec4(P);
    } else if (options.gauge == Gauge::kOrtho && P.allFinite() && !P.isZero(0.0)) {
      points->col(t) = P;
    }
  }
}

}  // namespace psfm::ba_internal
