#include "psfm/io/track_io.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "psfm/io/bal_format.h"
#include "psfm/io/blender_format.h"
#include "psfm/io/colmap_database.h"
#include "psfm/io/colmap_format.h"
#include "psfm/io/matrix_format.h"
#include "psfm/io/oxford_format.h"
#include "psfm/io/psfm_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

namespace fs = std::filesystem;

// Enough to see every format's shape without reading a large file whole.
constexpr std::size_t kSniffBytes = std::size_t{1} << 20;
constexpr std::size_t kSniffLines = 200;

// The first content lines of a file; a line the sniffed prefix cuts is left out.
struct Sample {
  std::string head;
  bool whole_file = false;
  std::vector<std::vector<std::string_view>> rows;  // fields of each content line, into head
  std::size_t content_lines = 0;                    // of the whole file, when whole_file
};

// Fills `sample` in place: its rows point into its head.
Status ReadSample(const std::string& path, Sample* sample) {
  Result<std::string> head = ReadFilePrefix(path, kSniffBytes + 1);
  if (!head.ok()) return head.status();
  sample->head = std::move(*head);
  sample->whole_file = sample->head.size() <= kSniffBytes;
  std::string_view text = sample->head;
  if (!sample->whole_file) text = text.substr(0, text.find_last_of("\r\n") + 1);
  LineCursor cursor(text);
  std::string_view line;
  while (cursor.NextContent(&line)) {
    if (sample->rows.size() < kSniffLines) sample->rows.push_back(SplitFields(line, false));
    ++sample->content_lines;
  }
  return Status::Ok();
}

bool AllNumbers(const std::vector<std::string_view>& fields, std::size_t begin = 0) {
  double v = 0.0;
  for (std::size_t i = begin; i < fields.size(); ++i) {
    if (!ParseDouble(fields[i], &v)) return false;
  }
  return true;
}

bool IsInteger(std::string_view field, std::int64_t min_value) {
  std::int64_t v = 0;
  return ParseInt64(field, &v) && v >= min_value;
}

bool LooksLikePsfm(const Sample& s) {
  return !s.rows.empty() && s.rows[0][0] == kPsfmTracksMagic;
}

bool LooksLikeBal(const Sample& s) {
  if (s.rows.size() < 2 || s.rows[0].size() != 3) return false;
  for (std::string_view f : s.rows[0]) {
    if (!IsInteger(f, 0)) return false;
  }
  const auto& obs = s.rows[1];
  return obs.size() == 4 && IsInteger(obs[0], 0) && IsInteger(obs[1], 0) && AllNumbers(obs, 2);
}

bool LooksLikeMatrix(const Sample& s) {
  // The matrix allows commas between values: split its own way, and look at a
  // first row longer than the sniffed prefix as far as it goes.
  LineCursor cursor(s.head);
  std::string_view line;
  if (!cursor.NextContent(&line)) return false;
  const std::vector<std::string_view> header = SplitFields(line, true);
  std::int64_t F = 0, N = 0;
  if (header.size() != 2 || !ParseInt64(header[0], &F) || !ParseInt64(header[1], &N) || F <= 0 ||
      N <= 0) {
    return false;
  }
  if (!cursor.NextContent(&line)) return false;
  std::vector<std::string_view> row = SplitFields(line, true);
  const bool cut = !s.whole_file && line.data() + line.size() == s.head.data() + s.head.size();
  if (cut) {
    if (row.empty()) return false;
    row.pop_back();  // the number the prefix cuts
    return static_cast<std::int64_t>(row.size()) < N && AllNumbers(row);
  }
  if (static_cast<std::int64_t>(row.size()) != N || !AllNumbers(row)) return false;
  return !s.whole_file || static_cast<std::int64_t>(s.content_lines) == 2 * F + 1;
}

bool LooksLikeOxford(const std::string& path, const Sample& s) {
  if (s.rows.empty()) return false;
  for (const auto& row : s.rows) {
    if (row.size() != s.rows[0].size()) return false;
    for (std::string_view f : row) {
      if (f != "*" && !IsInteger(f, 0)) return false;
    }
  }
  return HasOxfordViewFiles(path);
}

// Rows of finite numbers, an even count per row. Only the missing marker
// "-1 -1" or rows of different lengths make them Blender tracks rather than
// any table of numbers (a file of 3x4 cameras has the same shape).
enum class BlenderShape { kNo, kPossible, kLikely };

BlenderShape LooksLikeBlender(const Sample& s) {
  if (s.rows.empty()) return BlenderShape::kNo;
  bool marker = false, ragged = false;
  for (const auto& row : s.rows) {
    if (row.size() % 2 != 0) return BlenderShape::kNo;
    ragged = ragged || row.size() != s.rows[0].size();
    double previous = 0.0;
    for (std::size_t i = 0; i < row.size(); ++i) {
      double v = 0.0;
      if (!ParseDouble(row[i], &v) || !std::isfinite(v)) return BlenderShape::kNo;
      marker = marker || (i % 2 == 1 && previous == -1.0 && v == -1.0);
      previous = v;
    }
  }
  return marker || ragged ? BlenderShape::kLikely : BlenderShape::kPossible;
}

