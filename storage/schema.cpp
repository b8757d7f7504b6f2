#include "storage/schema.h"

#include <array>
#include <string>

namespace omninav::storage {

namespace {

// Migration i (1-based) brings a file from version i-1 to version i.
constexpr std::array<std::string_view, kSchemaVersion> kMigrations = {
    // 1: the graph. AUTOINCREMENT so a removed node's id is never handed to a new place (logs and
    // other robots' exports keep meaning). CHECKs repeat the blob-size rules so even a hand edit
    // with the sqlite3 shell cannot store a node whose blobs disagree with their sizes.
    R"sql(
CREATE TABLE meta(
  key TEXT PRIMARY KEY NOT NULL,
  value TEXT NOT NULL
) STRICT;
CREATE TABLE nodes(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL UNIQUE,
  created_unix_ms INTEGER NOT NULL,
  pose_x_m REAL NOT NULL,
  pose_y_m REAL NOT NULL,
  pose_theta_rad REAL NOT NULL,
  panorama_png BLOB NOT NULL,
  panorama_width_px INTEGER NOT NULL CHECK(panorama_width_px >= 0),
  panorama_height_px INTEGER NOT NULL CHECK(panorama_height_px >= 0),
  feature_count INTEGER NOT NULL CHECK(feature_count >= 0),
  keypoint_stride_bytes INTEGER NOT NULL,
  keypoints BLOB NOT NULL CHECK(length(keypoints) = feature_count * keypoint_stride_bytes),
  descriptor_rows INTEGER NOT NULL CHECK(descriptor_rows = feature_count),
  descriptor_cols INTEGER NOT NULL,
  descriptors BLOB NOT NULL CHECK(length(descriptors) = descriptor_rows * descriptor_cols * 4),
  score REAL NOT NULL,
  histogram_bins INTEGER NOT NULL CHECK(histogram_bins >= 0),
  histogram BLOB NOT NULL CHECK(length(histogram) = histogram_bins * 4)
) STRICT;
CREATE TABLE edges(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  from_node INTEGER NOT NULL REFERENCES nodes(id) ON DELETE CASCADE,
  to_node INTEGER NOT NULL REFERENCES nodes(id) ON DELETE CASCADE,
  dx_m REAL NOT NULL,
  dy_m REAL NOT NULL,
  dtheta_rad REAL NOT NULL,
  cost REAL NOT NULL CHECK(cost >= 0),
  blocked INTEGER NOT NULL DEFAULT 0 CHECK(blocked IN (0, 1)),
  UNIQUE(from_node, to_node),
  CHECK(from_node <> to_node)
) STRICT;
CREATE INDEX edges_by_to ON edges(to_node);
)sql",
    // 2: capture conditions (day-mapped / night-queried needs to know which was which) and the
    // localization index (visual vocabulary + each node's word ids), so opening a large map does
    // not re-quantize every descriptor.
    R"sql(
ALTER TABLE nodes ADD COLUMN lighting TEXT NOT NULL DEFAULT '';
ALTER TABLE nodes ADD COLUMN mean_intensity REAL NOT NULL DEFAULT 0;
ALTER TABLE nodes ADD COLUMN capture_json TEXT NOT NULL DEFAULT '{}';
CREATE TABLE index_blobs(
  name TEXT PRIMARY KEY NOT NULL,
  data BLOB NOT NULL
) STRICT;
CREATE TABLE node_words(
  node_id INTEGER PRIMARY KEY REFERENCES nodes(id) ON DELETE CASCADE,
  vocabulary TEXT NOT NULL,
  word_count INTEGER NOT NULL CHECK(word_count >= 0),
  words BLOB NOT NULL CHECK(length(words) = word_count * 4)
) STRICT;
)sql",
};

struct TableShape {
  const char* table;
  std::array<const char*, 22> columns;  // nullptr-terminated
};

const TableShape kShapes[] = {
    {"meta", {"key", "value", nullptr}},
    {"nodes",
     {"id",
      "name",
      "created_unix_ms",
      "pose_x_m",
      "pose_y_m",
      "pose_theta_rad",
      "panorama_png",
      "panorama_width_px",
      "panorama_height_px",
      "feature_count",
      "keypoint_stride_bytes",
      "keypoints",
      "descriptor_rows",
      "descriptor_cols",
      "descriptors",
      "score",
      "histogram_bins",
      "histogram",
      "lighting",
      "mean_intensity",
      "capture_json",
      nullptr}},
    {"edges",
     {"id", "from_node", "to_node", "dx_m", "dy_m", "dtheta_rad", "cost", "blocked", nullptr}},
    {"index_blobs", {"name", "data", nullptr}},
    {"node_words", {"node_id", "vocabulary", "word_count", "words", nullptr}},
};

}  // namespace

Status Migrate(SqliteDb& db, int from_version, int to_version) {
  if (from_version < 0 || to_version > kSchemaVersion || from_version > to_version)
    return Status::Invalid("schema: cannot migrate from version " + std::to_string(from_version) +
                           " to " + std::to_string(to_version));
  if (from_version == to_version) return Status::Ok();
  auto tx = SqliteTransaction::Begin(db);
  if (!tx) return tx.take_status();
  for (int v = from_version + 1; v <= to_version; ++v) {
    if (Status s = db.Exec(kMigrations[static_cast<size_t>(v - 1)]); !s.ok())
      return Status(s.code(),
                    "schema migration to version " + std::to_string(v) + ": " + s.message());
  }
  if (from_version == 0) {
    if (Status s = db.Exec("PRAGMA application_id = " + std::to_string(kApplicationId)); !s.ok())
      return s;
  }
  if (Status s = db.Exec("PRAGMA user_version = " + std::to_string(to_version)); !s.ok()) return s;
  return tx->Commit();
}

Status CheckSchemaShape(SqliteDb& db) {
  for (const TableShape& shape : kShapes) {
    auto st = db.Prepare(std::string("SELECT name FROM pragma_table_info('") + shape.table + "')");
    if (!st) return st.take_status();
    std::string have;
    int n = 0;
    for (;;) {
      auto row = st->Step();
      if (!row) return row.take_status();
      if (!*row) break;
      have += "," + st->ColumnText(0) + ",";
      ++n;
    }
    if (n == 0) return Status(EILSEQ, std::string("table '") + shape.table + "' is missing");
    for (const char* const* c = shape.columns.data(); *c; ++c) {
      if (have.find(std::string(",") + *c + ",") == std::string::npos)
        return Status(EILSEQ,
                      std::string("table '") + shape.table + "' has no column '" + *c + "'");
    }
  }
  return Status::Ok();
}

}  // namespace omninav::storage
