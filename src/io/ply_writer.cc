#include "psfm/io/ply_writer.h"

#include <cmath>

#include "psfm/io/number_format.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {
// |w| below this fraction of the point's norm counts as at infinity: dividing
// by it would put the point at an absurd distance.
constexpr double kInfinityRatio = 1e-12;

bool HasFinitePosition(const Vec4& X) {
  return X.allFinite() && std::abs(X(3)) > kInfinityRatio * X.norm();
}
}  // namespace

std::string FormatPly(const Points4& points, const std::vector<std::int64_t>& labels,
                      PlyWriteSummary* summary, const PlyExtras& extras) {
  PSFM_CHECK_MSG(labels.empty() || static_cast<Eigen::Index>(labels.size()) == points.cols(),
                 labels.size() << " labels for " << points.cols() << " points");
  PlyWriteSummary counts;
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    (HasFinitePosition(points.col(j)) ? counts.written : counts.skipped) += 1;
  }
  std::string out = "ply\nformat ascii 1.0\ncomment written by psfm\n";
  for (const std::string& comment : extras.comments) {
    std::string line = comment;
    for (char& c : line) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    out += "comment " + line + "\n";
  }
  out += "comment " + std::to_string(counts.skipped) +
         " points at infinity or not finite left out\n";
  std::int64_t centres = 0;
  for (const Vec3& c : extras.camera_centres) centres += c.allFinite() ? 1 : 0;
  if (!extras.camera_centres.empty()) {
    out += "comment the last " + std::to_string(centres) +
           " vertices are camera centres (track -1), in frame order\n";
  }
  out += "element vertex " + std::to_string(counts.written + centres) + "\n";
  out += "property double x\nproperty double y\nproperty double z\nproperty int track\nend_header\n";
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    const Vec4 X = points.col(j);
    if (!HasFinitePosition(X)) continue;
    for (int k = 0; k < 3; ++k) {
      AppendDouble(&out, X(k) / X(3));
      out += ' ';
    }
    out += std::to_string(labels.empty() ? static_cast<std::int64_t>(j) : labels[j]);
    out += '\n';
  }
  for (const Vec3& c : extras.camera_centres) {
    if (!c.allFinite()) continue;
    for (int k = 0; k < 3; ++k) {
      AppendDouble(&out, c(k));
      out += ' ';
    }
    out += "-1\n";
  }
  if (summary) *summary = counts;
  return out;
}

Status WritePly(const std::string& path, const Points4& points,
                const std::vector<std::int64_t>& labels, PlyWriteSummary* summary,
                const PlyExtras& extras) {
  return WriteStringToFile(path, FormatPly(points, labels, summary, extras));
}

}  // namespace psfm::io
