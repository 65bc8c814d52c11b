// psfm._psfm: the Python bindings (docs/python.md). Thin on purpose: the
// options, the run and the report are the library's own (pipeline/), so the
// Python package gives the command line's results to the last digit. The
// public API and its documentation live in python/psfm/__init__.py; this
// module converts between numpy and Eigen, maps Status codes to the Python
// exceptions of psfm._errors, and releases the GIL while solving.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <iomanip>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "psfm/core/validation.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/matrix_format.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/presentation/outputs.h"
#include "psfm/presentation/report.h"

namespace py = pybind11;

namespace psfm::python {
namespace {

// A failed Status on its way to Python: translated to the psfm._errors class
// of its code, with its message unchanged.
struct StatusError : std::runtime_error {
  StatusError(Status::Code code, const std::string& message) : std::runtime_error(message), code(code) {}
  Status::Code code;
};

[[noreturn]] void Raise(const Status& status) { throw StatusError(status.code(), status.message()); }

template <typename T>
T Take(Result<T> result) {
  if (!result.ok()) Raise(result.status());
  return std::move(result).value();
}

const char* ErrorClass(Status::Code code) {
  switch (code) {
    case Status::Code::kInvalidInput: return "InvalidInputError";
    case Status::Code::kIoError: return "IoError";
    case Status::Code::kUnsupported: return "UnsupportedError";
    default: return "FailedError";
  }
}

// Tracks as psfm reconstruct has them after reading: validated, with what
// validation did and where they came from (for report.json's `input`).
struct TrackSet {
  Tracks tracks;
  ValidationSummary validation;
  std::string source;
  std::string format;
};

// The validation psfm reconstruct applies (apps/cli.cc): reject non-finite and
// duplicate observations unless drop_invalid, drop frames too weak to resect.
ValidationOptions ReconstructValidation(bool drop_invalid, int min_track_length) {
  ValidationOptions v;
  v.min_track_length = min_track_length;
  v.drop_weak_frames = true;
  if (drop_invalid) {
    v.nonfinite = ValidationOptions::Policy::kDrop;
    v.duplicates = ValidationOptions::Policy::kDrop;
  }
  std::string why;
  if (!v.Check(&why)) throw py::value_error(why);
  return v;
}

TrackSet Validated(const RawTracks& raw, bool drop_invalid, int min_track_length) {
  TrackSet set;
  set.tracks = Take(ValidateTracks(raw, ReconstructValidation(drop_invalid, min_track_length), &set.validation));
  set.source = raw.source;
  set.format = raw.format;
  return set;
}

// An enum argument by its table (core/enum_names.h), ValueError naming the choices.
template <typename Enum>
void ParseEnumArgument(const char* name, const std::string& value, Enum* out) {
  if (!ParseEnumName(value, out)) {
    throw py::value_error(std::string(name) + " must be one of " +
                          JoinAlternatives(EnumNames<Enum>(), ", ") + ", not '" + value + "'");
  }
}

TrackSet ReadTracks(const std::string& path, const std::string& format, bool drop_invalid,
                    int min_track_length, const std::string& matches,
                    const std::string& track_conflicts) {
  io::TrackFormat f;
  if (!io::ParseTrackFormat(format, &f)) {
    throw py::value_error("unknown format '" + format + "' (formats: " + io::TrackFormatNames() + ")");
  }
  io::TrackReadOptions options;
  ParseEnumArgument("matches", matches, &options.colmap_database.matches);
  ParseEnumArgument("track_conflicts", track_conflicts, &options.colmap_database.conflicts);
  RawTracks raw;
  {
    py::gil_scoped_release release;
    Result<RawTracks> read = io::ReadRawTracks(path, f, options);
    if (!read.ok()) {
      py::gil_scoped_acquire acquire;
      Raise(read.status());
    }
    raw = std::move(read).value();
  }
  return Validated(raw, drop_invalid, min_track_length);
}

TrackSet FromMatrix(const py::array_t<double, py::array::c_style | py::array::forcecast>& W,
                    const std::string& name, bool drop_invalid, int min_track_length) {
  if (W.ndim() != 2 || W.shape(0) < 2 || W.shape(0) % 2 != 0 || W.shape(1) < 1) {
    std::ostringstream m;
    m << "W must be a 2F x N array (rows x_f, y_f; F >= 1, N >= 1), not of shape (";
    for (py::ssize_t k = 0; k < W.ndim(); ++k) m << (k ? ", " : "") << W.shape(k);
    m << ")";
    throw py::value_error(m.str());
  }
  MatX M(W.shape(0), W.shape(1));
  auto w = W.unchecked<2>();
  for (py::ssize_t r = 0; r < W.shape(0); ++r) {
    for (py::ssize_t c = 0; c < W.shape(1); ++c) M(r, c) = w(r, c);
  }
  return Validated(Take(io::RawTracksFromMeasurementMatrix(M, name)), drop_invalid, min_track_length);
}

py::array_t<double> MeasurementMatrix(const Tracks& tracks) {
  const MatX W = tracks.ToMeasurementMatrix();
  py::array_t<double> out({W.rows(), W.cols()});
  auto o = out.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < W.rows(); ++r) {
    for (Eigen::Index c = 0; c < W.cols(); ++c) o(r, c) = W(r, c);
  }
  return out;
}

py::array_t<double> CamerasArray(const Cameras& cameras) {
  py::array_t<double> out({static_cast<py::ssize_t>(cameras.size()), py::ssize_t{3}, py::ssize_t{4}});
  auto o = out.mutable_unchecked<3>();
  for (std::size_t f = 0; f < cameras.size(); ++f) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) o(f, r, c) = cameras[f](r, c);
    }
  }
  return out;
}

