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

}  // namespace

Result<Cameras> ParseCameras(std::string_view text, const std::string& source) {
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
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return ParseCameras(*text, path);
}

std::string FormatCameras(const Cameras& cameras, const std::string& comment) {
  std::string out;
  if (!comment.empty()) {
    LineCursor cursor(comment);
    std::string_view line;
    while (cursor.Next(&line)) {
      out += "# ";
      out += line;
      out += '\n';
    }
  }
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
