#include "storage/schema.h"

#include <array>
#include <span>
#include <string>

#include "storage/blob_codec.h"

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
    // 3: descriptors stored as uint8 where that is exact (every OpenCV SIFT descriptor: integers
    // 0..255 in floats; a node shrinks from ~104 KB to ~30 KB, and so does every commit), float32
    // otherwise (RootSIFT), told apart by descriptor_value_bytes. A CHECK cannot be altered in
    // SQLite, so the table is rebuilt (SQLite's "other kinds of table schema changes" procedure;
    // Migrate runs it with foreign_keys off and checks them before committing). onav_pack_
    // descriptors (below) fails the whole migration on a blob whose size disagrees with its
    // rows. The AUTOINCREMENT counter is carried over: removed ids stay retired.
    R"sql(
CREATE TABLE nodes_v3(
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
  descriptor_value_bytes INTEGER NOT NULL CHECK(descriptor_value_bytes IN (1, 4)),
  descriptors BLOB NOT NULL
    CHECK(length(descriptors) = descriptor_rows * descriptor_cols * descriptor_value_bytes),
  score REAL NOT NULL,
  histogram_bins INTEGER NOT NULL CHECK(histogram_bins >= 0),
  histogram BLOB NOT NULL CHECK(length(histogram) = histogram_bins * 4),
  lighting TEXT NOT NULL DEFAULT '',
  mean_intensity REAL NOT NULL DEFAULT 0,
  capture_json TEXT NOT NULL DEFAULT '{}'
) STRICT;
INSERT INTO nodes_v3(id, name, created_unix_ms, pose_x_m, pose_y_m, pose_theta_rad, panorama_png,
  panorama_width_px, panorama_height_px, feature_count, keypoint_stride_bytes, keypoints,
  descriptor_rows, descriptor_cols, descriptor_value_bytes, descriptors, score, histogram_bins,
  histogram, lighting, mean_intensity, capture_json)
SELECT id, name, created_unix_ms, pose_x_m, pose_y_m, pose_theta_rad, panorama_png,
  panorama_width_px, panorama_height_px, feature_count, keypoint_stride_bytes, keypoints,
  descriptor_rows, descriptor_cols,
  CASE WHEN descriptor_rows > 0 AND length(d) = descriptor_rows * descriptor_cols * 4 THEN 4 ELSE 1 END,
  d,
  score, histogram_bins, histogram, lighting, mean_intensity, capture_json
FROM (SELECT *, onav_pack_descriptors(id, descriptor_rows, descriptor_cols, descriptors) AS d
      FROM nodes) ORDER BY id;
UPDATE sqlite_sequence SET seq = max(seq, (SELECT seq FROM sqlite_sequence WHERE name = 'nodes'))
  WHERE name = 'nodes_v3';
DROP TABLE nodes;
ALTER TABLE nodes_v3 RENAME TO nodes;
)sql",
};

struct TableShape {
  const char* table;
  std::array<const char*, 23> columns;  // nullptr-terminated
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
      "descriptor_value_bytes",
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

// onav_pack_descriptors(id, rows, cols, float32 blob): the blob as uint8 when every value is an
// integer 0..255, else unchanged; an error naming the node when the blob's size disagrees with
// rows x cols (the migration then fails and leaves the file as it was).
void PackDescriptorsSql(sqlite3_context* ctx, int /*argc*/, sqlite3_value** argv) {
  const int64_t id = sqlite3_value_int64(argv[0]);
  const int64_t rows = sqlite3_value_int64(argv[1]);
  const int64_t cols = sqlite3_value_int64(argv[2]);
  const auto* data = static_cast<const uint8_t*>(sqlite3_value_blob(argv[3]));
  const int bytes = sqlite3_value_bytes(argv[3]);
  const std::span<const uint8_t> blob(data, data ? static_cast<size_t>(bytes) : 0);
  if (cols != kDescriptorCols || rows < 0 || rows > (1 << 24) ||
      static_cast<int64_t>(blob.size()) != rows * cols * 4) {
    const std::string msg = "node " + std::to_string(id) + ": descriptors blob is " +
                            std::to_string(blob.size()) + " bytes, expected " +
                            std::to_string(rows) + " x " + std::to_string(cols) + " x 4";
    sqlite3_result_error(ctx, msg.c_str(), -1);
    return;
  }
  if (blob.empty()) {
    sqlite3_result_zeroblob(ctx, 0);  // a NULL pointer would make the result NULL, not x''
  } else if (auto u8 = PackFloat32AsU8(blob)) {
    sqlite3_result_blob64(ctx, u8->data(), u8->size(), SQLITE_TRANSIENT);
  } else {
    sqlite3_result_blob64(ctx, blob.data(), blob.size(), SQLITE_TRANSIENT);
  }
}

Status RegisterPackDescriptors(SqliteDb& db) {
  const int rc = sqlite3_create_function_v2(db.get(), "onav_pack_descriptors", 4,
                                            SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr,
                                            PackDescriptorsSql, nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) return db.Error(rc, "register onav_pack_descriptors");
  return Status::Ok();
}

}  // namespace

Status Migrate(SqliteDb& db, int from_version, int to_version) {
  if (from_version < 0 || to_version > kSchemaVersion || from_version > to_version)
    return Status::Invalid("schema: cannot migrate from version " + std::to_string(from_version) +
                           " to " + std::to_string(to_version));
  if (from_version == to_version) return Status::Ok();
  if (Status s = RegisterPackDescriptors(db); !s.ok()) return s;
  // A table rebuild drops the old table, and with foreign keys on that would cascade into the
  // edges. The pragma is a no-op inside a transaction, so it is switched around it.
  auto fk = db.QueryInt("PRAGMA foreign_keys");
  if (!fk) return fk.take_status();
  if (Status s = db.Exec("PRAGMA foreign_keys = OFF"); !s.ok()) return s;
  struct RestoreForeignKeys {
    SqliteDb& db;
    int64_t was;
    ~RestoreForeignKeys() {
      (void)db.Exec(was ? "PRAGMA foreign_keys = ON" : "PRAGMA foreign_keys = OFF");
    }
  } restore{db, *fk};
  auto tx = SqliteTransaction::Begin(db);
  if (!tx) return tx.take_status();
  for (int v = from_version + 1; v <= to_version; ++v) {
    if (Status s = db.Exec(kMigrations[static_cast<size_t>(v - 1)]); !s.ok())
      return Status(s.code(),
                    "schema migration to version " + std::to_string(v) + ": " + s.message());
  }
  auto dangling = db.QueryInt("SELECT count(*) FROM pragma_foreign_key_check");
  if (!dangling) return dangling.take_status();
  if (*dangling > 0)
    return Status(EILSEQ, "schema migration: " + std::to_string(*dangling) +
                              " rows refer to missing nodes (foreign_key_check)");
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
