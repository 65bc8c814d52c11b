#include "psfm/io/bal_format.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <bzlib.h>
#include <Eigen/Geometry>

#include "psfm/geometry/radial_distortion.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

constexpr int kValuesPerCamera = 9;
constexpr int kValuesPerPoint = 3;

std::string Bzip2ErrorName(int code) {
  switch (code) {
    case BZ_DATA_ERROR: return "corrupt data (BZ_DATA_ERROR)";
    case BZ_DATA_ERROR_MAGIC: return "not a bzip2 stream (BZ_DATA_ERROR_MAGIC)";
    case BZ_MEM_ERROR: return "out of memory (BZ_MEM_ERROR)";
    case BZ_PARAM_ERROR: return "bad parameters (BZ_PARAM_ERROR)";
    default: return "error code " + std::to_string(code);
  }
}

// The whole of one or more concatenated bzip2 streams (as pbzip2 writes them),
// growing the output only as it is produced and never past kMaxInputBytes.
Result<std::string> DecompressBzip2(std::string_view data, const std::string& source) {
  // bz_stream counts in unsigned int: feed and drain it in chunks below that.
  constexpr std::size_t kChunk = std::size_t{1} << 30;
  std::string out;
  out.resize(static_cast<std::size_t>(
      std::min<std::uint64_t>(std::max<std::uint64_t>(4 * std::uint64_t{data.size()}, 1 << 16),
                              kMaxInputBytes)));
  std::size_t produced = 0;
  std::size_t consumed = 0;
  auto fail = [&](const std::string& what) {
    return Status::InvalidInput(LocatedMessage(
        source, 0,
        "bzip2: " + what + " (after " + std::to_string(consumed) + " compressed bytes, " +
            std::to_string(produced) + " decompressed)"));
  };
  for (int stream_index = 0;; ++stream_index) {
    bz_stream stream{};
    if (BZ2_bzDecompressInit(&stream, 0, 0) != BZ_OK) return fail("cannot start decompression");
    int rc = BZ_OK;
    for (;;) {
      if (stream.avail_in == 0 && consumed < data.size()) {
        const std::size_t n = std::min(kChunk, data.size() - consumed);
        stream.next_in = const_cast<char*>(data.data() + consumed);
        stream.avail_in = static_cast<unsigned>(n);
        consumed += n;
      }
      if (produced == out.size()) {
        if (out.size() >= kMaxInputBytes) {
          BZ2_bzDecompressEnd(&stream);
          return fail("decompresses to more than " + std::to_string(kMaxInputBytes) + " bytes");
        }
        out.resize(static_cast<std::size_t>(
            std::min<std::uint64_t>(2 * std::uint64_t{out.size()}, kMaxInputBytes)));
      }
      const unsigned room = static_cast<unsigned>(std::min(kChunk, out.size() - produced));
      stream.next_out = out.data() + produced;
      stream.avail_out = room;
      const unsigned in_before = stream.avail_in;
      rc = BZ2_bzDecompress(&stream);
      produced += room - stream.avail_out;
      if (rc != BZ_OK) break;
      // No progress with room to write: with all input given, the stream stops
      // before its end marker (anything else would loop forever).
      if (stream.avail_in == in_before && stream.avail_out == room) {
        BZ2_bzDecompressEnd(&stream);
        return fail(stream.avail_in == 0 && consumed == data.size() ? "truncated stream"
                                                                    : "decompression stalls");
      }
    }
    consumed -= stream.avail_in;  // what the stream did not use belongs to the next
    BZ2_bzDecompressEnd(&stream);
    if (rc != BZ_STREAM_END) {
      return fail(stream_index == 0 ? Bzip2ErrorName(rc)
                                    : "stream " + std::to_string(stream_index + 1) + ": " +
                                          Bzip2ErrorName(rc));
    }
    if (consumed == data.size()) break;
    if (!LooksLikeBzip2(data.substr(consumed))) {
      return fail(std::to_string(data.size() - consumed) + " bytes of trailing garbage");
    }
  }
  out.resize(produced);
  return out;
}

// The numbers of a block that may put any number of them on a line.
class TokenStream {
 public:
  explicit TokenStream(LineCursor* lines) : lines_(lines) {}
  bool Next(std::string_view* token) {
    while (next_ == fields_.size()) {
      std::string_view line;
      if (!lines_->NextContent(&line)) return false;
      fields_ = SplitFields(line);
      next_ = 0;
    }
    *token = fields_[next_++];
    return true;
  }
  long long line_number() const { return lines_->line_number(); }