bool IsColmapFolder(const fs::path& folder) {
  return FileExists((folder / "images.txt").string());
}

std::string ListOf(const std::vector<TrackFormat>& formats) {
  std::string out;
  for (TrackFormat f : formats) out += (out.empty() ? "" : " or ") + std::string(ToString(f));
  return out;
}

}  // namespace

const char* ToString(TrackFormat format) { return EnumToName(format); }

bool ParseTrackFormat(std::string_view name, TrackFormat* format) {
  return ParseEnumName(name, format);
}

std::string TrackFormatNames() {
  return JoinAlternatives(EnumNames<TrackFormat>(), ", ");
}

Result<TrackFormat> DetectTrackFormat(const std::string& path) {
  std::error_code error;
  const fs::path p(path);
  if (fs::is_directory(p, error)) {
    if (IsColmapFolder(p)) return TrackFormat::kColmap;
    return Status::InvalidInput(LocatedMessage(
        path, 0, "a folder, but not a COLMAP text model (no images.txt in it); pass --format"));
  }
  const std::string name = p.filename().string();
  if ((name == "images.txt" || name == "cameras.txt" || name == "points3D.txt") &&
      IsColmapFolder(p.parent_path()) && FileExists((p.parent_path() / "cameras.txt").string())) {
    return TrackFormat::kColmap;
  }
  Sample sample;
  if (Status s = ReadSample(path, &sample); !s.ok()) return s;
  if (LooksLikeSqlite(sample.head)) return TrackFormat::kColmapDb;
  if (LooksLikeBzip2(sample.head)) return TrackFormat::kBal;
  if (LooksLikePsfm(sample)) return TrackFormat::kPsfm;

  // Formats with a structure of their own first; Blender's bare rows of
  // numbers would fit many files, so it is chosen only when nothing else fits.
  std::vector<TrackFormat> candidates;
  if (LooksLikeBal(sample)) candidates.push_back(TrackFormat::kBal);
  if (LooksLikeMatrix(sample)) candidates.push_back(TrackFormat::kMatrix);
  if (LooksLikeOxford(path, sample)) candidates.push_back(TrackFormat::kOxford);
  if (candidates.size() == 1) return candidates.front();
  const std::string pass = "; pass --format (" + TrackFormatNames() + ")";
  if (candidates.empty()) {
    switch (LooksLikeBlender(sample)) {
      case BlenderShape::kLikely: return TrackFormat::kBlender;
      case BlenderShape::kPossible:
        return Status::InvalidInput(LocatedMessage(
            path, 0,
            "cannot tell the track format: rows of 'x y' pairs of equal length with no '-1 -1' "
            "missing marker could be blender tracks, or a table of something else (cameras?)" +
                pass));
      case BlenderShape::kNo: break;
    }
  }
  if (!candidates.empty()) {
    return Status::InvalidInput(LocatedMessage(
        path, 0, "cannot tell the track format: it could be " + ListOf(candidates) + pass));
  }
  return Status::InvalidInput(LocatedMessage(
      path, 0,
      "cannot tell the track format: not a COLMAP folder, not SQLite (colmap-db), not bzip2, no 'psfm-tracks' line, "
      "not 'ncams npoints nobs' + 'cam pt x y' (bal), not 'F N' + rows of N numbers (matrix), "
      "not corner indices with .corners files beside (oxford), not rows of 'x y' pairs "
      "(blender)" + pass));
}

Result<RawTracks> ReadRawTracks(const std::string& path, TrackFormat format,
                                const TrackReadOptions& options) {
  if (format == TrackFormat::kAuto) {
    Result<TrackFormat> detected = DetectTrackFormat(path);
    if (!detected.ok()) return detected.status();
    format = *detected;
  }
  switch (format) {
    case TrackFormat::kMatrix: return ReadMatrix(path);
    case TrackFormat::kOxford: return ReadOxford(path);
    case TrackFormat::kBal: return ReadBal(path);
    case TrackFormat::kBlender: return ReadBlender(path);
    case TrackFormat::kColmap: return ReadColmap(path);
    case TrackFormat::kColmapDb: return ReadColmapDatabase(path, options.colmap_database);
    case TrackFormat::kPsfm: return ReadPsfm(path);
    case TrackFormat::kAuto: break;
  }
  return Status::Unsupported(LocatedMessage(path, 0, "no reader for this format"));
}

Status WriteTracks(const std::string& path, const Tracks& tracks, TrackFormat format) {
  switch (format) {
    case TrackFormat::kMatrix: return WriteMatrix(path, tracks);
    case TrackFormat::kBlender: return WriteBlender(path, tracks);
    case TrackFormat::kPsfm: return WritePsfm(path, tracks);
    default: break;
  }
  return Status::Unsupported(LocatedMessage(
      path, 0,
      std::string("cannot write tracks as '") + ToString(format) +
          "': the writable formats are matrix, blender, psfm"));
}

}  // namespace psfm::io
