#include "psfm/io/points_format.h"

#include <cmath>
#include <vector>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {

Result<Points3> ParseGroundTruthPoints(std::string_view text, const std::string& source) {
  std::vector<double> values;
  LineCursor cursor(text);
  std::string_view line;
  while (cursor.NextContent(&line)) {
    const std::vector<std::string_view> fields = SplitFields(line);
    if (fields.size() != 3) {
      return Status::InvalidInput(LocatedMessage(
          source, cursor.line_number(),
          "expected a point 'X Y Z' (3 numbers), found " + std::to_string(fields.size()) +
              " fields"));
    }
    for (std::string_view field : fields) {
      double v = 0.0;
      if (!ParseDouble(field, &v)) {
        return Status::InvalidInput(LocatedMessage(source, cursor.line_number(),
                                                   "not a number: " + Quote(field)));
      }
      if (!std::isfinite(v)) {
        return Status::InvalidInput(LocatedMessage(
            source, cursor.line_number(), "non-finite coordinate " + Quote(field)));
      }
      values.push_back(v);
    }
  }
  if (values.empty()) return Status::InvalidInput(LocatedMessage(source, 0, "no points"));
  Points3 points(3, static_cast<Eigen::Index>(values.size() / 3));
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    for (int r = 0; r < 3; ++r) points(r, j) = values[3 * static_cast<std::size_t>(j) + r];
  }
  return points;
}

Result<Points3> ReadGroundTruthPoints(const std::string& path) {
  return ReadAndParse(path, ParseGroundTruthPoints);
}

}  // namespace psfm::io
