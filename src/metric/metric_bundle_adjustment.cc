// Metric bundle adjustment: K (focal length shared by groups of frames or per frame; aspect, skew
// and principal point per frame, each with its prior), R (angle-axis), t and
// the points, reprojection residuals in pixels through a robust loss.
#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>

#include "metric_internal.h"
#include "psfm/ba/ceres_loss.h"
#include "psfm/core/check.h"
#include "psfm/core/stopwatch.h"
#include "psfm/eval/reprojection.h"
#include "psfm/geometry/radial_distortion.h"

namespace psfm::metric_internal {
namespace {

// K = [f, f sk, u; 0, f a, v; 0, 0, 1], intrinsics = (a, sk, u, v).
struct ReprojectionResidual {
  ReprojectionResidual(double x, double y) : x(x), y(y) {}
  // The pinhole image of the point, in pixels.
  template <typename T>
  static void Image(const T* focal, const T* intr, const T* rotation, const T* translation,
                    const T* point, T* u) {
    T p[3];
    ceres::AngleAxisRotatePoint(rotation, point, p);
    p[0] += translation[0];
    p[1] += translation[1];
    p[2] += translation[2];
    const T xn = p[0] / p[2], yn = p[1] / p[2];
    const T f = focal[0];
    u[0] = f * xn + f * intr[1] * yn + intr[2];
    u[1] = f * intr[0] * yn + intr[3];
  }
  template <typename T>
  bool operator()(const T* focal, const T* intr, const T* rotation, const T* translation,
                  const T* point, T* r) const {
    T u[2];
    Image(focal, intr, rotation, translation, point, u);
    r[0] = u[0] - T(x);
    r[1] = u[1] - T(y);
    return true;
  }
  double x, y;
};

// The same image seen through a lens (core/lens.h) whose (k1, k2) is a block.
struct DistortedReprojectionResidual {
  DistortedReprojectionResidual(double x, double y, const RadialDistortion& lens)
      : x(x), y(y), centre{lens.centre.x(), lens.centre.y()}, unit(lens.unit) {}
  template <typename T>
  bool operator()(const T* focal, const T* intr, const T* rotation, const T* translation,
                  const T* point, const T* k, T* r) const {
    T u[2], d[2];
    ReprojectionResidual::Image(focal, intr, rotation, translation, point, u);
    DistortPoint(k, centre, unit, u, d);
    r[0] = d[0] - T(x);
    r[1] = d[1] - T(y);
    return true;
  }
  double x, y;
  double centre[2];
  double unit;
};

struct IntrinsicsPrior {
  IntrinsicsPrior(const FrameNominal& n, const PriorSigmas& s) : n(n), s(s) {}
  template <typename T>
  bool operator()(const T* focal, const T* intr, T* r) const {
    r[0] = intr[1] / s.skew;
    r[1] = (intr[0] - T(1)) / s.aspect;
    r[2] = (intr[2] - T(n.cx)) / (n.fn * s.principal_point);
    r[3] = (intr[3] - T(n.cy)) / (n.fn * s.principal_point);
    if (!(focal[0] > T(0))) return false;
    r[4] = log(focal[0] / n.fn) / s.focal_log;
    return true;
  }
  FrameNominal n;
  PriorSigmas s;
};

// One frame's parameter blocks. All frames' blocks sit in one vector: Ceres
// orders the blocks of an elimination group by address, and blocks spread over
// separate allocations would come in a different order (and give other
// rounding in the Schur complement) from run to run.
struct CameraBlocks {
  std::array<double, 4> intr;  // a, sk, u, v
  std::array<double, 3> rotation, translation;
  double focal = 0;  // a group's first frame's is the group's
  std::array<double, 2> k{};  // the lens's k1, k2; its lens group's first frame's is the group's
};

struct State {
  std::vector<CameraBlocks> camera;
  std::vector<std::array<double, 3>> point;  // per track
  std::vector<char> adjusted;                // per track
  std::vector<int> focal_owner;  // per frame: the frame whose focal block it uses
  const std::vector<RadialDistortion>* lenses = nullptr;  // null: pinhole
  std::vector<int> lens_owner;  // per frame: the frame whose (k1, k2) it uses
  double* focal(int i) { return &camera[focal_owner[i]].focal; }
  double f(int i) const { return camera[focal_owner[i]].focal; }
  double* k(int i) { return camera[lens_owner[i]].k.data(); }
  const double* k(int i) const { return camera[lens_owner[i]].k.data(); }
};

Vec2 Residual(const State& s, const Observation& o) {
  double r[2];
  const int i = o.frame;
  const double f = s.f(i);
  const CameraBlocks& c = s.camera[i];
  if (s.lenses != nullptr) {
    DistortedReprojectionResidual res(o.x, o.y, (*s.lenses)[i]);
    res(&f, c.intr.data(), c.rotation.data(), c.translation.data(), s.point[o.track].data(),
        s.k(i), r);
  } else {
    ReprojectionResidual res(o.x, o.y);
    res(&f, c.intr.data(), c.rotation.data(), c.translation.data(), s.point[o.track].data(), r);
  }
  return Vec2(r[0], r[1]);
}

// Σ ρ(‖r‖²) over the adjusted observations (Σ ‖r‖² without a loss).
double DataCost(const Tracks& tracks, const State& s, RobustLoss loss, double a,
                std::int64_t* count) {
  double sum = 0;
  std::int64_t n = 0;
  for (const Observation& o : tracks.observations()) {
    if (!s.adjusted[o.track]) continue;
    sum += RobustLossRho(loss, a, Residual(s, o).squaredNorm());
    ++n;
  }
  if (count) *count = n;
  return sum;
}

double DataSumSquares(const Tracks& tracks, const State& s, std::int64_t* count) {
  return DataCost(tracks, s, RobustLoss::kNone, 1.0, count);
}

// The rigid motion (R0, t0) of frame 0 applied to the world: frame 0 then
// sits at the origin with R = I, and the distance to another centre is the
// norm of that camera's t, which a sphere manifold holds (the scale gauge).
// inverse: undo it.
void MoveToFrame0(const Mat3& R0, const Vec3& t0, bool inverse, State* s) {
  const Mat3 A = inverse ? Mat3(R0.transpose()) : R0;
  const Vec3 b = inverse ? Vec3(-R0.transpose() * t0) : t0;
  // X' = A X + b; camera x ~ R X + t = R Aᵀ (X' − b) + t.
  for (CameraBlocks& c : s->camera) {
    Mat3 R;
    ceres::AngleAxisToRotationMatrix(c.rotation.data(), ceres::ColumnMajorAdapter3x3(R.data()));
    const Vec3 t(c.translation[0], c.translation[1], c.translation[2]);
    const Mat3 R_new = R * A.transpose();
    const Vec3 t_new = t - R_new * b;
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(R_new.data()), c.rotation.data());
    for (int k = 0; k < 3; ++k) c.translation[k] = t_new(k);
  }
  for (auto& p : s->point) {
    const Vec3 X = A * Vec3(p[0], p[1], p[2]) + b;
    for (int k = 0; k < 3; ++k) p[k] = X(k);
  }
}

class RecordCallback : public ceres::IterationCallback {
 public:
  RecordCallback(const Tracks& tracks, const State& state, std::vector<IterationRecord>* history,
                 SteadyTime start, const psfm::IterationCallback& user,
                 bool* stopped)
      : tracks_(tracks), state_(state), history_(history), start_(start), user_(user),
        stopped_(stopped) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0) return ceres::SOLVER_CONTINUE;  // recorded by the caller
    IterationRecord record;
    record.iteration = summary.iteration;
    record.cost = summary.cost;
    std::int64_t n = 0;
    const double sum = DataSumSquares(tracks_, state_, &n);
    record.normalized_cost_px = n > 0 ? std::sqrt(sum / (2.0 * n)) : 0.0;
    record.time_s = SecondsSince(start_);
    history_->push_back(record);
    if (user_ && user_(record) == CallbackReturn::kStop) {
      // Ceres keeps the current iterate, its best so far.
      *stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const Tracks& tracks_;
  const State& state_;
  std::vector<IterationRecord>* history_;
  SteadyTime start_;
  // psfm's, not the base class' name.
  const psfm::IterationCallback& user_;
  bool* stopped_;
};

}  // namespace

