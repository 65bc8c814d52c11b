#include "psfm/io/colmap_database.h"

#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <numeric>
#include <unordered_map>
#include <vector>

#include "colmap_cameras.h"
#include "psfm/io/text_input.h"

namespace psfm::io {
namespace {

// COLMAP's pair_id = image_id1 * kMaxImages + image_id2.
constexpr std::int64_t kMaxImages = 2147483647;

Status Invalid(const std::string& source, const std::string& what) {
  return Status::InvalidInput(LocatedMessage(source, 0, what));
}

// One connection, closed on every path out.
class Database {
 public:
  explicit Database(std::string source) : source_(std::move(source)) {}
  ~Database() {
    if (db_) sqlite3_close(db_);
  }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  Status Open(const std::string& path) {
    const int rc = sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr);
    if (rc != SQLITE_OK) return Status::IoError(Error("cannot open"));
    return Status::Ok();
  }
  // The bytes must outlive the connection; SQLite only reads them.
  Status Deserialize(std::string_view bytes) {
    if (sqlite3_open_v2(":memory:", &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
      return Status::IoError(Error("cannot open an in-memory database"));
    }
    auto* data = reinterpret_cast<unsigned char*>(const_cast<char*>(bytes.data()));
    const auto size = static_cast<sqlite3_int64>(bytes.size());
    if (sqlite3_deserialize(db_, "main", data, size, size, SQLITE_DESERIALIZE_READONLY) !=
        SQLITE_OK) {
      return Invalid(source_, Error("not an SQLite database"));
    }
    return Status::Ok();
  }

  // Fails with a message naming the table when it is absent.
  Status RequireTable(const char* table) {
    bool found = false;
    Status s = Query("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = '" +
                         std::string(table) + "'",
                     [&](sqlite3_stmt*) {
                       found = true;
                       return Status::Ok();
                     });
    if (!s.ok()) return s;
    if (!found) {
      return Invalid(source_, std::string("not a COLMAP database: it has no table '") + table +
                                  "' (COLMAP's feature_extractor and matcher write one)");
    }
    return Status::Ok();
  }

  bool HasTable(const char* table) { return RequireTable(table).ok(); }

  // Runs `sql`, calling `row` for each result row; stops at its first failure.
  template <typename RowFn>
  Status Query(const std::string& sql, RowFn&& row) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
      return Invalid(source_, Error("cannot read it as a COLMAP database (" + sql + ")"));
    }
    Status status = Status::Ok();
    for (;;) {
      const int rc = sqlite3_step(statement);
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) {
        status = Invalid(source_, Error("reading it failed (" + sql + ")"));
        break;
      }
      status = row(statement);
      if (!status.ok()) break;
    }
    sqlite3_finalize(statement);
    return status;
  }

 private:
  std::string Error(const std::string& what) const {
    const char* message = db_ ? sqlite3_errmsg(db_) : "out of memory";
    return what + ": " + (message ? message : "unknown error");
  }

  std::string source_;
  sqlite3* db_ = nullptr;
};

// A blob column of rows x cols elements of `element_size` bytes; its size must
// match.
struct Blob {
  const unsigned char* data = nullptr;
  std::int64_t rows = 0, cols = 0;
};

Status ReadBlob(sqlite3_stmt* row, int rows_column, int cols_column, int data_column,
                std::size_t element_size, const std::string& source, const std::string& what,
                Blob* blob) {
  blob->rows = sqlite3_column_int64(row, rows_column);
  blob->cols = sqlite3_column_int64(row, cols_column);
  const std::int64_t bytes = sqlite3_column_bytes(row, data_column);
  blob->data = static_cast<const unsigned char*>(sqlite3_column_blob(row, data_column));
  if (blob->rows < 0 || blob->cols < 0 || blob->rows > (std::int64_t{1} << 40) ||
      blob->cols > 64 ||
      blob->rows * blob->cols * static_cast<std::int64_t>(element_size) != bytes) {
    return Invalid(source, what + ": its data blob holds " + std::to_string(bytes) +
                               " bytes, not rows x cols = " + std::to_string(blob->rows) + " x " +
                               std::to_string(blob->cols) + " elements of " +
                               std::to_string(element_size) + " bytes");
  }
  return Status::Ok();
}

template <typename T>
T Element(const Blob& blob, std::int64_t row, std::int64_t col) {
  T value;
  std::memcpy(&value, blob.data + (row * blob.cols + col) * sizeof(T), sizeof(T));
  return value;
}

struct Image {
  std::int64_t id = 0;
  std::string name;
  std::int64_t camera_id = 0;
  std::vector<float> xy;  // 2 per keypoint
  std::int64_t num_keypoints() const { return static_cast<std::int64_t>(xy.size() / 2); }
};