 private:
  LineCursor* lines_;
  std::vector<std::string_view> fields_;
  std::size_t next_ = 0;
};

struct BalCamera {
  Mat3 R;
  Vec3 t;
  double f = 0.0, k1 = 0.0, k2 = 0.0;
  std::int32_t distortion_line = 0;  // of k1, for messages
};

Mat3 RotationFromRodrigues(const Vec3& r) {
  const double angle = r.norm();
  // Below this the first-order form is exact to double precision.
  if (angle < 1e-8) {
    Mat3 R;
    R << 1, -r.z(), r.y(), r.z(), 1, -r.x(), -r.y(), r.x(), 1;
    return R;
  }
  return Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
}

std::string Count(std::int64_t n, const char* what) { return std::to_string(n) + " " + what; }

}  // namespace

bool LooksLikeBzip2(std::string_view data) {
  return data.size() >= 3 && data[0] == 'B' && data[1] == 'Z' && data[2] == 'h';
}

Result<RawTracks> ParseBal(std::string_view data, const std::string& source) {
  std::string decompressed;
  if (LooksLikeBzip2(data)) {
    Result<std::string> text = DecompressBzip2(data, source);
    if (!text.ok()) return text.status();
    decompressed = std::move(*text);
    data = decompressed;
  }
  LineCursor cursor(data);
  std::string_view line;
  if (!cursor.NextContent(&line)) {
    return Status::InvalidInput(LocatedMessage(source, cursor.line_number(),
                                               "empty: expected a header 'ncams npoints nobs'"));
  }
  const std::vector<std::string_view> header = SplitFields(line);
  std::int64_t num_cameras = 0, num_points = 0, num_obs = 0;
  if (header.size() != 3 || !ParseInt64(header[0], &num_cameras) ||
      !ParseInt64(header[1], &num_points) || !ParseInt64(header[2], &num_obs) ||
      num_cameras <= 0 || num_points <= 0 || num_obs < 0) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(),
        "expected a header 'ncams npoints nobs' (positive, positive, non-negative integers)"));
  }
  // An observation line takes at least 8 bytes ("0 0 0 0\n"), a number at
  // least 2: a header promising more than the text holds is refused before
  // anything is allocated by it.
  const std::int64_t size = static_cast<std::int64_t>(data.size());
  if (num_obs > size / 8 || num_cameras > size / (2 * kValuesPerCamera) ||
      num_points > size / (2 * kValuesPerPoint) ||
      8 * num_obs + 2 * (kValuesPerCamera * num_cameras + kValuesPerPoint * num_points) > size ||
      num_cameras > std::numeric_limits<std::int32_t>::max()) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(),
        "header declares " + Count(num_cameras, "cameras, ") + Count(num_points, "points, ") +
            Count(num_obs, "observations") + ": more than " + std::to_string(size) +
            " bytes of text can hold"));
  }

  RawTracks raw;
  raw.source = source;
  raw.format = "bal";
  raw.frames.resize(num_cameras);
  for (std::int64_t c = 0; c < num_cameras; ++c) raw.frames[c].label = c;
  raw.observations.reserve(num_obs);
  for (std::int64_t k = 0; k < num_obs; ++k) {
    if (!cursor.NextContent(&line)) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "ends after " + std::to_string(k) + " of the " + Count(num_obs, "observations") +
              " the header declares"));
    }
    const std::vector<std::string_view> fields = SplitFields(line);
    std::int64_t camera = 0, point = 0;
    double x = 0.0, y = 0.0;
    if (fields.size() != 4) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "expected an observation 'cam pt x y', found " + Count(fields.size(), "fields")));
    }
    if (!ParseInt64(fields[0], &camera) || !ParseInt64(fields[1], &point)) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "expected integer camera and point indices, found " + Quote(fields[0]) + " " +
              Quote(fields[1])));
    }
    if (camera < 0 || camera >= num_cameras) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "camera index " + std::to_string(camera) + " outside 0.." +
              std::to_string(num_cameras - 1)));
    }
    if (point < 0 || point >= num_points) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "point index " + std::to_string(point) + " outside 0.." + std::to_string(num_points - 1)));
    }
    for (int i : {2, 3}) {
      if (!ParseDouble(fields[i], i == 2 ? &x : &y)) {
        return Status::InvalidInput(
            LocatedMessage(source, cursor.line_number(), "not a number: " + Quote(fields[i])));
      }
    }
    raw.observations.push_back({x, y, point, static_cast<std::int32_t>(camera),
                                static_cast<std::int32_t>(cursor.line_number())});
  }

  TokenStream tokens(&cursor);
  const std::int64_t num_values = kValuesPerCamera * num_cameras + kValuesPerPoint * num_points;
  std::int64_t values_read = 0;
  auto next_value = [&](double* value, std::int32_t* line_of_value) -> Status {
    std::string_view token;
    if (!tokens.Next(&token)) {
      return Status::InvalidInput(LocatedMessage(
          source, tokens.line_number(),
          "ends after " + std::to_string(values_read) + " of the " + std::to_string(num_values) +
              " camera and point parameters (" + std::to_string(kValuesPerCamera) +
              " per camera, " + std::to_string(kValuesPerPoint) + " per point)"));
    }
    if (!ParseDouble(token, value)) {
      return Status::InvalidInput(
          LocatedMessage(source, tokens.line_number(), "not a number: " + Quote(token)));
    }
    ++values_read;
    if (line_of_value) *line_of_value = static_cast<std::int32_t>(tokens.line_number());
    return Status::Ok();
  };

  std::vector<BalCamera> cameras(num_cameras);
  for (BalCamera& camera : cameras) {
    double v[kValuesPerCamera];
    std::int32_t lines[kValuesPerCamera];
    for (int i = 0; i < kValuesPerCamera; ++i) {
      if (Status s = next_value(&v[i], &lines[i]); !s.ok()) return s;
      if (!std::isfinite(v[i])) {
        return Status::InvalidInput(
            LocatedMessage(source, lines[i], "camera parameters must be finite"));
      }
    }
    camera.R = RotationFromRodrigues(Vec3(v[0], v[1], v[2]));
    camera.t = Vec3(v[3], v[4], v[5]);
    camera.f = v[6];
    camera.k1 = v[7];
    camera.k2 = v[8];
    camera.distortion_line = lines[7];
    if (camera.f == 0.0) {
      return Status::InvalidInput(LocatedMessage(source, lines[6], "focal length 0"));
    }
  }
  Points3 points(3, num_points);
  for (std::int64_t j = 0; j < num_points; ++j) {
    for (int r = 0; r < kValuesPerPoint; ++r) {
      if (Status s = next_value(&points(r, j), nullptr); !s.ok()) return s;
    }
  }
  if (std::string_view extra; tokens.Next(&extra)) {
    return Status::InvalidInput(LocatedMessage(
        source, tokens.line_number(),
        "unexpected " + Quote(extra) + " after the " + std::to_string(num_values) +
            " parameters the header declares"));
  }

  for (RawObservation& o : raw.observations) {
    const BalCamera& camera = cameras[o.frame];
    const double distorted_radius = std::hypot(o.x, o.y) / std::abs(camera.f);
    // The pipeline undistorts with the current lens, which starts at the
    // file's: an observation that lens cannot undistort is refused here,
    // where its line is known. A NaN stays NaN for validation to report.
    double radius = 0.0;
    if (distorted_radius > 0.0 && std::isfinite(distorted_radius) &&
        !UndistortRadius(distorted_radius, camera.k1, camera.k2, &radius)) {
      return Status::InvalidInput(LocatedMessage(
          source, o.line,
          "cannot undistort: the radial distortion of camera " + std::to_string(o.frame) +
              " (k1 at line " + std::to_string(camera.distortion_line) +
              ") has no inverse at radius " + std::to_string(distorted_radius)));
    }
    o.y = -o.y;  // BAL's y is up
  }
  for (std::int64_t c = 0; c < num_cameras; ++c) {
    // ρ in focal lengths about the image centre, the origin of BAL's pixels.
    RadialDistortion lens;
    lens.unit = std::abs(cameras[c].f);
    lens.k1 = cameras[c].k1;
    lens.k2 = cameras[c].k2;
    raw.frames[c].lens = lens;
  }

  raw.ground_truth.cameras.reserve(cameras.size());
  for (const BalCamera& camera : cameras) {
    Mat34 Rt;
    Rt << camera.R, camera.t;
    raw.ground_truth.cameras.push_back(Vec3(camera.f, -camera.f, -1.0).asDiagonal() * Rt);
  }
  raw.ground_truth.points = std::move(points);
  raw.ground_truth.point_labels.resize(num_points);
  for (std::int64_t j = 0; j < num_points; ++j) raw.ground_truth.point_labels[j] = j;
  return raw;
}

Result<RawTracks> ReadBal(const std::string& path) {
  return ReadAndParse(path, ParseBal);
}

}  // namespace psfm::io