MetricBundleResult MetricBundleAdjust(const Tracks& tracks, const std::vector<FrameNominal>& nominal,
                                      const MetricBundleSettings& settings,
                                      const IterationCallback& callback,
                                      std::vector<MetricCamera>* cameras, Points3* points) {
  const auto start = SteadyNow();
  MetricBundleResult result;
  const int F = static_cast<int>(cameras->size());
  const int N = static_cast<int>(points->cols());
  State s;
  s.camera.resize(F);
  s.focal_owner.resize(F);
  std::vector<int> owner_of_group;  // the first frame of each group
  for (int i = 0; i < F; ++i) {
    const int g = settings.focal_group.empty() ? i : settings.focal_group[i];
    PSFM_CHECK(g >= 0 && g < F);
    if (g >= static_cast<int>(owner_of_group.size())) owner_of_group.resize(g + 1, -1);
    if (owner_of_group[g] < 0) owner_of_group[g] = i;
    s.focal_owner[i] = owner_of_group[g];
  }
  if (settings.lenses != nullptr && !settings.lenses->empty()) {
    PSFM_CHECK(static_cast<int>(settings.lenses->size()) == F);
    s.lenses = settings.lenses;
    s.lens_owner = LensOwners(tracks, settings.distortion);
    for (int i = 0; i < F; ++i) s.camera[i].k = {(*s.lenses)[i].k1, (*s.lenses)[i].k2};
  }
  std::vector<double> focals(F);
  for (int i = 0; i < F; ++i) {
    const MetricCamera& c = (*cameras)[i];
    focals[i] = c.K(0, 0);
    s.camera[i].intr = {c.K(1, 1) / c.K(0, 0), c.K(0, 1) / c.K(0, 0), c.K(0, 2), c.K(1, 2)};
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(c.R.data()), s.camera[i].rotation.data());
    for (int k = 0; k < 3; ++k) s.camera[i].translation[k] = c.t(k);
  }
  // A group's focal length starts at the median of its frames'.
  for (int i = 0; i < F; ++i) {
    if (s.focal_owner[i] != i) continue;
    std::vector<double> members;
    for (int k = i; k < F; ++k) {
      if (s.focal_owner[k] == i) members.push_back(focals[k]);
    }
    const std::size_t half = members.size() / 2;
    std::nth_element(members.begin(), members.begin() + static_cast<std::ptrdiff_t>(half), members.end());
    s.camera[i].focal = members[half];
  }
  s.point.resize(N);
  s.adjusted.assign(N, 0);
  for (int j = 0; j < N; ++j) {
    for (int k = 0; k < 3; ++k) s.point[j][k] = (*points)(k, j);
    s.adjusted[j] = points->col(j).allFinite() && tracks.track_length(j) >= 2;
  }

  const Mat3 R0 = (*cameras)[0].R;
  const Vec3 t0 = (*cameras)[0].t;
  MoveToFrame0(R0, t0, false, &s);
  // The scale gauge on the centre farthest from frame 0's.
  int far = -1;
  double far_distance = 0;
  for (int i = 1; i < F; ++i) {
    const double d = Vec3(s.camera[i].translation[0], s.camera[i].translation[1], s.camera[i].translation[2]).norm();
    if (d > far_distance) far = i, far_distance = d;
  }

  const std::unique_ptr<ceres::LossFunction> loss = MakeCeresLoss(settings.loss, settings.loss_scale_px);
  ceres::SphereManifold<3> sphere;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (const Observation& o : tracks.observations()) {
    if (!s.adjusted[o.track]) continue;
    const int i = o.frame;
    if (s.lenses != nullptr) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<DistortedReprojectionResidual, 2, 1, 4, 3, 3, 3, 2>(
              new DistortedReprojectionResidual(o.x, o.y, (*s.lenses)[i])),
          loss.get(), s.focal(i), s.camera[i].intr.data(), s.camera[i].rotation.data(),
          s.camera[i].translation.data(), s.point[o.track].data(), s.k(i));
    } else {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 1, 4, 3, 3, 3>(
              new ReprojectionResidual(o.x, o.y)),
          loss.get(), s.focal(i), s.camera[i].intr.data(), s.camera[i].rotation.data(),
          s.camera[i].translation.data(), s.point[o.track].data());
    }
    ++result.num_observations;
  }
  for (int i = 0; i < F; ++i) {
    if (!problem.HasParameterBlock(s.camera[i].intr.data())) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<IntrinsicsPrior, 5, 1, 4>(
                                 new IntrinsicsPrior(nominal[i], settings.sigmas)),
                             nullptr, s.focal(i), s.camera[i].intr.data());
  }
  if (!problem.HasParameterBlock(s.camera[0].rotation.data())) {
    result.message = "frame 0 sees no adjustable point";
    return result;
  }
  problem.SetParameterBlockConstant(s.camera[0].rotation.data());
  problem.SetParameterBlockConstant(s.camera[0].translation.data());
  // Without a baseline there is no scale to hold (and the data then fix none).
  if (far > 0 && far_distance > 1e-12 && problem.HasParameterBlock(s.camera[far].translation.data())) {
    problem.SetManifold(s.camera[far].translation.data(), &sphere);
  }
  // Points first in the elimination order (Schur).
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int j = 0; j < N; ++j) {
    if (s.adjusted[j]) ordering->AddElementToGroup(s.point[j].data(), 0);
  }
  for (int i = 0; i < F; ++i) {
    if (!problem.HasParameterBlock(s.camera[i].intr.data())) continue;
    ordering->AddElementToGroup(s.camera[i].intr.data(), 1);
    ordering->AddElementToGroup(s.camera[i].rotation.data(), 1);
    ordering->AddElementToGroup(s.camera[i].translation.data(), 1);
    if (s.focal_owner[i] == i) ordering->AddElementToGroup(s.focal(i), 1);
    if (s.lenses != nullptr && s.lens_owner[i] == i && problem.HasParameterBlock(s.k(i))) {
      ordering->AddElementToGroup(s.k(i), 1);
    }
  }
  if (s.lenses != nullptr) {
    // Held: every lens (kNone), or those the data cannot determine.
    for (int i = 0; i < F; ++i) {
      if (!problem.HasParameterBlock(s.k(i))) continue;
      const bool held = settings.distortion == DistortionModel::kNone ||
                        ((settings.distortion == DistortionModel::kPerFrame ||
                          settings.distortion == DistortionModel::kPerCamera) &&
                         std::find(settings.held_lenses.begin(), settings.held_lenses.end(), i) !=
                             settings.held_lenses.end());
      if (held) problem.SetParameterBlockConstant(s.k(i));
    }
  }

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  if (F > 300) {
    options.linear_solver_type =
        ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SPARSE_SCHUR
                                                                              : ceres::ITERATIVE_SCHUR;
  }
  options.linear_solver_ordering = ordering;
  options.max_num_iterations = settings.max_iterations;
  options.num_threads = settings.num_threads;
  options.function_tolerance = 1e-10;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-10;
  options.logging_type = ceres::SILENT;
  options.update_state_every_iteration = true;

  {
    IterationRecord record0;
    std::int64_t n = 0;
    const double sum = DataSumSquares(tracks, s, &n);
    record0.normalized_cost_px = n > 0 ? std::sqrt(sum / (2.0 * n)) : 0.0;
    double cost = 0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    record0.cost = cost;
    result.history.push_back(record0);
    if (callback && callback(record0) == CallbackReturn::kStop) {
      result.stopped = true;
      options.max_num_iterations = 0;
    }
  }
  RecordCallback recorder(tracks, s, &result.history, start, callback, &result.stopped);
  options.callbacks.push_back(&recorder);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.num_parameters = summary.num_effective_parameters;
  if (!summary.IsSolutionUsable()) {
    result.message = "metric bundle adjustment failed: " + summary.message;
    return result;
  }
  result.final_data_cost = 0.5 * DataCost(tracks, s, settings.loss, settings.loss_scale_px, nullptr);
  MoveToFrame0(R0, t0, true, &s);
  for (int i = 0; i < F; ++i) {
    MetricCamera& c = (*cameras)[i];
    const double f = s.f(i);
    const auto& in = s.camera[i].intr;
    c.K << f, f * in[1], in[2], 0, f * in[0], in[3], 0, 0, 1;
    ceres::AngleAxisToRotationMatrix(s.camera[i].rotation.data(), ceres::ColumnMajorAdapter3x3(c.R.data()));
    c.t = Vec3(s.camera[i].translation[0], s.camera[i].translation[1], s.camera[i].translation[2]);
  }
  for (int j = 0; j < N; ++j) {
    if (s.adjusted[j]) (*points).col(j) = Vec3(s.point[j][0], s.point[j][1], s.point[j][2]);
  }
  if (s.lenses != nullptr) {
    result.lenses = *s.lenses;
    for (int i = 0; i < F; ++i) {
      result.lenses[i].k1 = s.k(i)[0];
      result.lenses[i].k2 = s.k(i)[1];
    }
  }
  result.ok = true;
  return result;
}

}  // namespace psfm::metric_internal
