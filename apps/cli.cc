#include "cli.h"

#include <array>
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
#include "psfm/io/json.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"
#include "psfm/io/track_io.h"
#include "psfm/pipeline/reconstruct.h"
#include "psfm/presentation/outputs.h"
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

// Options every subcommand that reads tracks shares; their defaults are the
// library's.
struct InputOptions {
  std::string format = ToString(io::TrackFormat::kAuto);
  bool drop_invalid = false;
  int min_track_length = ValidationOptions().min_track_length;
  // reconstruct: frames too weak to resect go (warning dropped_frames), so
  // that they do not stop the rest; info only reports them.
  bool drop_weak_frames = false;
  // colmap-db: which matches make the tracks, and what a conflict does.
  std::string matches = ToString(io::ColmapDatabaseOptions().matches);
  std::string track_conflicts = ToString(io::ColmapDatabaseOptions().conflicts);

  void Register(ArgParser* parser) {
    parser->AddString("format", &format, "F",
                      "input format: " + io::TrackFormatNames() + " (default " + format + ")");
    parser->AddString("matches", &matches, "M",
                      "colmap-db: verified (two_view_geometries' inliers) or raw (every "
                      "match; default " + matches + ")");
    parser->AddString("track-conflicts", &track_conflicts, "C",
                      "colmap-db: a track that reaches two keypoints of one image is split "
                      "(its strongest image pairs joined first) or dropped (default " +
                          track_conflicts + ")");
    parser->AddFlag("drop-invalid", &drop_invalid,
                    "drop non-finite and duplicate observations (counted) instead of failing");
    parser->AddInt("min-track-length", &min_track_length, "K",
                   "drop tracks seen in fewer than K frames", ArgParser::Default::kShown);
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
  if (std::optional<int> code = parser.ParseCommand(args, &positional, out, err)) return *code;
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

namespace {

// What `psfm reconstruct`'s command line asks for. The enum options stay the
// text given until ParseReconstructArgs checks them, each by its table.
struct ReconstructArgs {
  InputOptions input;
  ReconstructionOptions options;
  OutputOptions output;  // out_dir, report_path, colmap_dir from here; the rest from the input
  std::string input_path;
  bool quiet = false, verbose = false;
  bool keep_outliers = false, metric = false, nondeterministic = false;
  int seed = static_cast<int>(ReconstructionOptions().seed);
  int drop_last = 0;
  std::array<int, 2> image_size = {0, 0};
  std::string ground_truth, ground_truth_points;
  std::string gauge, ortho_chart, loss, linear_solver, preconditioner, initial_depths;
  std::string motion, focal_length, metric_loss, image_size_text;
};

// The route and its start. The Register functions add the options in the
// order --help lists them.
void RegisterRouteOptions(ArgParser* parser, ReconstructArgs* a) {
  ReconstructionOptions& o = a->options;
  std::string methods;
  for (const std::string& m : ReconstructionOptions::Methods()) methods += (methods.empty() ? "" : ", ") + m;
  parser->AddString("method", &o.method, "M", "reconstruction method: " + methods + " (default " + o.method + ": the best route for the data, ending in bundle adjustment; affine, sturm-triggs and factorization need complete tracks)");
  parser->AddInt("iterations", &o.max_iterations, "N", "iteration cap of the iterative stages");
  parser->AddString("init", &o.initialization, "I",
                    "start of the bilinear method and of bundle adjustment: " +
                        ChoicesHelp(ReconstructionOptions::Initializations(),
                                    o.initialization,
                                    {{"auto", "sequential for video-like sequences, else incremental", ": "},
                                     {"random", "with --seed"}}));
  const SequentialInitializationOptions& sequential = o.sequential;
  parser->AddInt("segment-frames", &o.sequential.segment_frames, "N",
                 "frames per segment of --init sequential (default " +
                     std::to_string(sequential.segment_frames) + ": the tracks' median length, " +
                     std::to_string(sequential.min_segment_frames) + " to " +
                     std::to_string(sequential.max_segment_frames) + ")");
  parser->AddInt("seed", &a->seed, "S", "seed of --init random", ArgParser::Default::kShown);
}

// Bundle adjustment, the lenses it fits and the outliers it removes.
void RegisterBundleAdjustmentOptions(ArgParser* parser, ReconstructArgs* a) {
  ReconstructionOptions& o = a->options;
  BundleAdjustmentOptions& ba = o.bundle_adjustment;
  a->gauge = ToString(ba.gauge);
  parser->AddString("gauge", &a->gauge, "G",
                    "bundle adjustment gauge: " +
                        EnumChoicesHelp(ba.gauge, {{"ortho", "Bartoli's minimal parameters", ", "}}));
  a->ortho_chart = ToString(ba.ortho_chart);
  parser->AddString("ortho-chart", &a->ortho_chart, "C",
                    "charts of the ortho gauge: " +
                        EnumChoicesHelp(ba.ortho_chart,
                                        {{"affine", "held entries, the fastest"},
                                         {"smooth", "manifolds"},
                                         {"paper", "Bartoli's rotation updates; more iterations "
                                                   "near equal singular values"}}) +
                        "; same parameters and result frame");
  a->loss = ToString(ba.loss);
  parser->AddString("loss", &a->loss, "L", "bundle adjustment robust loss: " + EnumChoicesHelp(ba.loss));
  parser->AddDouble("loss-scale", &ba.loss_scale_px, "PX",
                    "scale of the robust loss, pixels of reprojection error",
                    ArgParser::Default::kShown);
  std::vector<std::string> distortions = {"auto"};
  for (const std::string& name : EnumNames<DistortionModel>()) distortions.push_back(name);
  parser->AddString("distortion", &o.distortion, "M",
                    "radial lens distortion fitted by bundle adjustment: " +
                        ChoicesHelp(distortions, o.distortion,
                                    {{"auto",
                                      "when the input describes its lenses, per-camera if its "
                                      "camera ids group the frames (COLMAP), else per-frame "
                                      "(BAL); none otherwise",
                                      ": "},
                                     {"shared", "one k1, k2 for every frame"}}) +
                        "; written to DIR/distortion.txt and report.json's distortion");
  parser->AddFlag("remove-outliers", &o.outliers.remove,
                  "find gross outliers (wrong matches, jumping tracks) from a robust fit "
                  "(--loss, cauchy when none), remove them and refine on the rest; report.json's "
                  "outliers says what went (the default for colmap-db input)");
  parser->AddFlag("keep-outliers", &a->keep_outliers,
                  "keep every observation, also for input that removes outliers by default "
                  "(colmap-db)");
  const OutlierOptions& outliers = o.outliers;
  parser->AddDouble("outlier-threshold", &o.outliers.threshold_px, "PX",
                    "with --remove-outliers: reprojection error above which an observation is an "
                    "outlier (default " + io::FormatDouble(outliers.threshold_px) + ": " +
                        io::FormatDouble(outliers.sigma_multiple) +
                        " times the noise level estimated from the errors, at least " +
                        io::FormatDouble(outliers.min_threshold_px) + " px)");
  a->linear_solver = ToString(ba.linear_solver);
  parser->AddString("linear-solver", &a->linear_solver, "S",
                    "bundle adjustment linear solver: " +
                        EnumChoicesHelp(ba.linear_solver,
                                        {{"auto", "by the problem's size and visibility", ": "}}));
  a->preconditioner = ToString(ba.iterative_preconditioner);
  parser->AddString("preconditioner", &a->preconditioner, "P",
                    "preconditioner of --linear-solver iterative_schur: " +
                        EnumChoicesHelp(ba.iterative_preconditioner,
                                        {{"gauge_coarse", "psfm's own loop, block Jacobi plus the "
                                                          "gauge directions as a coarse space"},
                                         {"schur_jacobi", "Ceres' ITERATIVE_SCHUR"}}));
}

void RegisterRunOptions(ArgParser* parser, ReconstructArgs* a) {
  ReconstructionOptions& o = a->options;
  parser->AddInt("drop-last", &a->drop_last, "K",
                 "drop the last K observations of every track (Mahamud 5.4), then tracks "
                 "shorter than --min-track-length");
  // kGiven is the library's: depths a caller hands in, which a command line cannot.
  std::vector<std::string> depths;
  for (const std::string& name : EnumNames<InitialDepths>()) {
    if (name != ToString(InitialDepths::kGiven)) depths.push_back(name);
  }
  a->initial_depths = ToString(o.initial_depths);
  parser->AddString("initial-depths", &a->initial_depths, "D",
                    "starting depths of sturm-triggs and factorization: " +
                        ChoicesHelp(depths, a->initial_depths));
  parser->AddInt("threads", &o.num_threads, "N",
                 "worker threads", ArgParser::Default::kShown);
  parser->AddFlag("nondeterministic", &a->nondeterministic,
                  "let the Ceres stages use --threads too: faster on large problems, but their "
                  "results then differ in the last digits between runs and thread counts");
}

// Where the result goes, what it becomes (motion, metric) and what is shown.
void RegisterResultOptions(ArgParser* parser, ReconstructArgs* a) {
  ReconstructionOptions& o = a->options;
  parser->AddString("out", &a->output.out_dir, "DIR", "output folder (default ./" + a->output.out_dir + ")");
  parser->AddString("report", &a->output.report_path, "FILE", "report path (default DIR/report.json)");
  a->motion = ToString(o.motion);
  parser->AddString("motion", &a->motion, "M",
                    "how the cameras move: " +
                        EnumChoicesHelp(o.motion, {{"turntable", "one axis, fixed intrinsics: one "
                                                                 "camera matrix and one angle per "
                                                                 "frame; report.json's turntable"}}));
  parser->AddFlag("metric", &a->metric,
                  "upgrade the result to metric by self-calibration (zero skew, square pixels, "
                  "principal point near the image centre); cameras become K [R | t]");
  MetricUpgradeOptions& m = o.metric_upgrade;
  a->focal_length = ToString(m.focal_length);
  parser->AddString("focal-length", &a->focal_length, "M",
                    "focal length model of --metric: " +
                        EnumChoicesHelp(m.focal_length,
                                        {{"auto",
                                          "shared, or per camera when the input's camera ids "
                                          "group the frames, unless the data say per frame",
                                          ": "},
                                         {"per-camera", "frames of one input camera id share one"}}));
  a->metric_loss = ToString(m.loss);
  parser->AddString("metric-loss", &a->metric_loss, "L",
                    "robust loss of --metric's bundle adjustment: " + EnumChoicesHelp(m.loss));
  parser->AddDouble("metric-loss-scale", &m.loss_scale_px, "PX",
                    "its scale in pixels (default " + io::FormatDouble(m.loss_scale_px) + ": " +
                        io::FormatDouble(m.loss_sigma_multiple) +
                        " times the projective result's robust noise estimate)");
  parser->AddString("image-size", &a->image_size_text, "WxH",
                    "image size in pixels for --metric's principal-point prior, when the input "
                    "does not carry it (default: the extent of each frame's points)");
  parser->AddString("ground-truth", &a->ground_truth, "CAMERAS",
                    "evaluate against true cameras (one 3x4 matrix per frame): report.json's "
                    "ground_truth");
  parser->AddString("ground-truth-points", &a->ground_truth_points, "POINTS",
                    "with --ground-truth: true points, one X Y Z line per track, in track order");
  parser->AddString("colmap", &a->output.colmap_dir, "DIR",
                    "also write a COLMAP text model of the metric result into DIR (implies "
                    "--metric)");
  parser->AddFlag("quiet", &a->quiet, "print only errors");
  parser->AddFlag("verbose", &a->verbose, "print one line per iteration");
}

// The options that are text on the command line into the library's values,
// refusing what does not fit; an exit code when it refused.
std::optional<int> ApplyTypedOptions(ReconstructArgs* a, std::ostream& err) {
  ReconstructionOptions& o = a->options;
  if (!ParseInitialDepths(a->initial_depths, &o.initial_depths) ||
      o.initial_depths == InitialDepths::kGiven) {
    err << "psfm reconstruct: --initial-depths must be unit or epipolar, not '" << a->initial_depths
        << "'\n";
    return kExitUsage;
  }
  if (a->seed < 0) {
    err << "psfm reconstruct: --seed must be >= 0\n";
    return kExitUsage;
  }
  o.seed = static_cast<std::uint64_t>(a->seed);
  // The enum options, each by its table (core/enum_names.h), in this order.
  auto enum_option = [&](const char* flag, const std::string& value, auto* out) {
    return ParseEnumOption("reconstruct", flag, value, out, err);
  };
  BundleAdjustmentOptions& ba = o.bundle_adjustment;
  if (!enum_option("gauge", a->gauge, &ba.gauge) ||
      !enum_option("ortho-chart", a->ortho_chart, &ba.ortho_chart) ||
      !enum_option("loss", a->loss, &ba.loss) ||
      !enum_option("linear-solver", a->linear_solver, &ba.linear_solver) ||
      !enum_option("preconditioner", a->preconditioner, &ba.iterative_preconditioner) ||
      !enum_option("metric-loss", a->metric_loss, &o.metric_upgrade.loss) ||
      !enum_option("motion", a->motion, &o.motion) ||
      !enum_option("focal-length", a->focal_length, &o.metric_upgrade.focal_length)) {
    return kExitUsage;
  }
  if (!a->image_size_text.empty()) {
    char x = 0;
    std::array<int, 2>& size = a->image_size;
    std::istringstream in(a->image_size_text);
    if (!(in >> size[0] >> x >> size[1]) || x != 'x' || size[0] <= 0 || size[1] <= 0 ||
        !in.eof()) {
      err << "psfm reconstruct: --image-size must be WxH with positive integers, not '"
          << a->image_size_text << "'\n";
      return kExitUsage;
    }
  }
  if (!a->ground_truth_points.empty() && a->ground_truth.empty()) {
    err << "psfm reconstruct: --ground-truth-points needs --ground-truth CAMERAS\n";
    return kExitUsage;
  }
  o.metric = a->metric || !a->output.colmap_dir.empty();
  o.deterministic = !a->nondeterministic;
  std::string error;
  if (!o.Check(&error)) {
    err << "psfm reconstruct: " << error << "\n";
    return kExitUsage;
  }
  return std::nullopt;
}

// An exit code when there is nothing to run: --help, or a usage error.
std::optional<int> ParseReconstructArgs(const std::vector<std::string>& args, std::ostream& out,
                                        std::ostream& err, ReconstructArgs* a) {
  ArgParser parser("reconstruct",
                   "[INPUT] [--format F] [--method M] [--iterations N] [--threads N] [--out DIR] "
                   "[--report FILE] [--quiet|--verbose]");
  a->input.drop_weak_frames = true;
  a->input.Register(&parser);
  RegisterRouteOptions(&parser, a);
  RegisterBundleAdjustmentOptions(&parser, a);
  RegisterRunOptions(&parser, a);
  RegisterResultOptions(&parser, a);
  std::vector<std::string> positional;
  if (std::optional<int> code = parser.ParseCommand(args, &positional, out, err)) return *code;
  if (positional.size() > 1 || (a->quiet && a->verbose)) {
    err << "psfm reconstruct: expected at most one INPUT and not both --quiet and --verbose\n"
        << parser.Usage();
    return kExitUsage;
  }
  a->input_path = positional.empty() ? DefaultSamplePath() : positional[0];
  return ApplyTypedOptions(a, err);
}

// The input as the run takes it: read, validated, shortened by --drop-last,
// and what the format and the options imply for the run; with the ground
// truth, checked against it before anything runs.
std::optional<LoadedInput> LoadReconstructInput(ReconstructArgs* a,
                                                std::optional<GroundTruthInput>* truth,
                                                std::ostream& err, int* exit_code) {
  std::optional<LoadedInput> loaded = Load(a->input_path, a->input, err, exit_code);
  if (!loaded) return std::nullopt;
  ReconstructionOptions& o = a->options;
  if (a->keep_outliers && o.outliers.remove) {
    err << "psfm reconstruct: --keep-outliers and --remove-outliers contradict each other\n";
    *exit_code = kExitUsage;
    return std::nullopt;
  }
  if (!a->keep_outliers && OutliersExpectedIn(loaded->raw.format)) o.outliers.remove = true;
  if (a->drop_last != 0) {
    TrackFilterOptions filter;
    filter.drop_last_observations = a->drop_last;
    filter.min_track_length = a->input.min_track_length;
    std::string error;
    if (!filter.Check(&error)) {
      err << "psfm reconstruct: --drop-last must be >= 0\n";
      *exit_code = kExitUsage;
      return std::nullopt;
    }
    TrackFilterSummary filtered;
    loaded->tracks = FilterTracks(loaded->tracks, filter, &filtered);
    loaded->validation.dropped_observations += filtered.dropped_observations;
    loaded->validation.dropped_tracks += filtered.dropped_tracks;
    loaded->validation.notes.push_back("--drop-last " + std::to_string(a->drop_last) + ": " +
                                       filtered.BriefReport());
  }
  if (a->image_size[0] > 0) {
    o.metric_upgrade.image_sizes.assign(static_cast<std::size_t>(loaded->tracks.num_frames()),
                                        a->image_size);
  }
  if (!a->ground_truth.empty()) {
    Result<GroundTruthInput> read =
        LoadGroundTruth(a->ground_truth, a->ground_truth_points, loaded->tracks, loaded->validation);
    if (!read.ok()) {
      err << "psfm: " << read.status().message() << "\n";
      *exit_code = kExitFailure;
      return std::nullopt;
    }
    *truth = std::move(*read);
  }
  return loaded;
}

// Reconstruct with the progress display. Ctrl-C (`interrupt`): the running
// stage stops at its next iteration with its best iterate, the stages after
// it are skipped, and the summary warns.
ReconstructionSummary RunWithProgress(const ReconstructArgs& a, const Tracks& tracks,
                                      const InterruptGuard& interrupt, std::ostream& out,
                                      Reconstruction* reconstruction) {
  Progress progress(out,
                    a.quiet ? ProgressMode::kQuiet
                            : a.verbose ? ProgressMode::kVerbose : ProgressMode::kLiveLine,
                    IsTerminal(out));
  ReconstructionOptions options = a.options;
  std::string stage_name;
  options.on_stage_start = [&](const std::string& stage, const std::string& method) {
    stage_name = stage + " (" + method + ")";
    progress.StageStarted(stage, method);
  };
  options.callback = [&](const IterationRecord& r) {
    progress.Iteration(r);
    return interrupt.requested() ? CallbackReturn::kStop : CallbackReturn::kContinue;
  };
  ReconstructionSummary summary = Reconstruct(options, tracks, reconstruction);
  progress.Finish();
  if (interrupt.requested()) {
    summary.warnings.push_back(
        {"interrupted", "stopped by Ctrl-C during " + stage_name +
                            ": the result is that stage's best iterate, later stages did not run"});
  }
  return summary;
}

void PrintGroundTruth(const io::Json& g, std::ostream& out) {
  if (g.contains("error")) {
    out << "  ground truth: " << g.at("error").as_string() << "\n";
    return;
  }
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

// What the run did, after the files are written: stages, warnings (the
// input's first), result, files, and the later stages' and ground truth's lines.
void PrintReconstructSummary(const LoadedInput& loaded, const ReconstructionSummary& summary,
                             const OutputsWritten& written, const OutputOptions& output,
                             std::ostream& out) {
  for (const StageSummary& s : summary.stages) {
    out << "  " << s.name << " (" << s.method << "): " << ToString(s.termination) << ", "
        << s.iterations << " iterations, normalized cost " << s.stats.normalized_cost_px
        << " px, mean " << s.stats.mean_px << " px, max " << s.stats.max_px << " px, "
        << s.time_s << " s\n";
  }
  for (const Warning& w : ValidationWarnings(loaded.validation)) {
    out << "  warning [" << w.code << "]: " << w.message << "\n";
  }
  for (const Warning& w : summary.warnings) out << "  warning [" << w.code << "]: " << w.message << "\n";
  out << "  result: " << summary.BriefReport() << "\n";
  out << "  wrote " << written.BriefReport() << "\n";
  // A refusal is the warning printed above.
  if (summary.has_turntable && summary.turntable.success) {
    out << "  " << summary.turntable.BriefReport() << "\n";
  }
  if (summary.has_metric) {
    // Its first line: the warnings are printed with the others above.
    const std::string brief = summary.metric.BriefReport();
    out << "  metric: " << brief.substr(0, brief.find('\n')) << "\n";
  }
  if (output.ground_truth) PrintGroundTruth(*output.ground_truth, out);
}

}  // namespace

int RunReconstruct(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  ReconstructArgs a;
  if (std::optional<int> code = ParseReconstructArgs(args, out, err, &a)) return *code;
  int code = kExitOk;
  std::optional<GroundTruthInput> truth;
  std::optional<LoadedInput> loaded = LoadReconstructInput(&a, &truth, err, &code);
  if (!loaded) return code;
  const Tracks& tracks = loaded->tracks;
  if (!a.quiet) {
    out << "psfm reconstruct " << a.input_path << ": " << tracks.num_frames() << " frames, "
        << tracks.num_tracks() << " tracks, " << tracks.num_observations() << " observations ("
        << Percent(tracks.missing_fraction()) << " missing)\n";
  }
  // Held until the files are written: a Ctrl-C then does not cut them short.
  InterruptGuard interrupt;
  Reconstruction reconstruction;
  ReconstructionSummary summary = RunWithProgress(a, tracks, interrupt, out, &reconstruction);

  OutputOptions& output = a.output;
  output.input_source = a.input_path;
  output.input_format = loaded->raw.format;
  output.validation = loaded->validation;
  if (truth && summary.success) {
    output.ground_truth = EvaluateGroundTruth(*truth, reconstruction, tracks, &summary.warnings);
  }
  OutputsWritten written;
  if (Status s = WriteReconstructionOutputs(output, tracks, &summary, reconstruction, &written);
      !s.ok()) {
    err << "psfm: " << s.message() << "\n";
    return kExitFailure;
  }
  if (!summary.success) {
    err << "psfm: reconstruction failed: " << summary.message << "\n";
    return kExitFailure;
  }
  if (!a.quiet) PrintReconstructSummary(*loaded, summary, written, output, out);
  return kExitOk;
}

}  // namespace psfm::cli
