#include "psfm/io/cameras_format.h"

#include <cmath>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {

namespace {

std::string_view StripComment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

// Middlebury's "NAME k11 … k33 r11 … r33 t1 t2 t3" lines (after a count line):
// P = K [R | t].
Result<Cameras> ParseMiddleburyCameras(std::string_view text, const std::string& source) {
  LineCursor cursor(text);
  Cameras cameras;
  long long expected = -1;
  std::string_view line;
  while (cursor.Next(&line)) {
    const std::vector<std::string_view> fields = SplitFields(StripComment(line), true);
    if (fields.empty()) continue;
    const long long n = cursor.line_number();
    if (expected < 0) {
      // An integer, also when written as a double ("47.0"); huge values are
      // refused before the conversion, which would be undefined behaviour.
      double count = 0;
      if (fields.size() != 1 || !ParseDouble(fields[0], &count) || !(count >= 1) ||
          count > 1e15 || count != std::floor(count)) {
        return Status::InvalidInput(LocatedMessage(source, n, "expected the number of cameras"));
      }
      expected = static_cast<long long>(count);
      continue;
    }
    if (fields.size() != 22) {
      return Status::InvalidInput(LocatedMessage(
          source, n, "expected NAME and 21 values (K, R, t), found " + std::to_string(fields.size()) +
                         " fields"));
    }
    double v[21];
    if (Status s = ParseFiniteValues(fields, 21, 1, source, n, v); !s.ok()) return s;
    Mat3 K, R;
    Mat34 Rt;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        K(r, c) = v[3 * r + c];
        R(r, c) = v[9 + 3 * r + c];
      }
    }
    Rt << R, Vec3(v[18], v[19], v[20]);
    cameras.push_back(K * Rt);
  }
  if (expected < 0 || static_cast<long long>(cameras.size()) != expected) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(),
        "the count line says " + std::to_string(expected) + " cameras, the file has " +
            std::to_string(cameras.size())));
  }
  return cameras;
}

}  // namespace

Result<Cameras> ParseCameras(std::string_view text, const std::string& source) {
  // A first line with a single value, and one with 22 after it: Middlebury's
  // multi-view stereo calibration (templeR_par.txt).
  {
    LineCursor probe(text);
    std::string_view line;
    std::vector<std::size_t> sizes;
    while (sizes.size() < 2 && probe.Next(&line)) {
      const std::vector<std::string_view> fields = SplitFields(StripComment(line), true);
      if (!fields.empty()) sizes.push_back(fields.size());
    }
    if (sizes.size() == 2 && sizes[0] == 1 && sizes[1] == 22) return ParseMiddleburyCameras(text, source);
  }
  LineCursor cursor(text);
  Cameras cameras;
  Mat34 M;
  int row = 0;                 // rows of the current camera read so far
  long long first_line = 0;    // where the current camera began
  std::string_view line;
  while (cursor.Next(&line)) {
    const std::vector<std::string_view> fields = SplitFields(StripComment(line), true);
    if (fields.empty()) continue;
    const long long n = cursor.line_number();
    const std::string where = "camera " + std::to_string(cameras.size()) + ", row " +
                              std::to_string(row + 1);
    if (fields.size() != 4) {
      return Status::InvalidInput(LocatedMessage(
          source, n, where + ": expected 4 values, found " + std::to_string(fields.size())));
    }
    for (int c = 0; c < 4; ++c) {
      double v = 0.0;
      if (!ParseDouble(fields[c], &v)) {
        return Status::InvalidInput(LocatedMessage(
            source, n, where + ", column " + std::to_string(c + 1) + ": not a number: " +
                           Quote(fields[c])));
      }
      if (!std::isfinite(v)) {
        return Status::InvalidInput(LocatedMessage(
            source, n, where + ", column " + std::to_string(c + 1) + ": not finite: " +
                           Quote(fields[c])));
      }
      M(row, c) = v;
    }
    if (row == 0) first_line = n;
    if (++row == 3) {
      cameras.push_back(M);
      row = 0;
    }
  }
  if (row != 0) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(),
        "ends inside camera " + std::to_string(cameras.size()) + " (begun at line " +
            std::to_string(first_line) + "): " + std::to_string(row) + " of 3 rows"));
  }
  if (cameras.empty()) {
    return Status::InvalidInput(LocatedMessage(source, cursor.line_number(), "no camera matrix"));
  }
  return cameras;
}

Result<Cameras> ReadCameras(const std::string& path) {
  return ReadAndParse(path, ParseCameras);
}

Result<std::vector<std::string>> ReadCameraNames(const std::string& path) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  Result<Cameras> cameras = ParseCameras(*text, path);
  if (!cameras.ok()) return cameras.status();
  std::vector<std::string> names;
  LineCursor cursor(*text);
  std::string_view line;
  while (cursor.Next(&line)) {
    const std::vector<std::string_view> fields = SplitFields(StripComment(line), true);
    if (fields.size() == 22) names.emplace_back(fields[0]);
  }
  if (names.size() != cameras->size()) names.clear();
  return names;
}

std::string FormatCameras(const Cameras& cameras, const std::string& comment) {
  std::string out;
  AppendCommentLines(&out, comment);
  out += "# " + std::to_string(cameras.size()) +
         " cameras: one 3x4 matrix per frame, frames in order, 3 rows of 4 numbers\n";
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    out += "# camera " + std::to_string(i) + "\n";
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        if (c) out += ' ';
        AppendDouble(&out, cameras[i](r, c));
      }
      out += '\n';
    }
  }
  return out;
}

Status WriteCameras(const std::string& path, const Cameras& cameras, const std::string& comment) {
  return WriteStringToFile(path, FormatCameras(cameras, comment));
}

}  // namespace psfm::io
