#include "psfm/io/colmap_database_writer.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

constexpr std::int64_t kMaxImages = 2147483647;

// COLMAP's tables, the columns psfm reads and those COLMAP requires.
constexpr const char* kSchema = R"(
CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model INTEGER NOT NULL,
  width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB,
  prior_focal_length INTEGER NOT NULL);
CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT NULL UNIQUE,
  camera_id INTEGER NOT NULL,
  CONSTRAINT image_id_check CHECK(image_id >= 0 and image_id < 2147483647),
  FOREIGN KEY(camera_id) REFERENCES cameras(camera_id));
CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB,
  FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB,
  FOREIGN KEY(image_id) REFERENCES images(image_id) ON DELETE CASCADE);
CREATE TABLE matches (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB);
CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
  cols INTEGER NOT NULL, data BLOB, config INTEGER NOT NULL, F BLOB, E BLOB, H BLOB, qvec BLOB,
  tvec BLOB);
)";

struct Closer {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct Finalizer {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Statement = std::unique_ptr<sqlite3_stmt, Finalizer>;

Status Failed(const std::string& path, sqlite3* db, const std::string& what) {
  return Status::IoError(LocatedMessage(path, 0, what + ": " + sqlite3_errmsg(db)));
}

}  // namespace

Status WriteColmapDatabase(const std::string& path, const ColmapDatabaseContents& contents) {
  if (FileExists(path)) {
    return Status::IoError(LocatedMessage(path, 0, "exists: a database is only ever written new"));
  }
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                                 nullptr);
  std::unique_ptr<sqlite3, Closer> db(raw);
  if (rc != SQLITE_OK) return Failed(path, raw, "cannot create");
  if (sqlite3_exec(raw, kSchema, nullptr, nullptr, nullptr) != SQLITE_OK ||
      sqlite3_exec(raw, "BEGIN", nullptr, nullptr, nullptr) != SQLITE_OK) {
    return Failed(path, raw, "cannot create COLMAP's tables");
  }
  auto prepare = [&](const char* sql, Statement* statement) {
    sqlite3_stmt* s = nullptr;
    const bool ok = sqlite3_prepare_v2(raw, sql, -1, &s, nullptr) == SQLITE_OK;
    statement->reset(s);
    return ok;
  };
  auto step = [&](Statement& s) {
    const bool ok = sqlite3_step(s.get()) == SQLITE_DONE;
    sqlite3_reset(s.get());
    sqlite3_clear_bindings(s.get());
    return ok;
  };
  Statement camera, image, keypoints, matches, geometry;
  if (!prepare("INSERT INTO cameras VALUES (?, ?, ?, ?, ?, ?)", &camera) ||
      !prepare("INSERT INTO images VALUES (?, ?, ?)", &image) ||
      !prepare("INSERT INTO keypoints VALUES (?, ?, 2, ?)", &keypoints) ||
      !prepare("INSERT INTO matches VALUES (?, ?, 2, ?)", &matches) ||
      !prepare("INSERT INTO two_view_geometries VALUES (?, ?, 2, ?, 2, NULL, NULL, NULL, NULL, NULL)",
               &geometry)) {
    return Failed(path, raw, "cannot prepare the inserts");
  }
  for (const auto& c : contents.cameras) {
    sqlite3_bind_int64(camera.get(), 1, c.id);
    sqlite3_bind_int(camera.get(), 2, c.model);
    sqlite3_bind_int(camera.get(), 3, c.width);
    sqlite3_bind_int(camera.get(), 4, c.height);
    sqlite3_bind_blob(camera.get(), 5, c.params.data(),
                      static_cast<int>(c.params.size() * sizeof(double)), SQLITE_STATIC);
    sqlite3_bind_int(camera.get(), 6, c.prior_focal_length ? 1 : 0);
    if (!step(camera)) return Failed(path, raw, "camera " + std::to_string(c.id));
  }
  for (const auto& i : contents.images) {
    sqlite3_bind_int64(image.get(), 1, i.id);
    sqlite3_bind_text(image.get(), 2, i.name.c_str(), -1, SQLITE_STATIC);
    sqlite3_bind_int64(image.get(), 3, i.camera_id);
    if (!step(image)) return Failed(path, raw, "image " + std::to_string(i.id));
    sqlite3_bind_int64(keypoints.get(), 1, i.id);
    sqlite3_bind_int64(keypoints.get(), 2, static_cast<std::int64_t>(i.xy.size() / 2));
    sqlite3_bind_blob(keypoints.get(), 3, i.xy.data(), static_cast<int>(i.xy.size() * sizeof(float)),
                      SQLITE_STATIC);
    if (!step(keypoints)) return Failed(path, raw, "keypoints of image " + std::to_string(i.id));
  }
  std::vector<std::uint32_t> data;
  for (const auto& p : contents.pairs) {
    data.clear();
    for (const auto& [a, b] : p.matches) {
      data.push_back(a);
      data.push_back(b);
    }
    const std::int64_t pair_id = p.image_id1 * kMaxImages + p.image_id2;
    const auto rows = static_cast<std::int64_t>(p.matches.size());
    const int bytes = static_cast<int>(data.size() * sizeof(std::uint32_t));
    for (Statement* s : {&matches, &geometry}) {
      if (s == &geometry && !p.verified) continue;
      sqlite3_bind_int64(s->get(), 1, pair_id);
      sqlite3_bind_int64(s->get(), 2, rows);
      sqlite3_bind_blob(s->get(), 3, data.data(), bytes, SQLITE_STATIC);
      if (!step(*s)) return Failed(path, raw, "matches of pair " + std::to_string(pair_id));
    }
  }
  if (sqlite3_exec(raw, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
    return Failed(path, raw, "cannot commit");
  }
  return Status::Ok();
}

ColmapDatabaseContents ColmapDatabaseFromTracks(const Tracks& tracks, double focal_length) {
  ColmapDatabaseContents out;
  const int F = tracks.num_frames();
  // Keypoint index of each observation in its frame.
  std::vector<std::uint32_t> keypoint(static_cast<std::size_t>(tracks.num_observations()));
  for (FrameIndex f = 0; f < F; ++f) {
    const FrameInfo& info = tracks.frame_info(f);
    ColmapDatabaseContents::Image image;
    image.id = f + 1;
    image.name = info.name.empty() ? "frame_" + std::to_string(f) + ".png" : info.name;
    image.camera_id = f + 1;
    double max_x = 1.0, max_y = 1.0, sum_x = 0.0, sum_y = 0.0;
    const auto observations = tracks.frame_observations(f);
    for (const Observation& o : observations) {
      keypoint[static_cast<std::size_t>(&o - tracks.observations().begin())] =
          static_cast<std::uint32_t>(image.xy.size() / 2);
      image.xy.push_back(static_cast<float>(o.x + 0.5));
      image.xy.push_back(static_cast<float>(o.y + 0.5));
      max_x = std::max(max_x, o.x + 1.0);
      max_y = std::max(max_y, o.y + 1.0);
      sum_x += o.x;
      sum_y += o.y;
    }
    ColmapDatabaseContents::Camera camera;
    camera.id = f + 1;
    camera.model = 0;
    const bool sized = info.width > 0 && info.height > 0;
    camera.width = sized ? info.width : static_cast<int>(std::ceil(max_x));
    camera.height = sized ? info.height : static_cast<int>(std::ceil(max_y));
    const double n = std::max<double>(1.0, static_cast<double>(observations.size()));
    camera.params = {focal_length, sized ? 0.5 * info.width : sum_x / n + 0.5,
                     sized ? 0.5 * info.height : sum_y / n + 0.5};
    out.cameras.push_back(camera);
    out.images.push_back(std::move(image));
  }
  std::map<std::pair<FrameIndex, FrameIndex>, std::vector<std::pair<std::uint32_t, std::uint32_t>>>
      pairs;
  for (TrackIndex t = 0; t < tracks.num_tracks(); ++t) {
    const auto indices = tracks.track_observations(t);
    for (std::size_t a = 0; a < indices.size(); ++a) {
      for (std::size_t b = a + 1; b < indices.size(); ++b) {
        const Observation& oa = tracks.observation(indices[a]);
        const Observation& ob = tracks.observation(indices[b]);
        pairs[{oa.frame, ob.frame}].emplace_back(keypoint[static_cast<std::size_t>(indices[a])],
                                                 keypoint[static_cast<std::size_t>(indices[b])]);
      }
    }
  }
  for (auto& [frames, matches] : pairs) {
    out.pairs.push_back({frames.first + 1, frames.second + 1, std::move(matches), true});
  }
  return out;
}

}  // namespace psfm::io
