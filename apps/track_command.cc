// `psfm track INPUT --out TRACKS`: the tracking front end (psfm_tracking,
// OpenCV) on a folder of images or a video. Built only with OpenCV
// (PSFM_HAVE_TRACKING); otherwise the command says so.
#include <chrono>
#include <iomanip>
#include <optional>

#include "args.h"
#include "cli.h"
#include "interrupt.h"
#include "progress.h"
#include "psfm/io/text_input.h"
#include "psfm/io/track_io.h"

#ifdef PSFM_HAVE_TRACKING
#include <opencv2/imgcodecs.hpp>

#include "psfm/tracking/klt_tracker.h"
#include "psfm/tracking/track_drawing.h"
#endif

namespace psfm::cli {

#ifndef PSFM_HAVE_TRACKING
int RunTrack(const std::vector<std::string>&, std::ostream&, std::ostream& err) {
  err << "psfm track: this psfm was built without OpenCV (apt-get install libopencv-dev, then "
         "rebuild)\n";
  return kExitFailure;
}
#else

int RunTrack(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  ArgParser parser("track", "INPUT --out TRACKS [options]  (INPUT: a folder of images or a video)");
  tracking::TrackerOptions options;
  std::string output, format = ToString(io::TrackFormat::kPsfm), guide = ToString(options.guide), draw, frame_list;
  std::string refine = ToString(options.refine);
  int draw_frame = -1;
  bool quiet = false, verbose = false;
  parser.AddString("out", &output, "TRACKS", "the track file to write");
  parser.AddString("format", &format, "F", "its format: " + ChoicesHelp({"psfm", "matrix", "blender"}, format));
  parser.AddInt("max-features", &options.max_features, "N",
                "features kept alive per frame by re-detection", ArgParser::Default::kShown);
  std::string min_track_length = "auto", drop_last = "auto";
  parser.AddString("min-track-length", &min_track_length, "K",
                   "drop tracks seen in fewer than K frames, after --drop-last (default auto: "
                   "half the median raw track length L, within 3..10; Mahamud 5.4's 10 for video)");
  parser.AddString("drop-last", &drop_last, "K",
                   "drop the last K observations of every track lost before the last frame "
                   "(default auto: L / 8, within 0..5; Mahamud 5.4's 5 for video)");
  parser.AddDouble("quality", &options.quality_level, "Q",
                   "corner quality relative to the frame's best", ArgParser::Default::kShown);
  parser.AddDouble("min-distance", &options.min_distance_px, "PX",
                   "between features", ArgParser::Default::kShown);
  parser.AddInt("window", &options.window_px, "PX",
                "Lucas-Kanade window, odd", ArgParser::Default::kShown);
  parser.AddInt("levels", &options.pyramid_levels, "L",
                "pyramid levels", ArgParser::Default::kShown);
  parser.AddDouble("fb-threshold", &options.forward_backward_px, "PX",
                   "forward-backward check: largest distance back from the start",
                   ArgParser::Default::kShown);
  parser.AddDouble("ransac-threshold", &options.ransac_threshold_px, "PX",
                   "RANSAC on the fundamental matrix: distance to the epipolar line",
                   ArgParser::Default::kShown);
  parser.AddString("guide", &guide, "G",
                   "motion prediction for wide baselines: " +
                       EnumChoicesHelp(options.guide, {{"sift", "SIFT matches", ", "}}));
  parser.AddString("refine", &refine, "R",
                   EnumChoicesHelp(options.refine,
                                   {{"affine", "align every observation to its track's first "
                                               "patch, against drift"},
                                    {"none", "frame-to-frame Lucas–Kanade only", ": "}}));
  parser.AddDouble("refine-max-shift", &options.refine_max_shift_px, "PX",
                   "--refine affine: largest move from Lucas–Kanade's step taken",
                   ArgParser::Default::kShown);
  parser.AddDouble("refine-min-correlation", &options.refine_min_correlation, "C",
                   "--refine affine: least correlation with the first patch taken",
                   ArgParser::Default::kShown);
  parser.AddString("frames", &frame_list, "LIST",
                   "the folder's images in this order (one file name a line) instead of by name");
  parser.AddString("draw", &draw, "PNG", "also draw the kept tracks on a frame into this picture");
  parser.AddInt("draw-frame", &draw_frame, "K", "the frame --draw uses (default: the middle one)");
  parser.AddFlag("quiet", &quiet, "print only errors");
  parser.AddFlag("verbose", &verbose, "print one line per frame");
  std::vector<std::string> positional;
  if (std::optional<int> code = parser.ParseCommand(args, &positional, out, err)) return *code;
  if (positional.size() != 1 || output.empty()) {
    err << "psfm track: expected one INPUT and --out TRACKS\n" << parser.Usage();
    return kExitUsage;
  }
  io::TrackFormat track_format;
  if (!io::ParseTrackFormat(format, &track_format) ||
      (track_format != io::TrackFormat::kPsfm && track_format != io::TrackFormat::kMatrix &&
       track_format != io::TrackFormat::kBlender)) {
    err << "psfm track: --format must be psfm, matrix or blender, not '" << format << "'\n";
    return kExitUsage;
  }
  // The enum options, each by its table (core/enum_names.h), in this order.
  auto enum_option = [&](const char* flag, const std::string& value, auto* out) {
    return ParseEnumOption("track", flag, value, out, err);
  };
  if (!enum_option("guide", guide, &options.guide) ||
      !enum_option("refine", refine, &options.refine)) {
    return kExitUsage;
  }
  auto parse_filter = [&](const std::string& text, const char* flag, int min_value, int* value) {
    if (text == "auto") {
      *value = tracking::TrackerOptions::kAuto;
      return true;
    }
    if (io::ParseInt(text, value) && *value >= min_value) return true;
    err << "psfm track: --" << flag << " takes auto or an integer >= " << min_value << ", not '"
        << text << "'\n";
    return false;
  };
  if (!parse_filter(min_track_length, "min-track-length", 1, &options.min_track_length) ||
      !parse_filter(drop_last, "drop-last", 0, &options.drop_last)) {
    return kExitUsage;
  }
  if (std::string error; !options.Check(&error)) {
    err << "psfm track: " << error << "\n";
    return kExitUsage;
  }
  auto open = [&]() {
    return frame_list.empty() ? tracking::ImageSequence::Open(positional[0])
                              : tracking::ImageSequence::OpenWithList(positional[0], frame_list);
  };
  Result<tracking::ImageSequence> sequence = open();
  if (!sequence.ok()) {
    err << "psfm track: " << sequence.status().ToString() << "\n";
    return kExitFailure;
  }

  // Progress: one live line on a terminal, a line per frame with --verbose.
  const bool live = !quiet && !verbose && IsTerminal(out);
  const int total = sequence->size_hint();
  InterruptGuard interrupt;
  auto last_draw = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  options.progress = [&](int done, int alive) {
    const auto now = std::chrono::steady_clock::now();
    if (verbose) {
      out << "frame " << done << (total > 0 ? "/" + std::to_string(total) : "") << ": " << alive
          << " features alive\n";
    } else if (live && (now - last_draw > std::chrono::milliseconds(100) || done == total)) {
      last_draw = now;
      std::string bar;
      if (total > 0) {
        const int filled = 30 * done / total;
        bar = "[" + std::string(static_cast<std::size_t>(filled), '#') +
              std::string(static_cast<std::size_t>(30 - filled), ' ') + "] ";
      }
      out << "\rtracking " << bar << done << (total > 0 ? "/" + std::to_string(total) : "")
          << " frames, " << alive << " features alive" << std::flush;
    }
    return !interrupt.requested();
  };
  tracking::TrackerSummary summary;
  Result<Tracks> tracks = tracking::TrackSequence(&*sequence, options, &summary);
  if (live) out << "\n";
  if (!tracks.ok()) {
    err << "psfm track: " << tracks.status().ToString() << "\n";
    return kExitFailure;
  }
  const Status written = io::WriteTracks(output, *tracks, track_format);
  if (!written.ok()) {
    err << "psfm track: " << written.ToString() << "\n";
    return kExitFailure;
  }
  if (!quiet) {
    out << positional[0] << " -> " << output << " (" << format << ")\n" << summary.Report() << "\n"
        << "  " << std::fixed << std::setprecision(1) << summary.time_s << " s\n";
  }
  if (summary.tracks_kept == 0) {
    err << "psfm track: warning: no track survived the filter (--min-track-length "
        << summary.min_track_length << ", --drop-last " << summary.drop_last
        << "); lower them (--min-track-length 2 --drop-last 0 keeps every track seen twice)\n";
  }
  if (!draw.empty()) {
    const int frame = draw_frame >= 0 ? draw_frame : summary.frames / 2;
    Result<tracking::ImageSequence> again = open();
    cv::Mat grey, colour;
    int f = -1;
    while (again.ok() && f < frame && again->Next(&grey, &colour)) ++f;
    if (f != frame) {
      err << "psfm track: --draw-frame " << frame << " is not a frame of the sequence\n";
      return kExitFailure;
    }
    if (!cv::imwrite(draw, tracking::DrawTracks(colour, *tracks, frame))) {
      err << "psfm track: cannot write " << draw << "\n";
      return kExitFailure;
    }
  }
  return kExitOk;
}
#endif

}  // namespace psfm::cli
