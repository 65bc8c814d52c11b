#include "cli.h"

#include <array>
#include <filesystem>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>

#include "args.h"
#include "ground_truth_option.h"
#include "interrupt.h"
#include "progress.h"
#include "psfm/core/track_filter.h"
#include "psfm/core/validation.h"
#include "psfm/io/cameras_format.h"
#include "psfm/io/lens_format.h"
#include "psfm/io/colmap_writer.h"
#include "psfm/io/json.h"
#include "psfm/io/number_format.h"
#include "psfm/io/ply_writer.h"
#include "psfm/io/text_input.h"
#include "psfm/io/track_io.h"
#include "psfm/presentation/pictures.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/presentation/report.h"

namespace psfm::cli {
namespace {

constexpr const char* kTopUsage =
    "usage: psfm <command> [options]\n"
    "\n"
    "commands:\n"
    "  info INPUT          read and validate a track file, print what it holds\n"
    "  reconstruct [INPUT] projective reconstruction (the bundled sample without INPUT)\n"
    "  track INPUT         a folder of images or a video -> point tracks (OpenCV front end)\n"
    "\n"
    "`psfm <command> --help` describes each command.\n";

// What reading and validating an input produced.
struct LoadedInput {
  RawTracks raw;
  Tracks tracks;
  ValidationSummary validation;
};

// Options every subcommand that reads tracks shares.
struct InputOptions {
  std::string format = "auto";
  bool drop_invalid = false;
  int min_track_length = 2;
  // reconstruct: frames too weak to resect go (warning dropped_frames), so
  // that they do not stop the rest; info only reports them.
  bool drop_weak_frames = false;
  // colmap-db: which matches make the tracks, and what a conflict does.
  std::string matches = "verified";
  std::string track_conflicts = "split";

  void Register(ArgParser* parser) {
    parser->AddString("format", &format, "F",
                      "input format: " + io::TrackFormatNames() + " (default auto)");
    parser->AddString("matches", &matches, "M",
                      "colmap-db: verified (two_view_geometries' inliers) or raw (every "
                      "match; default verified)");
    parser->AddString("track-conflicts", &track_conflicts, "C",
                      "colmap-db: a track that reaches two keypoints of one image is split "
                      "(its strongest image pairs joined first) or dropped (default split)");
    parser->AddFlag("drop-invalid", &drop_invalid,
                    "drop non-finite and duplicate observations (counted) instead of failing");
    parser->AddInt("min-track-length", &min_track_length, "K",
                   "drop tracks seen in fewer than K frames (default 2)");
  }
};

std::optional<LoadedInput> Load(const std::string& path, const InputOptions& options,
                                std::ostream& err, int* exit_code) {
  io::TrackFormat format;
  if (!io::ParseTrackFormat(options.format, &format)) {
    err << "psfm: unknown format '" << options.format << "' (formats: " << io::TrackFormatNames()
        << ")\n";
    *exit_code = kExitUsage;
    return std::nullopt;
  }
  io::TrackReadOptions read_options;
  if (!io::ParseColmapMatches(options.matches, &read_options.colmap_database.matches) ||
      !io::ParseColmapConflicts(options.track_conflicts,
                                &read_options.colmap_database.conflicts)) {
    err << "psfm: --matches takes verified or raw, --track-conflicts split or drop\n";
    *exit_code = kExitUsage;
    return std::nullopt;
  }
  ValidationOptions validation;
  validation.min_track_length = options.min_track_length;
  validation.drop_weak_frames = options.drop_weak_frames;
  if (options.drop_invalid) {
    validation.nonfinite = ValidationOptions::Policy::kDrop;
    validation.duplicates = ValidationOptions::Policy::kDrop;
  }
  std::string why;
  if (!validation.Check(&why)) {
    err << "psfm: " << why << "\n";
    *exit_code = kExitUsage;
    return std::nullopt;
  }
  Result<RawTracks> raw = io::ReadRawTracks(path, format, read_options);
  if (!raw.ok()) {
    err << "psfm: " << raw.status().message() << "\n";
    *exit_code = kExitFailure;
    return std::nullopt;
  }
  LoadedInput loaded;
  Result<Tracks> tracks = ValidateTracks(*raw, validation, &loaded.validation);
  if (!tracks.ok()) {
    err << "psfm: " << tracks.status().message() << "\n";
    *exit_code = kExitFailure;
    return std::nullopt;
  }
  loaded.raw = std::move(raw).value();
  loaded.tracks = std::move(tracks).value();
  return loaded;
}

// outliers.txt: every observation --remove-outliers took out, by the labels
// of the input, so that a script can look them up in its own track file.
Status WriteRemovedObservations(const std::string& path, const Tracks& tracks,
                                const std::vector<std::int64_t>& removed) {
  std::string text =
      "# observations psfm reconstruct --remove-outliers removed (report.json's outliers)\n"
      "# FRAME_LABEL TRACK_LABEL X Y\n";
  for (std::int64_t k : removed) {
    const Observation& o = tracks.observation(k);
    text += std::to_string(tracks.frame_info(o.frame).label) + " " +
            std::to_string(tracks.track_label(o.track)) + " " + io::FormatDouble(o.x) + " " +
            io::FormatDouble(o.y) + "\n";
  }
  return io::WriteStringToFile(path, text);
}

std::string Percent(double fraction) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << 100.0 * fraction << " %";
  return out.str();
}

}  // namespace