template <int Rows, int Cols>
py::array_t<double> StackArray(const std::vector<Eigen::Matrix<double, Rows, Cols>>& items) {
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(items.size()), Rows};
  if (Cols > 1) shape.push_back(Cols);
  py::array_t<double> out(shape);
  double* data = out.mutable_data();
  for (const auto& item : items) {
    for (int r = 0; r < Rows; ++r) {
      for (int c = 0; c < Cols; ++c) *data++ = item(r, c);
    }
  }
  return out;
}

// What one run hands to python/psfm/__init__.py, which wraps it.
struct RunResult {
  ReconstructionSummary summary;
  py::array_t<double> cameras, points;
  std::string report_json;
  bool is_metric = false;
  py::object K, R, t;
  std::vector<std::int64_t> removed_observations;
  // (F, 5): cx, cy, unit, k1, k2 of each frame's lens (distortion.txt's
  // columns), or None when no lens was fitted or given.
  py::object lenses;
  // What writing the command line's files needs (WriteOutputs).
  TrackSet input;
  Reconstruction reconstruction;
};

// Runs Reconstruct without the GIL. The iteration callback takes the GIL back
// for each record: the Python callback (if any) sees it, and a False return,
// an exception or a pending Ctrl-C stops the run at that iteration. The
// exception is raised again once the run has returned.
RunResult Run(const TrackSet& set, ReconstructionOptions options, const py::object& callback) {
  std::string why;
  if (!options.Check(&why)) throw py::value_error(why);
  std::shared_ptr<py::error_already_set> pending;
  const bool has_callback = !callback.is_none();
  options.callback = [&](const IterationRecord& record) {
    py::gil_scoped_acquire acquire;
    if (pending) return CallbackReturn::kStop;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (has_callback) {
        const py::object answer = callback(record);
        if (answer.ptr() == Py_False) return CallbackReturn::kStop;
      }
    } catch (py::error_already_set& e) {
      pending = std::make_shared<py::error_already_set>(std::move(e));
      return CallbackReturn::kStop;
    }
    return CallbackReturn::kContinue;
  };
  Reconstruction reconstruction;
  ReconstructionSummary summary;
  {
    py::gil_scoped_release release;
    summary = Reconstruct(options, set.tracks, &reconstruction);
  }
  if (pending) throw std::move(*pending);
  RunResult result;
  const io::Json input = MakeInputReport(set.tracks, set.validation, set.source, set.format);
  result.report_json = MakeReport(input, set.validation, summary, &reconstruction).Dump(-1);
  result.cameras = CamerasArray(reconstruction.cameras);
  const Points4& P = reconstruction.points;
  result.points = py::array_t<double>({P.cols(), P.rows()});
  auto o = result.points.mutable_unchecked<2>();
  for (Eigen::Index j = 0; j < P.cols(); ++j) {
    for (Eigen::Index r = 0; r < P.rows(); ++r) o(j, r) = P(r, j);
  }
  result.is_metric = reconstruction.is_metric;
  result.K = result.R = result.t = py::none();
  if (reconstruction.is_metric) {
    std::vector<Mat3> K, R;
    std::vector<Vec3> t;
    SplitMetricCameras(reconstruction.metric.cameras, &K, &R, &t);
    result.K = StackArray(K);
    result.R = StackArray(R);
    result.t = StackArray(t);
  }
  result.removed_observations = reconstruction.removed_observations;
  result.lenses = py::none();
  if (!reconstruction.lenses.empty()) {
    py::array_t<double> lenses({static_cast<py::ssize_t>(reconstruction.lenses.size()), py::ssize_t{5}});
    auto l = lenses.mutable_unchecked<2>();
    for (std::size_t f = 0; f < reconstruction.lenses.size(); ++f) {
      const RadialDistortion& lens = reconstruction.lenses[f];
      const double row[5] = {lens.centre.x(), lens.centre.y(), lens.unit, lens.k1, lens.k2};
      for (int c = 0; c < 5; ++c) l(static_cast<py::ssize_t>(f), c) = row[c];
    }
    result.lenses = std::move(lenses);
  }
  result.summary = std::move(summary);
  result.input = set;
  result.reconstruction = std::move(reconstruction);
  return result;
}

