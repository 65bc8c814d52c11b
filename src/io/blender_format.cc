#include "psfm/io/blender_format.h"

#include <algorithm>
#include <limits>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

bool IsMissing(double x, double y) { return x == -1.0 && y == -1.0; }

}  // namespace

Result<RawTracks> ParseBlender(std::string_view text, const std::string& source) {
  RawTracks raw;
  raw.source = source;
  raw.format = "blender";
  LineCursor cursor(text);
  std::string_view line;
  std::int64_t track = 0;
  std::size_t num_frames = 0;
  for (; cursor.NextContent(&line); ++track) {
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() % 2 != 0) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "odd number of values (" + std::to_string(fields.size()) +
              "): expected an 'x y' pair per frame"));
    }
    if (fields.size() / 2 > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      return Status::InvalidInput(LocatedMessage(source, cursor.line_number(), "too many frames"));
    }
    num_frames = std::max(num_frames, fields.size() / 2);
    for (std::size_t f = 0; f < fields.size() / 2; ++f) {
      double xy[2];
      for (int c = 0; c < 2; ++c) {
        if (!ParseDouble(fields[2 * f + c], &xy[c])) {
          return Status::InvalidInput(LocatedMessage(
              source, cursor.line_number(),
              "frame " + std::to_string(f) + ": not a number: " + Quote(fields[2 * f + c])));
        }
      }
      if (IsMissing(xy[0], xy[1])) continue;
      raw.observations.push_back({xy[0], xy[1], track, static_cast<std::int32_t>(f),
                                  static_cast<std::int32_t>(cursor.line_number())});
    }
  }
  if (track == 0) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(), "empty: expected one line of 'x y' pairs per track"));
  }
  raw.frames.resize(num_frames);
  for (std::size_t f = 0; f < num_frames; ++f) raw.frames[f].label = static_cast<std::int64_t>(f);
  return raw;
}

Result<RawTracks> ReadBlender(const std::string& path) {
  return ReadAndParse(path, ParseBlender);
}

Result<std::string> FormatBlender(const Tracks& tracks) {
  std::string out;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const Span<std::int32_t> indices = tracks.track_observations(t);
    std::size_t next = 0;  // observations of a track come sorted by frame
    for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
      if (f) out += ' ';
      if (next < indices.size() && tracks.observation(indices[next]).frame == f) {
        const Observation& o = tracks.observation(indices[next++]);
        if (IsMissing(o.x, o.y)) {
          return Status::Unsupported(
              "the Blender format cannot hold an observation at (-1, -1), its missing marker "
              "(track " + std::to_string(tracks.track_label(t)) + ", frame " +
              std::to_string(tracks.frame_info(f).label) + "); write another format");
        }
        AppendDouble(&out, o.x);
        out += ' ';
        AppendDouble(&out, o.y);
      } else {
        out += "-1 -1";
      }
    }
    out += '\n';
  }
  return out;
}

Status WriteBlender(const std::string& path, const Tracks& tracks) {
  Result<std::string> text = FormatBlender(tracks);
  if (!text.ok()) return Status(text.status().code(), path + ": " + text.status().message());
  return WriteStringToFile(path, *text);
}

}  // namespace psfm::io