struct CameraRow {
  colmap::Camera camera;
  double focal_prior = 0.0;
};

struct Match {
  std::int64_t a = 0, b = 0;  // global keypoint indices
};

struct PairMatches {
  std::int32_t image1 = 0, image2 = 0;  // indices into the images
  std::vector<Match> matches;
};

Status ReadCameras(Database& db, const std::string& source,
                   std::unordered_map<std::int64_t, CameraRow>* cameras) {
  return db.Query(
      "SELECT camera_id, model, width, height, params, prior_focal_length FROM cameras",
      [&](sqlite3_stmt* row) -> Status {
        const std::int64_t id = sqlite3_column_int64(row, 0);
        const std::string where = "camera " + std::to_string(id);
        const int model_id = sqlite3_column_int(row, 1);
        const colmap::CameraModel* model = colmap::FindCameraModel(model_id);
        if (!model) {
          return Status::Unsupported(LocatedMessage(
              source, 0, where + ": camera model " + std::to_string(model_id) +
                             " is not supported (supported: " + colmap::SupportedModels() + ")"));
        }
        const int bytes = sqlite3_column_bytes(row, 4);
        if (bytes != model->num_params * static_cast<int>(sizeof(double))) {
          return Invalid(source, where + ": " + model->name + " takes " +
                                     std::to_string(model->num_params) +
                                     " float64 parameters, its params blob holds " +
                                     std::to_string(bytes) + " bytes");
        }
        double params[12];
        std::memcpy(params, sqlite3_column_blob(row, 4), static_cast<std::size_t>(bytes));
        const std::int64_t width = sqlite3_column_int64(row, 2);
        const std::int64_t height = sqlite3_column_int64(row, 3);
        if (width <= 0 || height <= 0 || width > (1 << 20) || height > (1 << 20)) {
          return Invalid(source, where + ": its size " + std::to_string(width) + " x " +
                                     std::to_string(height) + " is not an image's");
        }
        Result<colmap::Camera> camera = colmap::MakeCamera(
            *model, static_cast<int>(width), static_cast<int>(height), params);
        if (!camera.ok()) return Invalid(source, where + ": " + camera.status().message());
        CameraRow entry{*camera, 0.0};
        if (sqlite3_column_int(row, 5) != 0) entry.focal_prior = params[model->fx];
        if (!cameras->emplace(id, entry).second) {
          return Invalid(source, where + " appears twice in table 'cameras'");
        }
        return Status::Ok();
      });
}

Status ReadImages(Database& db, const std::string& source, std::vector<Image>* images) {
  Status s = db.Query("SELECT image_id, name, camera_id FROM images ORDER BY image_id",
                      [&](sqlite3_stmt* row) -> Status {
                        Image image;
                        image.id = sqlite3_column_int64(row, 0);
                        const unsigned char* name = sqlite3_column_text(row, 1);
                        if (name) image.name = reinterpret_cast<const char*>(name);
                        image.camera_id = sqlite3_column_int64(row, 2);
                        if (!images->empty() && images->back().id == image.id) {
                          return Invalid(source, "image " + std::to_string(image.id) +
                                                     " appears twice in table 'images'");
                        }
                        if (image.id <= 0 || image.id >= kMaxImages) {
                          return Invalid(source, "image_id " + std::to_string(image.id) +
                                                     " is outside COLMAP's 1 … 2^31 - 2");
                        }
                        images->push_back(std::move(image));
                        return Status::Ok();
                      });
  if (!s.ok()) return s;
  if (images->empty()) return Invalid(source, "no images in table 'images'");
  return Status::Ok();
}

std::string ImageName(const Image& image) {
  return "image " + std::to_string(image.id) + (image.name.empty() ? "" : " (" + image.name + ")");
}

