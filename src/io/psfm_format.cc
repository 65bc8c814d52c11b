#include "psfm/io/psfm_format.h"

#include <algorithm>
#include <limits>
#include <unordered_map>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

// Names are the rest of their line: '%', control characters and blanks at
// either end (which the reader would trim) are written as %XX so that any
// name survives the trip.
std::string EscapeName(const std::string& name) {
  static const char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const bool edge_blank = (c == ' ' || c == '\t') && (i == 0 || i + 1 == name.size());
    if (c == '%' || c < 0x20 || c == 0x7F || edge_blank) {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool UnescapeName(std::string_view text, std::string* name) {
  name->clear();
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      *name += text[i];
      continue;
    }
    const int hi = i + 2 < text.size() ? HexDigit(text[i + 1]) : -1;
    const int lo = hi >= 0 ? HexDigit(text[i + 2]) : -1;
    if (lo < 0) return false;
    *name += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return true;
}

}  // namespace

Result<RawTracks> ParsePsfm(std::string_view text, const std::string& source) {
  LineCursor cursor(text);
  std::string_view line;
  auto fail = [&](const std::string& what) {
    return Status::InvalidInput(LocatedMessage(source, cursor.line_number(), what));
  };

  if (!cursor.NextContent(&line)) return fail("empty: expected 'psfm-tracks 1'");
  std::vector<std::string_view> fields = SplitFields(line);
  int version = 0;
  if (fields.size() != 2 || fields[0] != kPsfmTracksMagic || !ParseInt(fields[1], &version)) {
    return fail("expected 'psfm-tracks VERSION' (a psfm tracks file starts so)");
  }
  if (version != kPsfmTracksVersion) {
    return Status::Unsupported(LocatedMessage(
        source, cursor.line_number(),
        "psfm-tracks version " + std::to_string(version) + "; this reader knows version " +
            std::to_string(kPsfmTracksVersion)));
  }

  if (!cursor.NextContent(&line)) return fail("ends before the line 'frames F'");
  fields = SplitFields(line);
  std::int64_t num_frames = 0;
  if (fields.size() != 2 || fields[0] != "frames" || !ParseInt64(fields[1], &num_frames) ||
      num_frames <= 0 || num_frames > std::numeric_limits<std::int32_t>::max()) {
    return fail("expected 'frames F' (F a positive 32-bit integer)");
  }
  // Frames may go unmentioned, so the count is bounded by the text itself:
  // never more frames than bytes, never an allocation out of proportion.
  if (num_frames > static_cast<std::int64_t>(text.size())) {
    return fail("declares " + std::to_string(num_frames) + " frames, more than the " +
                std::to_string(text.size()) + " bytes of the file");
  }

  RawTracks raw;
  raw.source = source;
  raw.format = "psfm";
  raw.frames.resize(num_frames);
  for (std::int64_t f = 0; f < num_frames; ++f) raw.frames[f].label = f;
  std::vector<std::int32_t> frame_line(num_frames, 0);  // line of each frame's `frame` line
  std::unordered_map<std::int64_t, std::int64_t> frame_of_label;

  auto parse_frame_index = [&](std::string_view field, std::int64_t* f) -> Status {
    if (!ParseInt64(field, f)) return fail("expected a frame index, found " + Quote(field));
    if (*f < 0 || *f >= num_frames) {
      return fail("frame index " + std::to_string(*f) + " outside 0.." +
                  std::to_string(num_frames - 1));
    }
    return Status::Ok();
  };

  while (cursor.NextContent(&line)) {
    fields = SplitFields(line);
    if (fields[0] == "frame") {
      if (fields.size() < 5) return fail("expected 'frame INDEX LABEL WIDTH HEIGHT [NAME]'");
      std::int64_t f = 0, label = 0;
      if (Status s = parse_frame_index(fields[1], &f); !s.ok()) return s;
      if (frame_line[f] != 0) {
        return fail("second 'frame' line for frame " + std::to_string(f) + " (first at line " +
                    std::to_string(frame_line[f]) + ")");
      }
      FrameInfo& frame = raw.frames[f];
      if (!ParseInt64(fields[2], &label)) return fail("expected a frame label, found " + Quote(fields[2]));
      if (!ParseInt(fields[3], &frame.width) || !ParseInt(fields[4], &frame.height) ||
          frame.width < 0 || frame.height < 0) {
        return fail("expected WIDTH and HEIGHT as integers >= 0 (0 = unknown), found " +
                    Quote(fields[3]) + " " + Quote(fields[4]));
      }
      const std::size_t name_begin =
          static_cast<std::size_t>(fields[4].data() + fields[4].size() - line.data());
      if (!UnescapeName(Trim(line.substr(name_begin)), &frame.name)) {
        return fail("bad %XX escape in the frame name");
      }
      frame.label = label;
      frame_line[f] = static_cast<std::int32_t>(cursor.line_number());
      continue;
    }
    if (fields.size() != 4) {
      return fail("expected an observation 'FRAME TRACK X Y' or a 'frame' line, found " +
                  std::to_string(fields.size()) + " fields");
    }
    std::int64_t f = 0, track = 0;
    double x = 0.0, y = 0.0;
    if (Status s = parse_frame_index(fields[0], &f); !s.ok()) return s;
    if (!ParseInt64(fields[1], &track)) return fail("expected a track label, found " + Quote(fields[1]));
    if (!ParseDouble(fields[2], &x)) return fail("not a number: " + Quote(fields[2]));
    if (!ParseDouble(fields[3], &y)) return fail("not a number: " + Quote(fields[3]));
    raw.observations.push_back({x, y, track, static_cast<std::int32_t>(f),
                                static_cast<std::int32_t>(cursor.line_number())});
  }

  // Labels identify frames (ground truth is matched by them): no two alike.
  for (std::int64_t f = 0; f < num_frames; ++f) {
    const auto [it, inserted] = frame_of_label.emplace(raw.frames[f].label, f);
    if (!inserted) {
      const std::int64_t other = it->second;
      return Status::InvalidInput(LocatedMessage(
          source, std::max(frame_line[f], frame_line[other]),
          "frames " + std::to_string(other) + " and " + std::to_string(f) +
              " have the same label " + std::to_string(raw.frames[f].label)));
    }
  }
  return raw;
}

