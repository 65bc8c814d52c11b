#include "psfm/io/lens_format.h"

#include <cmath>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {

std::string FormatLenses(const std::vector<LensEntry>& lenses, const std::string& comment) {
  std::string out;
  AppendCommentLines(&out, comment);
  out += "# " + std::to_string(lenses.size()) +
         " lenses, one per frame: x_d = c + (x_u - c) (1 + k1 rho^2 + k2 rho^4), "
         "rho = |x_u - c| / unit, pixels\n";
  out += "# frame cx cy unit k1 k2\n";
  for (const LensEntry& e : lenses) {
    out += std::to_string(e.frame);
    for (double v : {e.lens.centre.x(), e.lens.centre.y(), e.lens.unit, e.lens.k1, e.lens.k2}) {
      out += ' ';
      AppendDouble(&out, v);
    }
    out += '\n';
  }
  return out;
}

Status WriteLenses(const std::string& path, const std::vector<LensEntry>& lenses,
                   const std::string& comment) {
  return WriteStringToFile(path, FormatLenses(lenses, comment));
}

Result<std::vector<LensEntry>> ParseLenses(std::string_view text, const std::string& source) {
  LineCursor cursor(text);
  std::vector<LensEntry> lenses;
  std::string_view line;
  while (cursor.Next(&line)) {
    const std::size_t hash = line.find('#');
    const std::vector<std::string_view> fields =
        SplitFields(hash == std::string_view::npos ? line : line.substr(0, hash));
    if (fields.empty()) continue;
    const long long n = cursor.line_number();
    if (fields.size() != 6) {
      return Status::InvalidInput(LocatedMessage(
          source, n, "expected FRAME CX CY UNIT K1 K2, found " + std::to_string(fields.size()) +
                         " fields"));
    }
    LensEntry e;
    if (!ParseInt64(fields[0], &e.frame)) {
      return Status::InvalidInput(
          LocatedMessage(source, n, "the frame is not an integer: " + Quote(fields[0])));
    }
    double v[5];
    if (Status s = ParseFiniteValues(fields, 5, 2, source, n, v); !s.ok()) return s;
    if (!(v[2] > 0.0)) {
      return Status::InvalidInput(LocatedMessage(source, n, "the unit must be > 0"));
    }
    e.lens.centre = Vec2(v[0], v[1]);
    e.lens.unit = v[2];
    e.lens.k1 = v[3];
    e.lens.k2 = v[4];
    lenses.push_back(e);
  }
  if (lenses.empty()) {
    return Status::InvalidInput(LocatedMessage(source, cursor.line_number(), "no lens"));
  }
  return lenses;
}

Result<std::vector<LensEntry>> ReadLenses(const std::string& path) {
  return ReadAndParse(path, ParseLenses);
}

}  // namespace psfm::io