std::string DefaultSamplePath() {
  const std::string relative = "oxford_merton1/merton_1.measurements.txt";
  if (const char* dir = std::getenv("PSFM_DATA_DIR")) return std::string(dir) + "/" + relative;
  const std::string in_source = std::string(PSFM_SOURCE_DIR) + "/data/" + relative;
  if (io::FileExists(in_source)) return in_source;
  return std::string(PSFM_INSTALL_DATADIR) + "/" + relative;
}

int Main(int argc, char** argv, std::ostream& out, std::ostream& err) {
  return Run(std::vector<std::string>(argv + 1, argv + argc), out, err);
}

int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.empty()) {
    err << kTopUsage;
    return kExitUsage;
  }
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (command == "info") return RunInfo(rest, out, err);
  if (command == "reconstruct") return RunReconstruct(rest, out, err);
  if (command == "track") return RunTrack(rest, out, err);
  if (command == "-h" || command == "--help" || command == "help") {
    out << kTopUsage;
    return kExitOk;
  }
  err << "psfm: unknown command '" << command << "'\n" << kTopUsage;
  return kExitUsage;
}

int RunInfo(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  ArgParser parser("info", "INPUT [--format F] [--json]");
  InputOptions input_options;
  input_options.Register(&parser);
  bool json = false;
  parser.AddFlag("json", &json, "print the report's `input` object as JSON");
  std::vector<std::string> positional;
  bool help = false;
  std::string error;
  if (!parser.Parse(args, &positional, &help, &error)) {
    err << "psfm info: " << error << "\n" << parser.Usage();
    return kExitUsage;
  }
  if (help) {
    out << parser.Usage();
    return kExitOk;
  }
  if (positional.size() != 1) {
    err << "psfm info: expected one INPUT\n" << parser.Usage();
    return kExitUsage;
  }
  int code = kExitOk;
  std::optional<LoadedInput> loaded = Load(positional[0], input_options, err, &code);
  if (!loaded) return code;
  const io::Json input =
      MakeInputReport(loaded->tracks, loaded->validation, positional[0], loaded->raw.format);
  if (json) {
    out << input.Dump(2) << "\n";
    return kExitOk;
  }
  const Tracks& t = loaded->tracks;
  const ValidationSummary& v = loaded->validation;
  out << positional[0] << " (" << loaded->raw.format << ")\n";
  out << "  frames        " << t.num_frames() << "\n";
  out << "  tracks        " << t.num_tracks() << "\n";
  out << "  observations  " << t.num_observations() << "\n";
  out << "  missing       " << Percent(t.missing_fraction()) << "\n";
  out << "  ground truth  " << (loaded->raw.ground_truth.has_cameras() ? "cameras" : "")
      << (loaded->raw.ground_truth.has_cameras() && loaded->raw.ground_truth.has_points() ? ", " : "")
      << (loaded->raw.ground_truth.has_points() ? "points" : "")
      << (!loaded->raw.ground_truth.has_cameras() && !loaded->raw.ground_truth.has_points() ? "none" : "")
      << "\n";
  out << "  read          " << v.input_observations << " observations of " << v.input_tracks
      << " tracks in " << v.input_frames << " frames\n";
  out << "  dropped       " << v.dropped_observations << " observations (" << v.nonfinite_observations
      << " non-finite, " << v.duplicate_observations << " duplicate), " << v.dropped_tracks
      << " tracks shorter than " << input_options.min_track_length << " frames, " << v.dropped_frames
      << " frames\n";
  if (!v.reader_counts.empty()) {
    out << "  reader       ";
    for (const auto& [name, count] : v.reader_counts) out << " " << name << " " << count;
    out << "\n";
  }
  if (!v.weak_frames.empty()) {
    out << "  weak frames   ";
    for (FrameIndex f : v.weak_frames) out << t.frame_info(f).label << " ";
    out << "(too few points to resect)\n";
  }
  out << "  track lengths\n";
  std::map<int, int> lengths;
  for (TrackIndex j = 0; j < t.num_tracks(); ++j) ++lengths[t.track_length(j)];
  int widest = 1;
  for (const auto& [length, count] : lengths) widest = std::max(widest, count);
  for (const auto& [length, count] : lengths) {
    const int bar = std::max(1, 40 * count / widest);
    out << "    " << std::setw(5) << length << "  " << std::setw(7) << count << "  "
        << std::string(static_cast<std::size_t>(bar), '#') << "\n";
  }
  for (const std::string& note : v.notes) out << "  note: " << note << "\n";
  return kExitOk;
}