Status ReadKeypoints(Database& db, const std::string& source,
                     const std::unordered_map<std::int64_t, std::int32_t>& index,
                     std::vector<Image>* images) {
  std::vector<bool> seen(images->size(), false);
  return db.Query("SELECT image_id, rows, cols, data FROM keypoints", [&](sqlite3_stmt* row) -> Status {
    const std::int64_t id = sqlite3_column_int64(row, 0);
    const auto it = index.find(id);
    if (it == index.end()) {
      return Invalid(source, "keypoints of image_id " + std::to_string(id) +
                                 ", which is not in table 'images'");
    }
    Image& image = (*images)[static_cast<std::size_t>(it->second)];
    const std::string where = "keypoints of " + ImageName(image);
    if (seen[static_cast<std::size_t>(it->second)]) return Invalid(source, where + " appear twice");
    seen[static_cast<std::size_t>(it->second)] = true;
    Blob blob;
    if (Status s = ReadBlob(row, 1, 2, 3, sizeof(float), source, where, &blob); !s.ok()) return s;
    if (blob.rows > 0 && blob.cols < 2) {
      return Invalid(source, where + ": " + std::to_string(blob.cols) +
                                 " columns, expected x y and the shape (2, 4 or 6)");
    }
    image.xy.resize(static_cast<std::size_t>(2 * blob.rows));
    for (std::int64_t k = 0; k < blob.rows; ++k) {
      image.xy[2 * k] = Element<float>(blob, k, 0);
      image.xy[2 * k + 1] = Element<float>(blob, k, 1);
    }
    return Status::Ok();
  });
}

Status ReadMatches(Database& db, const std::string& source, const char* table,
                   const std::vector<Image>& images,
                   const std::unordered_map<std::int64_t, std::int32_t>& index,
                   const std::vector<std::int64_t>& first_keypoint,
                   std::vector<PairMatches>* pairs) {
  const std::string sql = std::string("SELECT pair_id, rows, cols, data FROM ") + table;
  return db.Query(sql, [&](sqlite3_stmt* row) -> Status {
    const std::int64_t pair_id = sqlite3_column_int64(row, 0);
    const std::int64_t id2 = pair_id % kMaxImages, id1 = pair_id / kMaxImages;
    const auto i1 = index.find(id1), i2 = index.find(id2);
    std::string where = std::string(table) + " pair_id " + std::to_string(pair_id);
    if (pair_id < 0 || i1 == index.end() || i2 == index.end() || id1 >= id2) {
      return Invalid(source, where + ": images " + std::to_string(id1) + " and " +
                                 std::to_string(id2) + " are not two images of table 'images'");
    }
    const Image& a = images[static_cast<std::size_t>(i1->second)];
    const Image& b = images[static_cast<std::size_t>(i2->second)];
    where += " (" + ImageName(a) + ", " + ImageName(b) + ")";
    Blob blob;
    if (Status s = ReadBlob(row, 1, 2, 3, sizeof(std::uint32_t), source, where, &blob); !s.ok()) {
      return s;
    }
    if (blob.rows == 0) return Status::Ok();  // e.g. a pair that failed verification
    if (blob.cols != 2) {
      return Invalid(source, where + ": " + std::to_string(blob.cols) +
                                 " columns, expected 2 keypoint indices a match");
    }
    PairMatches pair{i1->second, i2->second, {}};
    pair.matches.reserve(static_cast<std::size_t>(blob.rows));
    for (std::int64_t k = 0; k < blob.rows; ++k) {
      const std::uint32_t ka = Element<std::uint32_t>(blob, k, 0);
      const std::uint32_t kb = Element<std::uint32_t>(blob, k, 1);
      if (ka >= a.num_keypoints() || kb >= b.num_keypoints()) {
        return Invalid(source, where + ", match " + std::to_string(k) + ": keypoint " +
                                   std::to_string(ka) + " of " + std::to_string(a.num_keypoints()) +
                                   " / " + std::to_string(kb) + " of " +
                                   std::to_string(b.num_keypoints()) + " does not exist");
      }
      pair.matches.push_back({first_keypoint[static_cast<std::size_t>(i1->second)] + ka,
                              first_keypoint[static_cast<std::size_t>(i2->second)] + kb});
    }
    pairs->push_back(std::move(pair));
    return Status::Ok();
  });
}

// Union–find over keypoints whose sets also keep the images they reach.
class KeypointSets {
 public:
  KeypointSets(std::int64_t num_keypoints, const std::vector<std::int32_t>* image_of,
               bool refuse_conflicts)
      : parent_(static_cast<std::size_t>(num_keypoints)),
        images_(refuse_conflicts ? static_cast<std::size_t>(num_keypoints) : 0),
        image_of_(image_of) {
    std::iota(parent_.begin(), parent_.end(), std::int64_t{0});
  }

  std::int64_t Find(std::int64_t k) {
    while (parent_[k] != k) {
      parent_[k] = parent_[parent_[k]];
      k = parent_[k];
    }
    return k;
  }

