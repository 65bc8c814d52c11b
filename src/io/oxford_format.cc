#include "psfm/io/oxford_format.h"

#include <cstdio>
#include <filesystem>
#include <limits>

#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kMatchesSuffix = "nview-corners";

// Every content line of `text` holds exactly `columns` numbers; they are
// appended to `values` row after row. `what` names a row in messages.
Status ParseNumberRows(std::string_view text, const std::string& source, std::size_t columns,
                       const char* what, std::vector<double>* values,
                       std::vector<std::int32_t>* lines = nullptr) {
  LineCursor cursor(text);
  std::string_view line;
  while (cursor.NextContent(&line)) {
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() != columns) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "expected " + std::string(what) + " (" + std::to_string(columns) + " numbers), found " +
              std::to_string(fields.size()) + " fields"));
    }
    for (std::string_view field : fields) {
      double v = 0.0;
      if (!ParseDouble(field, &v)) {
        return Status::InvalidInput(
            LocatedMessage(source, cursor.line_number(), "not a number: " + Quote(field)));
      }
      values->push_back(v);
    }
    if (lines) lines->push_back(static_cast<std::int32_t>(cursor.line_number()));
  }
  return Status::Ok();
}

// "house." + 3 + ".corners" -> "house.003.corners".
std::string ViewFileName(const std::string& prefix, int number, const char* extension) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%03d", number);
  return prefix + digits + extension;
}

// How the per-view files of one set are named and where they are.
struct OxfordLayout {
  fs::path folder;     // holds the matches and the corners files
  std::string prefix;  // "house." or ""
  int first_view = 0;  // the number in the name of view 0's files: 0 or 1

  std::string ViewStem(int view) const { return ViewFileName(prefix, first_view + view, ""); }
  fs::path CornersPath(int view) const {
    return folder / ViewFileName(prefix, first_view + view, ".corners");
  }
};

Result<OxfordLayout> FindLayout(const std::string& matches_path) {
  const fs::path path(matches_path);
  const std::string name = path.filename().string();
  if (name.size() < kMatchesSuffix.size() ||
      name.compare(name.size() - kMatchesSuffix.size(), kMatchesSuffix.size(), kMatchesSuffix) != 0) {
    return Status::InvalidInput(LocatedMessage(
        matches_path, 0,
        "an Oxford matches file is named '<prefix>nview-corners'; the name gives the prefix of "
        "the per-view corners files"));
  }
  OxfordLayout layout;
  layout.folder = path.parent_path();
  layout.prefix = name.substr(0, name.size() - kMatchesSuffix.size());
  // The house numbers its views from 0, Merton from 1: whichever first file exists.
  for (int first : {0, 1}) {
    layout.first_view = first;
    if (FileExists(layout.CornersPath(0).string())) return layout;
  }
  return Status::IoError(LocatedMessage(
      matches_path, 0,
      "no corners file for the first view beside it: looked for " +
          (layout.folder / ViewFileName(layout.prefix, 0, ".corners")).string() + " and " +
          (layout.folder / ViewFileName(layout.prefix, 1, ".corners")).string()));
}

Result<OxfordCorners> ReadCorners(const std::string& path, const std::string& name) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  Result<OxfordCorners> corners = ParseOxfordCorners(*text, path);
  if (corners.ok()) corners->name = name;
  return corners;
}

// One P file per view, all in one of the folders the two sets use, or none.
Status ReadCameras(const OxfordLayout& layout, int num_views, Cameras* cameras) {
  for (const fs::path& folder : {layout.folder, layout.folder / ".." / "3D"}) {
    auto camera_path = [&](int view) {
      return (folder / ViewFileName(layout.prefix, layout.first_view + view, ".P")).string();
    };
    int found = 0;
    for (int v = 0; v < num_views; ++v) found += FileExists(camera_path(v));
    if (found == 0) continue;
    for (int v = 0; v < num_views; ++v) {
      if (!FileExists(camera_path(v))) {
        return Status::InvalidInput(LocatedMessage(
            camera_path(v), 0,
            "missing, while " + std::to_string(found) + " of the " + std::to_string(num_views) +
                " views have a P file: ground truth covers all views or none"));
      }
    }
    for (int v = 0; v < num_views; ++v) {
      Result<std::string> text = ReadFileToString(camera_path(v));
      if (!text.ok()) return text.status();
      Result<Mat34> P = ParseOxfordCamera(*text, camera_path(v));
      if (!P.ok()) return P.status();
      cameras->push_back(*P);
    }
    return Status::Ok();
  }
  return Status::Ok();
}

