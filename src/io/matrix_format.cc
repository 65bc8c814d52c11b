#include "psfm/io/matrix_format.h"

#include <cmath>

#include "psfm/core/check.h"
#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {

Result<RawTracks> ParseMatrix(std::string_view text, const std::string& source) {
  LineCursor cursor(text);
  std::string_view line;
  if (!cursor.NextContent(&line)) {
    return Status::InvalidInput(LocatedMessage(source, cursor.line_number(), "empty: expected a line 'F N'"));
  }
  const std::vector<std::string_view> header = SplitFields(line, true);
  std::int64_t F = 0, N = 0;
  if (header.size() != 2 || !ParseInt64(header[0], &F) || !ParseInt64(header[1], &N) || F <= 0 ||
      N <= 0) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(), "expected a header 'F N' (frames, tracks; positive integers)"));
  }
  // Every value takes at least two bytes ("1 "), so a header larger than the
  // file is a lie: refuse it before allocating anything by it.
  const std::int64_t bytes = static_cast<std::int64_t>(text.size());
  if (F > bytes || N > bytes || 2 * F > bytes / N) {  // divided, so nothing overflows
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(),
        "header declares " + std::to_string(F) + " frames x " + std::to_string(N) +
            " tracks, more values than a file of " + std::to_string(text.size()) + " bytes holds"));
  }

  RawTracks raw;
  raw.source = source;
  raw.format = "matrix";
  raw.frames.resize(F);
  for (std::int64_t f = 0; f < F; ++f) raw.frames[f].label = f;

  std::vector<double> xs(N);
  auto read_row = [&](std::int64_t row, std::vector<double>* values) -> Status {
    if (!cursor.NextContent(&line)) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "ends after " + std::to_string(row) + " of " + std::to_string(2 * F) + " rows"));
    }
    const std::vector<std::string_view> fields = SplitFields(line, true);
    if (static_cast<std::int64_t>(fields.size()) != N) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "row " + std::to_string(row) + " has " + std::to_string(fields.size()) +
              " values, the header says " + std::to_string(N)));
    }
    for (std::int64_t j = 0; j < N; ++j) {
      if (!ParseDouble(fields[j], &(*values)[j])) {
        return Status::InvalidInput(LocatedMessage(
            source, cursor.line_number(),
            "column " + std::to_string(j) + ": not a number: " + Quote(fields[j])));
      }
    }
    return Status::Ok();
  };

  std::vector<double> ys(N);
  for (std::int64_t f = 0; f < F; ++f) {
    if (Status s = read_row(2 * f, &xs); !s.ok()) return s;
    const long long line_x = cursor.line_number();
    if (Status s = read_row(2 * f + 1, &ys); !s.ok()) return s;
    for (std::int64_t j = 0; j < N; ++j) {
      const bool nx = std::isnan(xs[j]), ny = std::isnan(ys[j]);
      if (nx && ny) continue;
      if (nx != ny) {
        return Status::InvalidInput(LocatedMessage(
            source, nx ? line_x : cursor.line_number(),
            "frame " + std::to_string(f) + ", track " + std::to_string(j) +
                ": x and y must be missing (nan) together"));
      }
      raw.observations.push_back({xs[j], ys[j], j, static_cast<std::int32_t>(f),
                                  static_cast<std::int32_t>(line_x)});
    }
  }
  if (cursor.NextContent(&line)) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(),
        "unexpected content after the " + std::to_string(2 * F) + " rows the header declares"));
  }
  return raw;
}

Result<RawTracks> RawTracksFromMeasurementMatrix(const MatX& W, const std::string& source) {
  PSFM_CHECK_MSG(W.rows() > 0 && W.rows() % 2 == 0 && W.cols() > 0,
                 "a measurement matrix has 2F rows (F >= 1) and N >= 1 columns, not "
                     << W.rows() << " x " << W.cols());
  RawTracks raw;
  raw.source = source;
  raw.format = "matrix";
  const std::int64_t F = W.rows() / 2, N = W.cols();
  raw.frames.resize(static_cast<std::size_t>(F));
  for (std::int64_t f = 0; f < F; ++f) raw.frames[f].label = f;
  for (std::int64_t f = 0; f < F; ++f) {
    for (std::int64_t j = 0; j < N; ++j) {
      const double x = W(2 * f, j), y = W(2 * f + 1, j);
      const bool nx = std::isnan(x), ny = std::isnan(y);
      if (nx && ny) continue;
      if (nx != ny) {
        return Status::InvalidInput(source + ": frame " + std::to_string(f) + ", track " +
                                    std::to_string(j) + ": x and y must be missing (nan) together");
      }
      raw.observations.push_back({x, y, j, static_cast<std::int32_t>(f), 0});
    }
  }
  return raw;
}

Result<RawTracks> ReadMatrix(const std::string& path) {
  return ReadAndParse(path, ParseMatrix);
}

std::string FormatMatrix(const Tracks& tracks) {
  const int F = tracks.num_frames(), N = tracks.num_tracks();
  std::string out = "# psfm measurement matrix: F N, then 2F rows (x, y of each frame), nan = missing\n";
  out += std::to_string(F) + " " + std::to_string(N) + "\n";
  std::vector<double> row(N);
  for (int f = 0; f < F; ++f) {
    for (int c = 0; c < 2; ++c) {
      std::fill(row.begin(), row.end(), std::nan(""));
      for (const Observation& o : tracks.frame_observations(f)) row[o.track] = c == 0 ? o.x : o.y;
      for (int j = 0; j < N; ++j) {
        if (j) out += ' ';
        AppendDouble(&out, row[j]);
      }
      out += '\n';
    }
  }
  return out;
}

Status WriteMatrix(const std::string& path, const Tracks& tracks) {
  return WriteStringToFile(path, FormatMatrix(tracks));
}

}  // namespace psfm::io