  // Joins the sets of a and b; when conflicts are refused, not if they reach
  // a common image (returns false then).
  bool Join(std::int64_t a, std::int64_t b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return true;
    if (images_.empty()) {  // conflicts are looked for afterwards
      parent_[std::max(a, b)] = std::min(a, b);
      return true;
    }
    if (Images(a).size() < Images(b).size()) std::swap(a, b);
    std::vector<std::int32_t>& big = Images(a);
    std::vector<std::int32_t>& small = Images(b);
    for (std::int32_t image : small) {
      if (std::binary_search(big.begin(), big.end(), image)) return false;
    }
    std::vector<std::int32_t> joined;
    joined.reserve(big.size() + small.size());
    std::merge(big.begin(), big.end(), small.begin(), small.end(), std::back_inserter(joined));
    big = std::move(joined);
    small = {};
    parent_[b] = a;
    return true;
  }

 private:
  // A root's images, sorted (kept only when conflicts are refused).
  std::vector<std::int32_t>& Images(std::int64_t root) {
    std::vector<std::int32_t>& images = images_[root];
    if (images.empty()) images.push_back((*image_of_)[root]);
    return images;
  }

  std::vector<std::int64_t> parent_;
  std::vector<std::vector<std::int32_t>> images_;
  const std::vector<std::int32_t>* image_of_;
};

Result<RawTracks> ReadDatabase(Database& db, const std::string& source,
                               const ColmapDatabaseOptions& options) {
  const bool verified = options.matches == ColmapDatabaseOptions::Matches::kVerified;
  const char* match_table = verified ? "two_view_geometries" : "matches";
  for (const char* table : {"cameras", "images", "keypoints", match_table}) {
    if (Status s = db.RequireTable(table); !s.ok()) {
      if (verified && std::strcmp(table, match_table) == 0 && db.HasTable("matches")) {
        return Invalid(source, "no table 'two_view_geometries' (the matches were not verified); "
                               "run COLMAP's matcher with geometric verification, or pass "
                               "--matches raw to use the unverified matches");
      }
      return s;
    }
  }
  std::unordered_map<std::int64_t, CameraRow> cameras;
  if (Status s = ReadCameras(db, source, &cameras); !s.ok()) return s;
  std::vector<Image> images;
  if (Status s = ReadImages(db, source, &images); !s.ok()) return s;
  std::unordered_map<std::int64_t, std::int32_t> index;
  for (std::size_t i = 0; i < images.size(); ++i) {
    index.emplace(images[i].id, static_cast<std::int32_t>(i));
  }
  if (Status s = ReadKeypoints(db, source, index, &images); !s.ok()) return s;

  RawTracks raw;
  raw.source = source;
  raw.format = "colmap-db";
  raw.frames.resize(images.size());
  std::vector<std::int64_t> first_keypoint(images.size() + 1, 0);
  for (std::size_t i = 0; i < images.size(); ++i) {
    const Image& image = images[i];
    const auto camera = cameras.find(image.camera_id);
    if (camera == cameras.end()) {
      return Invalid(source, ImageName(image) + ": camera_id " + std::to_string(image.camera_id) +
                                 " is not in table 'cameras'");
    }
    FrameInfo& frame = raw.frames[i];
    frame.label = image.id;
    frame.name = image.name;
    frame.width = camera->second.camera.width;
    frame.height = camera->second.camera.height;
    frame.lens = camera->second.camera.lens;
    frame.camera_id = image.camera_id;
    frame.focal_prior = camera->second.focal_prior;
    first_keypoint[i + 1] = first_keypoint[i] + image.num_keypoints();
  }

  std::vector<PairMatches> pairs;
  if (Status s = ReadMatches(db, source, match_table, images, index, first_keypoint, &pairs);
      !s.ok()) {
    return s;
  }
  // Strongest pairs first: where matches conflict, the better-supported
  // connection is the one kept. Ties by image order, for determinism.
  std::sort(pairs.begin(), pairs.end(), [](const PairMatches& a, const PairMatches& b) {
    if (a.matches.size() != b.matches.size()) return a.matches.size() > b.matches.size();
    return std::make_pair(a.image1, a.image2) < std::make_pair(b.image1, b.image2);
  });

  const std::int64_t num_keypoints = first_keypoint.back();
  std::vector<std::int32_t> image_of(static_cast<std::size_t>(num_keypoints));
  for (std::size_t i = 0; i < images.size(); ++i) {
    std::fill(image_of.begin() + first_keypoint[i], image_of.begin() + first_keypoint[i + 1],
              static_cast<std::int32_t>(i));
  }
  const bool split = options.conflicts == ColmapDatabaseOptions::Conflicts::kSplit;
  KeypointSets sets(num_keypoints, &image_of, split);
  std::vector<bool> matched(static_cast<std::size_t>(num_keypoints), false);
  std::int64_t num_matches = 0, refused = 0;
  for (const PairMatches& pair : pairs) {
    for (const Match& m : pair.matches) {
      ++num_matches;
      matched[m.a] = matched[m.b] = true;
      if (!sets.Join(m.a, m.b)) ++refused;
    }
  }

  // Components, numbered by their first keypoint; observations in frame order.
  std::vector<std::int64_t> track_of_root(static_cast<std::size_t>(num_keypoints), -1);
  std::vector<std::int64_t> component_size;
  std::vector<std::int64_t> label_of_keypoint(static_cast<std::size_t>(num_keypoints), -1);
  for (std::int64_t k = 0; k < num_keypoints; ++k) {
    if (!matched[k]) continue;
    const std::int64_t root = sets.Find(k);
    if (track_of_root[root] < 0) {
      track_of_root[root] = static_cast<std::int64_t>(component_size.size());
      component_size.push_back(0);
    }
    label_of_keypoint[k] = track_of_root[root];
    ++component_size[track_of_root[root]];
  }
  // A component with two keypoints in one image.
  std::vector<bool> conflicting(component_size.size(), false);
  std::vector<std::int32_t> last_image(component_size.size(), -1);
  for (std::int64_t k = 0; k < num_keypoints; ++k) {
    const std::int64_t t = label_of_keypoint[k];
    if (t < 0) continue;
    if (last_image[t] == image_of[k]) conflicting[t] = true;
    last_image[t] = image_of[k];
  }
  std::int64_t num_conflicting = 0, dropped_observations = 0;
  for (std::size_t t = 0; t < conflicting.size(); ++t) {
    if (!conflicting[t]) continue;
    ++num_conflicting;
    dropped_observations += component_size[t];
  }

  raw.observations.reserve(static_cast<std::size_t>(num_keypoints));
  for (std::size_t i = 0; i < images.size(); ++i) {
    for (std::int64_t k = first_keypoint[i]; k < first_keypoint[i + 1]; ++k) {
      const std::int64_t t = label_of_keypoint[k];
      if (t < 0 || conflicting[t]) continue;
      const std::int64_t local = k - first_keypoint[i];
      raw.observations.push_back(
          {images[i].xy[2 * local] - colmap::kPixelCentreShift,
           images[i].xy[2 * local + 1] - colmap::kPixelCentreShift, t,
           static_cast<std::int32_t>(i), 0});
    }
  }
  std::int64_t matched_keypoints = 0;
  for (bool m : matched) matched_keypoints += m ? 1 : 0;
  raw.reader_counts = {{"image_pairs", static_cast<std::int64_t>(pairs.size())},
                       {"matches", num_matches},
                       {"matched_keypoints", matched_keypoints},
                       {"components", static_cast<std::int64_t>(component_size.size())},
                       {"refused_matches", refused},
                       {"conflicting_tracks", num_conflicting},
                       {"conflicting_observations", dropped_observations}};
  return raw;
}


}  // namespace