// The files psfm reconstruct writes for this run (presentation/outputs.h).
// Writing appends its warnings to a copy of the summary, so that a second
// call does not repeat them.
OutputsWritten WriteOutputs(const RunResult& run, const std::string& out_dir,
                            const std::string& report_path, const std::string& colmap_dir) {
  OutputOptions options;
  options.out_dir = out_dir;
  options.report_path = report_path;
  options.colmap_dir = colmap_dir;
  options.input_source = run.input.source;
  options.input_format = run.input.format;
  options.validation = run.input.validation;
  std::string why;
  if (!options.Check(&why)) throw py::value_error(why);
  ReconstructionSummary summary = run.summary;
  OutputsWritten written;
  Status status;
  {
    py::gil_scoped_release release;
    status = WriteReconstructionOutputs(options, run.input.tracks, &summary, run.reconstruction, &written);
  }
  if (!status.ok()) Raise(status);
  return written;
}

// An output's path, None when it was not written.
py::object PathOrNone(const std::string& path) {
  return path.empty() ? py::object(py::none()) : py::object(py::str(path));
}

// An enum option as its name: set by name (ValueError naming the choices), read as the name.
template <typename Enum>
void EnumProperty(py::class_<ReconstructionOptions>& cls, const char* name,
                  Enum (*get)(const ReconstructionOptions&), void (*set)(ReconstructionOptions&, Enum),
                  const char* doc) {
  // The names and the error's list come from the enum's table (core/enum_names.h),
  // the one the command line parses with.
  cls.def_property(
      name, [get](const ReconstructionOptions& o) { return std::string(EnumToName(get(o))); },
      [set, name](ReconstructionOptions& o, const std::string& value) {
        Enum e;
        ParseEnumArgument(name, value, &e);
        set(o, e);
      },
      doc);
}

std::string OptionsRepr(const ReconstructionOptions& o) {
  std::ostringstream m;
  m << "ReconstructionOptions(method='" << o.method << "', initialization='" << o.initialization
    << "', iterations=" << (o.max_iterations < 0 ? std::string("None") : std::to_string(o.max_iterations))
    << ", threads=" << o.num_threads << ", gauge='" << ToString(o.bundle_adjustment.gauge)
    << "', loss='" << ToString(o.bundle_adjustment.loss) << "', loss_scale="
    << o.bundle_adjustment.loss_scale_px << ", linear_solver='"
    << ToString(o.bundle_adjustment.linear_solver) << "', metric=" << (o.metric ? "True" : "False")
    << ", remove_outliers=" << (o.outliers.remove ? "True" : "False")
    << ", deterministic=" << (o.deterministic ? "True" : "False") << ", seed=" << o.seed << ")";
  return m.str();
}

}  // namespace
}  // namespace psfm::python