Result<RawTracks> ReadPsfm(const std::string& path) {
  return ReadAndParse(path, ParsePsfm);
}

std::string FormatPsfm(const Tracks& tracks) {
  std::string out =
      "# psfm tracks (docs/formats.md): 'frame INDEX LABEL WIDTH HEIGHT NAME' lines, then one\n"
      "# observation a line: FRAME TRACK X Y (pixels, x = column, y = row, origin top-left)\n";
  out += std::string(kPsfmTracksMagic) + " " + std::to_string(kPsfmTracksVersion) + "\n";
  out += "frames " + std::to_string(tracks.num_frames()) + "\n";
  for (FrameIndex f = 0; f < tracks.num_frames(); ++f) {
    const FrameInfo& frame = tracks.frame_info(f);
    out += "frame " + std::to_string(f) + " " + std::to_string(frame.label) + " " +
           std::to_string(frame.width) + " " + std::to_string(frame.height);
    if (!frame.name.empty()) out += " " + EscapeName(frame.name);
    out += '\n';
  }
  for (const Observation& o : tracks.observations()) {
    out += std::to_string(o.frame) + " " + std::to_string(tracks.track_label(o.track)) + " ";
    AppendDouble(&out, o.x);
    out += ' ';
    AppendDouble(&out, o.y);
    out += '\n';
  }
  return out;
}

Status WritePsfm(const std::string& path, const Tracks& tracks) {
  return WriteStringToFile(path, FormatPsfm(tracks));
}

}  // namespace psfm::io