const char* ToString(ColmapDatabaseOptions::Matches matches) { return EnumToName(matches); }

bool ParseColmapMatches(std::string_view name, ColmapDatabaseOptions::Matches* matches) {
  return ParseEnumName(name, matches);
}

const char* ToString(ColmapDatabaseOptions::Conflicts conflicts) { return EnumToName(conflicts); }

bool ParseColmapConflicts(std::string_view name, ColmapDatabaseOptions::Conflicts* conflicts) {
  return ParseEnumName(name, conflicts);
}

bool LooksLikeSqlite(std::string_view head) {
  static constexpr char kMagic[] = "SQLite format 3";  // and its terminating '\0'
  return head.size() >= sizeof(kMagic) && std::memcmp(head.data(), kMagic, sizeof(kMagic)) == 0;
}

Result<RawTracks> ReadColmapDatabase(const std::string& path, const ColmapDatabaseOptions& options) {
  Result<std::string> head = ReadFilePrefix(path, 16);
  if (!head.ok()) return head.status();
  if (!LooksLikeSqlite(*head)) {
    return Invalid(path, "not an SQLite database (no 'SQLite format 3' header), so not a COLMAP "
                         "database");
  }
  Database db(path);
  if (Status s = db.Open(path); !s.ok()) return Status::IoError(LocatedMessage(path, 0, s.message()));
  return ReadDatabase(db, path, options);
}

Result<RawTracks> ParseColmapDatabase(std::string_view bytes, const std::string& source,
                                      const ColmapDatabaseOptions& options) {
  if (!LooksLikeSqlite(bytes)) {
    return Invalid(source, "not an SQLite database (no 'SQLite format 3' header), so not a "
                           "COLMAP database");
  }
  Database db(source);
  if (Status s = db.Deserialize(bytes); !s.ok()) return s;
  return ReadDatabase(db, source, options);
}

}  // namespace psfm::io