// The 3D point of every matches row, when a p3d file is there.
Status ReadPoints(const OxfordLayout& layout, const OxfordMatches& matches, GroundTruth* truth) {
  for (const fs::path& folder : {layout.folder / ".." / "3D", layout.folder}) {
    const std::string path = (folder / (layout.prefix + "p3d")).string();
    if (!FileExists(path)) continue;
    Result<std::string> text = ReadFileToString(path);
    if (!text.ok()) return text.status();
    Result<Points3> points = ParseOxfordPoints(*text, path);
    if (!points.ok()) return points.status();
    if (points->cols() != matches.num_rows()) {
      return Status::InvalidInput(LocatedMessage(
          path, 0,
          "has " + std::to_string(points->cols()) + " points for the " +
              std::to_string(matches.num_rows()) + " lines of the matches file (one point a line)"));
    }
    truth->points = std::move(*points);
    truth->point_labels.resize(matches.num_rows());
    for (std::int64_t i = 0; i < matches.num_rows(); ++i) truth->point_labels[i] = i;
    return Status::Ok();
  }
  return Status::Ok();
}

}  // namespace

Result<OxfordMatches> ParseOxfordMatches(std::string_view text, const std::string& source) {
  OxfordMatches matches;
  LineCursor cursor(text);
  std::string_view line;
  long long first_line = 0;
  while (cursor.NextContent(&line)) {
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      return Status::InvalidInput(LocatedMessage(source, cursor.line_number(), "too many fields"));
    }
    if (matches.lines.empty()) {
      matches.num_views = static_cast<int>(fields.size());
      first_line = cursor.line_number();
    } else if (static_cast<int>(fields.size()) != matches.num_views) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "has " + std::to_string(fields.size()) + " fields, line " + std::to_string(first_line) +
              " has " + std::to_string(matches.num_views) + " (one per view)"));
    }
    for (std::size_t v = 0; v < fields.size(); ++v) {
      std::int64_t index = -1;
      if (fields[v] != "*") {
        if (!ParseInt64(fields[v], &index)) {
          return Status::InvalidInput(LocatedMessage(
              source, cursor.line_number(),
              "view " + std::to_string(v) + ": expected a corner index or '*', found " +
                  Quote(fields[v])));
        }
        if (index < 0) {
          return Status::InvalidInput(LocatedMessage(
              source, cursor.line_number(),
              "view " + std::to_string(v) + ": negative corner index " + std::to_string(index)));
        }
      }
      matches.corners.push_back(index);
    }
    matches.lines.push_back(static_cast<std::int32_t>(cursor.line_number()));
  }
  if (matches.lines.empty()) {
    return Status::InvalidInput(LocatedMessage(
        source, cursor.line_number(), "empty: expected one line of corner indices per 3D point"));
  }
  return matches;
}

Result<OxfordCorners> ParseOxfordCorners(std::string_view text, const std::string& source) {
  std::vector<double> xy;
  if (Status s = ParseNumberRows(text, source, 2, "a corner 'x y'", &xy); !s.ok()) return s;
  OxfordCorners corners;
  corners.source = source;
  corners.x.reserve(xy.size() / 2);
  corners.y.reserve(xy.size() / 2);
  for (std::size_t k = 0; k < xy.size(); k += 2) {
    corners.x.push_back(xy[k]);
    corners.y.push_back(xy[k + 1]);
  }
  return corners;
}