int RunReconstruct(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  ArgParser parser("reconstruct",
                   "[INPUT] [--format F] [--method M] [--iterations N] [--threads N] [--out DIR] "
                   "[--report FILE] [--quiet|--verbose]");
  InputOptions input_options;
  input_options.drop_weak_frames = true;
  input_options.Register(&parser);
  ReconstructionOptions options;
  std::string out_dir = "psfm-out", report_path;
  bool quiet = false, verbose = false;
  std::string methods;
  for (const std::string& m : ReconstructionOptions::Methods()) methods += (methods.empty() ? "" : ", ") + m;
  parser.AddString("method", &options.method, "M", "reconstruction method: " + methods + " (default auto: the best route for the data, ending in bundle adjustment; affine, sturm-triggs and factorization need complete tracks)");
  parser.AddInt("iterations", &options.max_iterations, "N", "iteration cap of the iterative stages");
  parser.AddString("init", &options.initialization, "I",
                   "start of the bilinear method and of bundle adjustment: auto (default: sequential "
                   "for video-like sequences, else incremental), incremental, sequential, "
                   "blockwise, two-view or random (with --seed)");
  parser.AddInt("segment-frames", &options.sequential.segment_frames, "N",
                "frames per segment of --init sequential (default 0: the tracks' median "
                "length, 8 to 20)");
  int seed = 1;
  parser.AddInt("seed", &seed, "S", "seed of --init random (default 1)");
  std::string gauge = ToString(options.bundle_adjustment.gauge);
  parser.AddString("gauge", &gauge, "G",
                   "bundle adjustment gauge: ortho (default, Bartoli's minimal parameters), free, "
                   "normalized or parfree");
  std::string ortho_chart = ToString(options.bundle_adjustment.ortho_chart);
  parser.AddString("ortho-chart", &ortho_chart, "C",
                   "charts of the ortho gauge: affine (default; held entries, the fastest), "
                   "smooth (manifolds) or paper (Bartoli's rotation updates; more iterations "
                   "near equal singular values); same parameters and result frame");
  std::string loss = ToString(options.bundle_adjustment.loss);
  parser.AddString("loss", &loss, "L", "bundle adjustment robust loss: none (default), huber or cauchy");
  parser.AddDouble("loss-scale", &options.bundle_adjustment.loss_scale_px, "PX",
                   "scale of the robust loss, pixels of reprojection error (default 1)");
  parser.AddString("distortion", &options.distortion, "M",
                   "radial lens distortion fitted by bundle adjustment: auto (default: when the "
                   "input describes its lenses, per-camera if its camera ids group the frames "
                   "(COLMAP), else per-frame (BAL); none otherwise), none, shared (one k1, k2 for "
                   "every frame), per-frame or per-camera; written to DIR/distortion.txt and "
                   "report.json's distortion");
  parser.AddFlag("remove-outliers", &options.outliers.remove,
                 "find gross outliers (wrong matches, jumping tracks) from a robust fit "
                 "(--loss, cauchy when none), remove them and refine on the rest; report.json's "
                 "outliers says what went (the default for colmap-db input)");
  bool keep_outliers = false;
  parser.AddFlag("keep-outliers", &keep_outliers,
                 "keep every observation, also for input that removes outliers by default "
                 "(colmap-db)");
  parser.AddDouble("outlier-threshold", &options.outliers.threshold_px, "PX",
                   "with --remove-outliers: reprojection error above which an observation is an "
                   "outlier (default 0: 4 times the noise level estimated from the errors, at "
                   "least 1 px)");
  std::string linear_solver = ToString(options.bundle_adjustment.linear_solver);
  parser.AddString("linear-solver", &linear_solver, "S",
                   "bundle adjustment linear solver: auto (default: by the problem's size and "
                   "visibility), dense_schur, sparse_schur or iterative_schur");
  std::string preconditioner = ToString(options.bundle_adjustment.iterative_preconditioner);
  parser.AddString("preconditioner", &preconditioner, "P",
                   "preconditioner of --linear-solver iterative_schur: gauge_coarse (default; "
                   "psfm's own loop, block Jacobi plus the gauge directions as a coarse space), "
                   "jacobi or schur_jacobi (Ceres' ITERATIVE_SCHUR)");
  int drop_last = 0;
  parser.AddInt("drop-last", &drop_last, "K",
                "drop the last K observations of every track (Mahamud 5.4), then tracks "
                "shorter than --min-track-length");
  std::string initial_depths = "unit";
  parser.AddString("initial-depths", &initial_depths, "D",
                   "starting depths of sturm-triggs and factorization: unit (default) or epipolar");
  parser.AddInt("threads", &options.num_threads, "N", "worker threads (default 1)");
  bool nondeterministic = false;
  parser.AddFlag("nondeterministic", &nondeterministic,
                 "let the Ceres stages use --threads too: faster on large problems, but their "
                 "results then differ in the last digits between runs and thread counts");
  parser.AddString("out", &out_dir, "DIR", "output folder (default ./psfm-out)");
  parser.AddString("report", &report_path, "FILE", "report path (default DIR/report.json)");
  std::string motion = ToString(options.motion);
  parser.AddString("motion", &motion, "M",
                   "how the cameras move: general (default) or turntable (one axis, fixed "
                   "intrinsics: one camera matrix and one angle per frame; report.json's turntable)");
  bool metric = false;
  parser.AddFlag("metric", &metric,
                 "upgrade the result to metric by self-calibration (zero skew, square pixels, "
                 "principal point near the image centre); cameras become K [R | t]");
  std::string focal_length = ToString(options.metric_upgrade.focal_length);
  parser.AddString("focal-length", &focal_length, "M",
                   "focal length model of --metric: auto (default: shared, or per camera when "
                   "the input's camera ids group the frames, unless the data say per frame), "
                   "shared, per-frame or per-camera (frames of one input camera id share one)");
  std::string metric_loss = ToString(options.metric_upgrade.loss);
  parser.AddString("metric-loss", &metric_loss, "L",
                   "robust loss of --metric's bundle adjustment: huber (default), cauchy or none");
  parser.AddDouble("metric-loss-scale", &options.metric_upgrade.loss_scale_px, "PX",
                   "its scale in pixels (default 0: 3 times the projective result's robust noise "
                   "estimate)");
  std::string image_size;
  parser.AddString("image-size", &image_size, "WxH",
                   "image size in pixels for --metric's principal-point prior, when the input "
                   "does not carry it (default: the extent of each frame's points)");
  std::string ground_truth, ground_truth_points, colmap_dir;
  parser.AddString("ground-truth", &ground_truth, "CAMERAS",
                   "evaluate against true cameras (one 3x4 matrix per frame): report.json's "
                   "ground_truth");
  parser.AddString("ground-truth-points", &ground_truth_points, "POINTS",
                   "with --ground-truth: true points, one X Y Z line per track, in track order");
  parser.AddString("colmap", &colmap_dir, "DIR",
                   "also write a COLMAP text model of the metric result into DIR (implies "
                   "--metric)");
  parser.AddFlag("quiet", &quiet, "print only errors");
  parser.AddFlag("verbose", &verbose, "print one line per iteration");
  std::vector<std::string> positional;
  bool help = false;
  std::string error;
  if (!parser.Parse(args, &positional, &help, &error)) {
    err << "psfm reconstruct: " << error << "\n" << parser.Usage();
    return kExitUsage;
  }
  if (help) {
    out << parser.Usage();
    return kExitOk;
  }
  if (positional.size() > 1 || (quiet && verbose)) {
    err << "psfm reconstruct: expected at most one INPUT and not both --quiet and --verbose\n"
        << parser.Usage();
    return kExitUsage;
  }
  if (!ParseInitialDepths(initial_depths, &options.initial_depths) ||
      options.initial_depths == InitialDepths::kGiven) {
    err << "psfm reconstruct: --initial-depths must be unit or epipolar, not '" << initial_depths
        << "'\n";
    return kExitUsage;
  }
  if (seed < 0) {
    err << "psfm reconstruct: --seed must be >= 0\n";
    return kExitUsage;
  }
  options.seed = static_cast<std::uint64_t>(seed);
  // The enum options, each by its table (core/enum_names.h), in this order.
  auto enum_option = [&](const char* flag, const std::string& value, auto* out) {
    return ParseEnumOption("reconstruct", flag, value, out, err);
  };
  if (!enum_option("gauge", gauge, &options.bundle_adjustment.gauge) ||
      !enum_option("ortho-chart", ortho_chart, &options.bundle_adjustment.ortho_chart) ||
      !enum_option("loss", loss, &options.bundle_adjustment.loss) ||
      !enum_option("linear-solver", linear_solver, &options.bundle_adjustment.linear_solver) ||
      !enum_option("preconditioner", preconditioner, &options.bundle_adjustment.iterative_preconditioner) ||
      !enum_option("metric-loss", metric_loss, &options.metric_upgrade.loss) ||
      !enum_option("motion", motion, &options.motion) ||
      !enum_option("focal-length", focal_length, &options.metric_upgrade.focal_length)) {
    return kExitUsage;
  }
  std::array<int, 2> size = {0, 0};
  if (!image_size.empty()) {
    char x = 0;
    std::istringstream in(image_size);
    if (!(in >> size[0] >> x >> size[1]) || x != 'x' || size[0] <= 0 || size[1] <= 0 ||
        !in.eof()) {
      err << "psfm reconstruct: --image-size must be WxH with positive integers, not '"
          << image_size << "'\n";
      return kExitUsage;
    }
  }
  if (!ground_truth_points.empty() && ground_truth.empty()) {
    err << "psfm reconstruct: --ground-truth-points needs --ground-truth CAMERAS\n";
    return kExitUsage;
  }
  options.metric = metric || !colmap_dir.empty();
  options.deterministic = !nondeterministic;
  if (!options.Check(&error)) {
    err << "psfm reconstruct: " << error << "\n";
    return kExitUsage;
  }
  const std::string input_path = positional.empty() ? DefaultSamplePath() : positional[0];
  int code = kExitOk;
  std::optional<LoadedInput> loaded = Load(input_path, input_options, err, &code);
  if (!loaded) return code;
  if (keep_outliers && options.outliers.remove) {
    err << "psfm reconstruct: --keep-outliers and --remove-outliers contradict each other\n";
    return kExitUsage;
  }
  if (!keep_outliers && OutliersExpectedIn(loaded->raw.format)) options.outliers.remove = true;
  if (drop_last != 0) {
    TrackFilterOptions filter;
    filter.drop_last_observations = drop_last;
    filter.min_track_length = input_options.min_track_length;
    if (!filter.Check(&error)) {
      err << "psfm reconstruct: --drop-last must be >= 0\n";
      return kExitUsage;
    }
    TrackFilterSummary filtered;
    loaded->tracks = FilterTracks(loaded->tracks, filter, &filtered);
    loaded->validation.dropped_observations += filtered.dropped_observations;
    loaded->validation.dropped_tracks += filtered.dropped_tracks;
    loaded->validation.notes.push_back("--drop-last " + std::to_string(drop_last) + ": " +
                                       filtered.BriefReport());
  }
  if (size[0] > 0) {
    options.metric_upgrade.image_sizes.assign(static_cast<std::size_t>(loaded->tracks.num_frames()),
                                              size);
  }
  std::optional<GroundTruthInput> truth;
  if (!ground_truth.empty()) {
    Result<GroundTruthInput> read =
        LoadGroundTruth(ground_truth, ground_truth_points, loaded->tracks, loaded->validation);
    if (!read.ok()) {
      err << "psfm: " << read.status().message() << "\n";
      return kExitFailure;
    }
    truth = std::move(*read);
  }
  if (!quiet) {
    out << "psfm reconstruct " << input_path << ": " << loaded->tracks.num_frames() << " frames, "
        << loaded->tracks.num_tracks() << " tracks, " << loaded->tracks.num_observations()
        << " observations (" << Percent(loaded->tracks.missing_fraction()) << " missing)\n";
  }

  Progress progress(out,
                    quiet ? ProgressMode::kQuiet
                          : verbose ? ProgressMode::kVerbose : ProgressMode::kLiveLine,
                    IsTerminal(out));
  std::string stage_name;
  options.on_stage_start = [&](const std::string& stage, const std::string& method) {
    stage_name = stage + " (" + method + ")";
    progress.StageStarted(stage, method);
  };
  // Ctrl-C: the running stage stops at its next iteration with its best
  // iterate, the stages after it are skipped, and everything is written.
  InterruptGuard interrupt;
  options.callback = [&](const IterationRecord& r) {
    progress.Iteration(r);
    return interrupt.requested() ? CallbackReturn::kStop : CallbackReturn::kContinue;
  };
  Reconstruction reconstruction;
  ReconstructionSummary summary = Reconstruct(options, loaded->tracks, &reconstruction);
  progress.Finish();
  if (interrupt.requested()) {
    summary.warnings.push_back(
        {"interrupted", "stopped by Ctrl-C during " + stage_name +
                            ": the result is that stage's best iterate, later stages did not run"});
  }

  // The tracks the result was fitted to: without the outliers it removed.
  Tracks fitted_tracks;
  if (!reconstruction.removed_observations.empty()) {
    std::vector<std::int64_t> removed = reconstruction.removed_observations;
    fitted_tracks = RemoveObservations(loaded->tracks, &removed);
  }
  const Tracks& fitted = reconstruction.removed_observations.empty() ? loaded->tracks : fitted_tracks;

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    err << "psfm: " << out_dir << ": cannot create the output folder: " << ec.message() << "\n";
    return kExitFailure;
  }
  if (report_path.empty()) report_path = (std::filesystem::path(out_dir) / "report.json").string();
  const io::Json input =
      MakeInputReport(loaded->tracks, loaded->validation, input_path, loaded->raw.format);
  std::optional<io::Json> ground_truth_json;
  if (truth && summary.success) {
    ground_truth_json = EvaluateGroundTruth(*truth, reconstruction, loaded->tracks, &summary.warnings);
  }
  std::string colmap_note;
  if (!colmap_dir.empty() && summary.success) {
    if (!reconstruction.is_metric) {
      summary.warnings.push_back({"colmap_not_written",
                                  "the metric upgrade did not succeed, so no COLMAP model was "
                                  "written to " + colmap_dir});
    } else {
      std::vector<Mat3> K, R;
      std::vector<Vec3> t;
      for (const MetricCamera& c : reconstruction.metric.cameras) {
        K.push_back(c.K);
        R.push_back(c.R);
        t.push_back(c.t);
      }
      io::ColmapWriteSummary written;
      if (Status s = io::WriteColmapModel(
              colmap_dir, fitted, K, R, t, reconstruction.metric.points, &written,
              reconstruction.lenses.empty() ? nullptr : &reconstruction.lenses);
          !s.ok()) {
        err << "psfm: " << s.message() << "\n";
        return kExitFailure;
      }
      colmap_note = colmap_dir + " (COLMAP model: " + std::to_string(written.images) + " images, " +
                    std::to_string(written.points) + " points)";
      if (written.max_lens_mismatch_px > 0.1) {
        summary.warnings.push_back(
            {"colmap_lens_approximated",
             "COLMAP's RADIAL model has one focal length and its distortion about the principal "
             "point: the cameras written to " + colmap_dir + " place the observations up to " +
                 std::to_string(written.max_lens_mismatch_px) +
                 " px from where psfm's lenses (about the image centre) put them"});
      }
      if (written.max_relative_skew > 0) {
        summary.warnings.push_back(
            {"colmap_skew_dropped", "COLMAP's camera models have no skew: a relative skew of up to " +
                                        std::to_string(written.max_relative_skew) +
                                        " was left out of " + colmap_dir});
      }
    }
  }
  io::Json report = MakeReport(input, loaded->validation, summary, &reconstruction);
  if (ground_truth_json) report["ground_truth"] = *ground_truth_json;
  if (Status s = io::WriteStringToFile(report_path, report.Dump(2) + "\n"); !s.ok()) {
    err << "psfm: " << s.message() << "\n";
    return kExitFailure;
  }
  if (!summary.success) {
    err << "psfm: reconstruction failed: " << summary.message << "\n";
    return kExitFailure;
  }
  std::vector<std::string> pictures;
  if (Status s = WriteReconstructionPictures(out_dir, fitted, summary, reconstruction,
                                             &pictures);
      !s.ok()) {
    err << "psfm: " << s.message() << "\n";
    return kExitFailure;
  }
  const std::string cameras_path = (std::filesystem::path(out_dir) / "cameras.txt").string();
  const std::string points_path = (std::filesystem::path(out_dir) / "points.ply").string();
  if (Status s = io::WriteCameras(cameras_path, reconstruction.cameras,
                                  reconstruction.is_metric
                                      ? "psfm metric cameras K [R | t], one 3x4 matrix per frame, "
                                        "pixels (K, R, t in report.json's metric.frames)"
                                      : reconstruction.is_turntable
                                      ? "psfm turntable cameras A G(angle), one 3x4 matrix per "
                                        "frame, pixels (A and the angles in report.json's turntable)"
                                      : "psfm projective cameras, one 3x4 matrix per frame, pixels");
      !s.ok()) {
    err << "psfm: " << s.message() << "\n";
    return kExitFailure;
  }
  const std::string distortion_path = (std::filesystem::path(out_dir) / "distortion.txt").string();
  if (!reconstruction.lenses.empty()) {
    std::vector<io::LensEntry> lenses;
    for (FrameIndex f = 0; f < loaded->tracks.num_frames(); ++f) {
      lenses.push_back({loaded->tracks.frame_info(f).label, reconstruction.lenses[f]});
    }
    const std::string how =
        summary.distortion.model == DistortionModel::kNone
            ? "the input's lenses, not fitted (--distortion none)"
            : std::string("fitted by bundle adjustment (--distortion ") +
                  ToString(summary.distortion.model) + ")";
    if (Status s = io::WriteLenses(distortion_path, lenses,
                                   "psfm lenses of " + input_path + ": " + how +
                                       "; cameras.txt projects to undistorted pixels, these "
                                       "lenses distort them into the input's");
        !s.ok()) {
      err << "psfm: " << s.message() << "\n";
      return kExitFailure;
    }
  }
  const std::string outliers_path = (std::filesystem::path(out_dir) / "outliers.txt").string();
  if (summary.has_outliers) {
    if (Status s = WriteRemovedObservations(outliers_path, loaded->tracks,
                                            reconstruction.removed_observations);
        !s.ok()) {
      err << "psfm: " << s.message() << "\n";
      return kExitFailure;
    }
  }
  io::PlyWriteSummary ply;
  io::PlyExtras ply_extras;
  if (reconstruction.is_metric) {
    ply_extras.comments.push_back(
        "metric reconstruction (self-calibrated): points and camera centres in a Euclidean "
        "frame, up to a similarity");
    for (const MetricCamera& c : reconstruction.metric.cameras) {
      ply_extras.camera_centres.push_back(c.Centre());
    }
  } else {
    ply_extras.comments.push_back(
        "projective reconstruction: the points are defined up to a 3D projective transformation "
        "(psfm reconstruct --metric gives a metric one)");
  }
  if (Status s = io::WritePly(points_path, reconstruction.points, loaded->tracks.track_labels(),
                              &ply, ply_extras);
      !s.ok()) {
    err << "psfm: " << s.message() << "\n";
    return kExitFailure;
  }
  if (!quiet) {
    for (const StageSummary& s : summary.stages) {
      out << "  " << s.name << " (" << s.method << "): " << ToString(s.termination) << ", "
          << s.iterations << " iterations, normalized cost " << s.stats.normalized_cost_px
          << " px, mean " << s.stats.mean_px << " px, max " << s.stats.max_px << " px, "
          << s.time_s << " s\n";
    }
    for (const Warning& w : ValidationWarnings(loaded->validation)) {
      out << "  warning [" << w.code << "]: " << w.message << "\n";
    }
    for (const Warning& w : summary.warnings) out << "  warning [" << w.code << "]: " << w.message << "\n";
    out << "  result: " << summary.BriefReport() << "\n";
    out << "  wrote " << report_path << ", " << cameras_path << ", " << points_path << " ("
        << ply.written << " points";
    if (ply.skipped) out << ", " << ply.skipped << " at infinity left out";
    out << ")";
    for (const std::string& picture : pictures) out << ", " << picture;
    if (!colmap_note.empty()) out << ", " << colmap_note;
    if (summary.has_outliers) out << ", " << outliers_path;
    if (!reconstruction.lenses.empty()) out << ", " << distortion_path;
    out << "\n";
    // A refusal is the warning printed above.
    if (summary.has_turntable && summary.turntable.success) {
      out << "  " << summary.turntable.BriefReport() << "\n";
    }
    if (summary.has_metric) {
      // Its first line: the warnings are printed with the others above.
      const std::string brief = summary.metric.BriefReport();
      out << "  metric: " << brief.substr(0, brief.find('\n')) << "\n";
    }
    if (ground_truth_json) {
      const io::Json& g = *ground_truth_json;
      if (g.contains("error")) {
        out << "  ground truth: " << g.at("error").as_string() << "\n";
      } else {
        // Errors that are not finite (a centre aligned to infinity) are null.
        auto percent = [&](const char* key) {
          const io::Json& v = g.at(key);
          return v.is_number() ? std::to_string(100 * v.as_number()) + " %" : std::string("not finite");
        };
        out << "  ground truth (" << g.at("alignment").as_string()
            << " alignment, relative to the scene's size): camera centres "
            << percent("camera_centre_error_rel");
        if (g.contains("point_error_rel")) out << ", points " << percent("point_error_rel");
        out << "\n";
      }
    }
  }
  return kExitOk;
}

}  // namespace psfm::cli