PYBIND11_MODULE(_psfm, m) {
  using namespace psfm;
  using namespace psfm::python;
  m.doc() = "psfm's compiled core; use the psfm package (python/psfm/__init__.py).";

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const StatusError& e) {
      const py::object cls = py::module_::import("psfm._errors").attr(ErrorClass(e.code));
      PyErr_SetString(cls.ptr(), e.what());
    }
  });

  py::class_<IterationRecord>(m, "IterationRecord", "One iteration of a stage (0 = its start).")
      .def_readonly("iteration", &IterationRecord::iteration)
      .def_readonly("cost", &IterationRecord::cost, "the stage's own objective")
      .def_readonly("normalized_cost_px", &IterationRecord::normalized_cost_px)
      .def_readonly("mean_error_px", &IterationRecord::mean_error_px)
      .def_readonly("max_error_px", &IterationRecord::max_error_px)
      .def_readonly("time_s", &IterationRecord::time_s, "cumulative within the stage")
      .def("__repr__", [](const IterationRecord& r) {
        std::ostringstream m;
        m << "IterationRecord(iteration=" << r.iteration << ", cost=" << r.cost
          << ", normalized_cost_px=" << r.normalized_cost_px << ", mean_error_px=" << r.mean_error_px
          << ", time_s=" << r.time_s << ")";
        return m.str();
      });

  py::class_<Warning>(m, "Warning", "A warning of report.json: a code and a message.")
      .def_readonly("code", &Warning::code)
      .def_readonly("message", &Warning::message)
      .def("__repr__", [](const Warning& w) { return "Warning('" + w.code + "': " + w.message + ")"; });

  py::class_<ErrorStats>(m, "ErrorStats", "Reprojection errors, pixels.")
      .def_readonly("count", &ErrorStats::count)
      .def_readonly("invalid", &ErrorStats::invalid)
      .def_readonly("mean_px", &ErrorStats::mean_px)
      .def_readonly("max_px", &ErrorStats::max_px)
      .def_readonly("rms_px", &ErrorStats::rms_px)
      .def_readonly("normalized_cost_px", &ErrorStats::normalized_cost_px)
      .def("__repr__", [](const ErrorStats& s) {
        std::ostringstream m;
        m << "ErrorStats(count=" << s.count << ", normalized_cost_px=" << s.normalized_cost_px
          << ", mean_px=" << s.mean_px << ", max_px=" << s.max_px << ")";
        return m.str();
      });

  py::class_<StageSummary>(m, "StageSummary", "What one stage did (report.json's stages[k]).")
      .def_readonly("name", &StageSummary::name)
      .def_readonly("method", &StageSummary::method)
      .def_readonly("iterations", &StageSummary::iterations)
      .def_property_readonly("termination", [](const StageSummary& s) { return std::string(ToString(s.termination)); })
      .def_readonly("message", &StageSummary::message)
      .def_readonly("time_s", &StageSummary::time_s)
      .def_readonly("stats", &StageSummary::stats)
      .def_readonly("start", &StageSummary::start)
      .def_readonly("solver", &StageSummary::solver)
      .def_readonly("history", &StageSummary::history)
      .def("__repr__", [](const StageSummary& s) {
        std::ostringstream m;
        m << "StageSummary(name='" << s.name << "', method='" << s.method << "', termination='"
          << ToString(s.termination) << "', iterations=" << s.iterations
          << ", normalized_cost_px=" << s.stats.normalized_cost_px << ")";
        return m.str();
      });

  py::class_<ReconstructionSummary>(m, "ReconstructionSummary", "What a reconstruction did.")
      .def_readonly("route", &ReconstructionSummary::route)
      .def_readonly("stages", &ReconstructionSummary::stages)
      .def_readonly("final_stats", &ReconstructionSummary::final_stats)
      .def_readonly("resected_stats", &ReconstructionSummary::resected_stats)
      .def_readonly("warnings", &ReconstructionSummary::warnings)
      .def_readonly("success", &ReconstructionSummary::success)
      .def_readonly("message", &ReconstructionSummary::message)
      .def_readonly("total_time_s", &ReconstructionSummary::total_time_s)
      .def("brief_report", &ReconstructionSummary::BriefReport)
      .def("full_report", &ReconstructionSummary::FullReport)
      .def("__repr__", [](const ReconstructionSummary& s) {
        return "<psfm.ReconstructionSummary: " + s.BriefReport() + ">";
      });

  py::class_<TrackSet>(m, "Tracks", "Validated point tracks (psfm.read_tracks, psfm.Tracks.from_matrix).")
      .def_static("from_matrix", &FromMatrix, py::arg("W"), py::arg("name") = "array",
                  py::arg("drop_invalid") = false, py::arg("min_track_length") = 2)
      .def_property_readonly("num_frames", [](const TrackSet& s) { return s.tracks.num_frames(); })
      .def_property_readonly("num_tracks", [](const TrackSet& s) { return s.tracks.num_tracks(); })
      .def_property_readonly("num_observations", [](const TrackSet& s) { return s.tracks.num_observations(); })
      .def_property_readonly("missing_fraction", [](const TrackSet& s) { return s.tracks.missing_fraction(); })
      .def_readonly("source", &TrackSet::source)
      .def_readonly("format", &TrackSet::format)
      .def_property_readonly("frame_labels", [](const TrackSet& s) {
        std::vector<std::int64_t> labels;
        for (const FrameInfo& f : s.tracks.frame_infos()) labels.push_back(f.label);
        return labels;
      })
      .def_property_readonly("frame_names", [](const TrackSet& s) {
        std::vector<std::string> names;
        for (const FrameInfo& f : s.tracks.frame_infos()) names.push_back(f.name);
        return names;
      })
      .def_property_readonly("track_labels", [](const TrackSet& s) { return s.tracks.track_labels(); })
      .def_property_readonly("validation_notes", [](const TrackSet& s) { return s.validation.notes; })
      .def("measurement_matrix", [](const TrackSet& s) { return MeasurementMatrix(s.tracks); })
      .def("__repr__", [](const TrackSet& s) {
        std::ostringstream m;
        m << "<psfm.Tracks " << s.tracks.num_frames() << " frames, " << s.tracks.num_tracks() << " tracks, "
          << s.tracks.num_observations() << " observations (" << std::fixed << std::setprecision(1)
          << 100.0 * s.tracks.missing_fraction() << " % missing) from '" << s.source << "' (" << s.format
          << ")>";
        return m.str();
      });

  m.def("read_tracks", &ReadTracks, py::arg("path"), py::arg("format") = "auto",
        py::arg("drop_invalid") = false, py::arg("min_track_length") = 2,
        py::arg("matches") = "verified", py::arg("track_conflicts") = "split");
  m.def("read_cameras", [](const std::string& path) { return CamerasArray(Take(io::ReadCameras(path))); },
        py::arg("path"));
  m.def("track_formats", [] { return io::TrackFormatNames(); });
  m.def("_outliers_expected", &OutliersExpectedIn, py::arg("format"));

  py::class_<ReconstructionOptions> options(m, "ReconstructionOptions",
                                            "Options of psfm.reconstruct (pipeline/reconstruct.h).");
  options.def(py::init<>())
      .def_readwrite("method", &ReconstructionOptions::method)
      .def_readwrite("initialization", &ReconstructionOptions::initialization)
      .def_readwrite("distortion", &ReconstructionOptions::distortion)
      .def_property(
          "iterations",
          [](const ReconstructionOptions& o) -> py::object {
            return o.max_iterations < 0 ? py::object(py::none()) : py::object(py::int_(o.max_iterations));
          },
          [](ReconstructionOptions& o, const py::object& v) {
            o.max_iterations = v.is_none() ? -1 : v.cast<int>();
          })
      .def_readwrite("threads", &ReconstructionOptions::num_threads)
      .def_readwrite("seed", &ReconstructionOptions::seed)
      .def_readwrite("metric", &ReconstructionOptions::metric)
      .def_readwrite("deterministic", &ReconstructionOptions::deterministic)
      .def_property(
          "remove_outliers", [](const ReconstructionOptions& o) { return o.outliers.remove; },
          [](ReconstructionOptions& o, bool v) { o.outliers.remove = v; })
      .def_property(
          "outlier_threshold", [](const ReconstructionOptions& o) { return o.outliers.threshold_px; },
          [](ReconstructionOptions& o, double v) { o.outliers.threshold_px = v; })
      .def_property(
          "loss_scale", [](const ReconstructionOptions& o) { return o.bundle_adjustment.loss_scale_px; },
          [](ReconstructionOptions& o, double v) { o.bundle_adjustment.loss_scale_px = v; })
      .def_property(
          "metric_loss_scale",
          [](const ReconstructionOptions& o) { return o.metric_upgrade.loss_scale_px; },
          [](ReconstructionOptions& o, double v) { o.metric_upgrade.loss_scale_px = v; })
      .def("check", [](const ReconstructionOptions& o) {
        std::string why;
        if (!o.Check(&why)) throw py::value_error(why);
      })
      .def("__repr__", &OptionsRepr);
  EnumProperty<Gauge>(
      options, "gauge", [](const ReconstructionOptions& o) { return o.bundle_adjustment.gauge; },
      [](ReconstructionOptions& o, Gauge g) { o.bundle_adjustment.gauge = g; },
      "bundle adjustment gauge");
  EnumProperty<OrthoChart>(
      options, "ortho_chart",
      [](const ReconstructionOptions& o) { return o.bundle_adjustment.ortho_chart; },
      [](ReconstructionOptions& o, OrthoChart c) { o.bundle_adjustment.ortho_chart = c; },
      "charts of the ortho gauge");
  EnumProperty<RobustLoss>(
      options, "loss", [](const ReconstructionOptions& o) { return o.bundle_adjustment.loss; },
      [](ReconstructionOptions& o, RobustLoss l) { o.bundle_adjustment.loss = l; },
      "bundle adjustment robust loss");
  EnumProperty<BundleLinearSolver>(
      options, "linear_solver",
      [](const ReconstructionOptions& o) { return o.bundle_adjustment.linear_solver; },
      [](ReconstructionOptions& o, BundleLinearSolver s) { o.bundle_adjustment.linear_solver = s; },
      "bundle adjustment linear solver");
  EnumProperty<IterativePreconditioner>(
      options, "preconditioner",
      [](const ReconstructionOptions& o) { return o.bundle_adjustment.iterative_preconditioner; },
      [](ReconstructionOptions& o, IterativePreconditioner p) {
        o.bundle_adjustment.iterative_preconditioner = p;
      }, "iterative_schur's preconditioner");
  EnumProperty<FocalLengthModel>(
      options, "focal_length",
      [](const ReconstructionOptions& o) { return o.metric_upgrade.focal_length; },
      [](ReconstructionOptions& o, FocalLengthModel f) { o.metric_upgrade.focal_length = f; },
      "focal length model of the metric upgrade");
  EnumProperty<RobustLoss>(
      options, "metric_loss", [](const ReconstructionOptions& o) { return o.metric_upgrade.loss; },
      [](ReconstructionOptions& o, RobustLoss l) { o.metric_upgrade.loss = l; },
      "robust loss of the metric bundle adjustment");
  EnumProperty<MotionModel>(
      options, "motion", [](const ReconstructionOptions& o) { return o.motion; },
      [](ReconstructionOptions& o, MotionModel m) { o.motion = m; },
      "how the cameras move (turntable: one axis, fixed intrinsics)");
  EnumProperty<InitialDepths>(
      options, "initial_depths", [](const ReconstructionOptions& o) { return o.initial_depths; },
      [](ReconstructionOptions& o, InitialDepths d) { o.initial_depths = d; },
      "starting depths of the factorization methods");

  py::class_<RunResult>(m, "_RunResult")
      .def_readonly("summary", &RunResult::summary)
      .def_readonly("cameras", &RunResult::cameras)
      .def_readonly("points", &RunResult::points)
      .def_readonly("report_json", &RunResult::report_json)
      .def_readonly("is_metric", &RunResult::is_metric)
      .def_readonly("K", &RunResult::K)
      .def_readonly("R", &RunResult::R)
      .def_readonly("t", &RunResult::t)
      .def_readonly("removed_observations", &RunResult::removed_observations)
      .def_readonly("lenses", &RunResult::lenses);
  py::class_<OutputsWritten>(m, "OutputsWritten",
                             "The files Reconstruction.write_outputs wrote (None: not written).")
      .def_readonly("report", &OutputsWritten::report)
      .def_property_readonly("cameras", [](const OutputsWritten& w) { return PathOrNone(w.cameras); })
      .def_property_readonly("points", [](const OutputsWritten& w) { return PathOrNone(w.points); })
      .def_property_readonly("distortion", [](const OutputsWritten& w) { return PathOrNone(w.distortion); })
      .def_property_readonly("outliers", [](const OutputsWritten& w) { return PathOrNone(w.outliers); })
      .def_readonly("pictures", &OutputsWritten::pictures)
      .def_property_readonly("colmap", [](const OutputsWritten& w) { return PathOrNone(w.colmap_dir); })
      .def_property_readonly("points_written", [](const OutputsWritten& w) { return w.ply.written; })
      .def_property_readonly("points_skipped", [](const OutputsWritten& w) { return w.ply.skipped; },
                             "points at infinity, left out of points.ply")
      .def_readonly("warnings", &OutputsWritten::warnings, "what writing added (the COLMAP model's)")
      .def("brief_report", &OutputsWritten::BriefReport)
      .def("__repr__", [](const OutputsWritten& w) { return "<psfm.OutputsWritten " + w.BriefReport() + ">"; });
  m.def("_write_outputs", &WriteOutputs, py::arg("run"), py::arg("out_dir"), py::arg("report_path") = "",
        py::arg("colmap_dir") = "");
  m.def("_run", &Run, py::arg("tracks"), py::arg("options"), py::arg("callback") = py::none());
}