Result<Mat34> ParseOxfordCamera(std::string_view text, const std::string& source) {
  std::vector<double> values;
  std::vector<std::int32_t> lines;
  if (Status s = ParseNumberRows(text, source, 4, "a row of the 3x4 camera", &values, &lines);
      !s.ok()) {
    return s;
  }
  if (lines.size() != 3) {
    return Status::InvalidInput(LocatedMessage(
        source, lines.size() > 3 ? lines[3] : 0,
        "expected 3 rows of 4 numbers (a 3x4 camera), found " + std::to_string(lines.size())));
  }
  Mat34 P;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) P(r, c) = values[4 * r + c];
  }
  return P;
}

Result<Points3> ParseOxfordPoints(std::string_view text, const std::string& source) {
  std::vector<double> values;
  if (Status s = ParseNumberRows(text, source, 3, "a point 'X Y Z'", &values); !s.ok()) return s;
  Points3 points(3, static_cast<Eigen::Index>(values.size() / 3));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    for (int r = 0; r < 3; ++r) points(r, i) = values[3 * i + r];
  }
  return points;
}

Result<RawTracks> AssembleOxford(const OxfordMatches& matches,
                                 const std::vector<OxfordCorners>& views,
                                 const std::string& matches_source) {
  if (static_cast<int>(views.size()) != matches.num_views) {
    return Status::InvalidInput(LocatedMessage(
        matches_source, matches.lines.empty() ? 0 : matches.lines.front(),
        "lines have " + std::to_string(matches.num_views) + " fields (views), but " +
            std::to_string(views.size()) + " corners files were given"));
  }
  RawTracks raw;
  raw.source = matches_source;
  raw.format = "oxford";
  raw.frames.resize(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    raw.frames[v].label = static_cast<std::int64_t>(v);
    raw.frames[v].name = views[v].name;
  }
  for (std::int64_t row = 0; row < matches.num_rows(); ++row) {
    for (int v = 0; v < matches.num_views; ++v) {
      const std::int64_t k = matches.corner(row, v);
      if (k < 0) continue;
      if (k >= views[v].size()) {
        return Status::InvalidInput(LocatedMessage(
            matches_source, matches.lines[row],
            "view " + std::to_string(v) + ": corner " + std::to_string(k) + " does not exist: " +
                views[v].source + " has " + std::to_string(views[v].size()) + " corners"));
      }
      raw.observations.push_back({views[v].x[k], views[v].y[k], row, static_cast<std::int32_t>(v),
                                  matches.lines[row]});
    }
  }
  return raw;
}

Result<RawTracks> ReadOxford(const std::string& path) {
  Result<OxfordLayout> layout = FindLayout(path);
  if (!layout.ok()) return layout.status();
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  Result<OxfordMatches> matches = ParseOxfordMatches(*text, path);
  if (!matches.ok()) return matches.status();

  std::vector<OxfordCorners> views;
  for (int v = 0; v < matches->num_views; ++v) {
    const std::string corners_path = layout->CornersPath(v).string();
    if (!FileExists(corners_path)) {
      return Status::InvalidInput(LocatedMessage(
          path, matches->lines.front(),
          "lines have " + std::to_string(matches->num_views) + " fields (views), but the corners file of view " +
              std::to_string(v) + " is missing: " + corners_path));
    }
    Result<OxfordCorners> corners = ReadCorners(corners_path, layout->ViewStem(v));
    if (!corners.ok()) return corners.status();
    views.push_back(std::move(*corners));
  }
  Result<RawTracks> raw = AssembleOxford(*matches, views, path);
  if (!raw.ok()) return raw;
  if (Status s = ReadCameras(*layout, matches->num_views, &raw->ground_truth.cameras); !s.ok()) {
    return s;
  }
  if (Status s = ReadPoints(*layout, *matches, &raw->ground_truth); !s.ok()) return s;
  return raw;
}

bool HasOxfordViewFiles(const std::string& path) { return FindLayout(path).ok(); }

}  // namespace psfm::io
