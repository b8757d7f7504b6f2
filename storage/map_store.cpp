#include "storage/map_store.h"

#include <sys/stat.h>

#include <chrono>

#include "storage/blob_codec.h"
#include "storage/schema.h"

namespace omninav::storage {

namespace {

constexpr const char* kNodeColumns =
    "id, name, created_unix_ms, pose_x_m, pose_y_m, pose_theta_rad, panorama_width_px, "
    "panorama_height_px, feature_count, keypoint_stride_bytes, keypoints, descriptor_rows, "
    "descriptor_cols, descriptors, score, histogram_bins, histogram, lighting, mean_intensity, "
    "capture_json, descriptor_value_bytes, panorama_png";

bool PathExists(const std::string& path) {
  struct stat st;
  return ::lstat(path.c_str(), &st) == 0;
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string NodeWhat(int64_t id) {
  return "node " + std::to_string(id);
}

// Binds the edge's columns to ?1..?8 of the edge INSERT.
Status BindEdge(SqliteStatement& st, const EdgeRecord& e, int64_t new_id) {
  const int64_t from = e.from_node == kNewNodeId ? new_id : e.from_node;
  const int64_t to = e.to_node == kNewNodeId ? new_id : e.to_node;
  if (Status s = st.BindInt(1, from); !s.ok()) return s;
  if (Status s = st.BindInt(2, to); !s.ok()) return s;
  if (Status s = st.BindDouble(3, e.dx_m); !s.ok()) return s;
  if (Status s = st.BindDouble(4, e.dy_m); !s.ok()) return s;
  if (Status s = st.BindDouble(5, e.dtheta_rad); !s.ok()) return s;
  if (Status s = st.BindDouble(6, e.cost); !s.ok()) return s;
  return st.BindInt(7, e.blocked ? 1 : 0);
}

constexpr const char* kInsertEdge =
    "INSERT INTO edges(from_node, to_node, dx_m, dy_m, dtheta_rad, cost, blocked) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)";

Status CheckEdge(const EdgeRecord& e) {
  if (!(e.cost >= 0))
    return Status::Invalid("edge cost must be >= 0 (got " + std::to_string(e.cost) + ")");
  if (e.from_node == e.to_node) return Status::Invalid("an edge cannot connect a node to itself");
  return Status::Ok();
}

Status NotFoundIfUnchanged(SqliteDb& db, const std::string& what) {
  if (db.changes() == 0) return Status(ENOENT, what + " not found");
  return Status::Ok();
}

}  // namespace

Result<MapStore> MapStore::Open(const std::string& path, const MapStoreOptions& options) {
  if (!PathExists(path)) {
    if (!options.create_if_missing || options.read_only)
      return Status(ENOENT, path + ": no map file here");
    if (Status s = CreateMapFile(path); !s.ok()) return s;
  }
  if (options.check == IntegrityCheck::kDeferred && !options.read_only)
    return Status::Invalid(path + ": a deferred integrity check is for read-only opens only");
  auto info = InspectMapFile(path, options.check);
  if (!info) return info.take_status();
  if (options.read_only && info->schema_version < kSchemaVersion)
    return Status(ENOTSUP, path + ": map schema version " + std::to_string(info->schema_version) +
                               " is older than " + std::to_string(kSchemaVersion) +
                               "; open it read-write once to migrate it");

  MapStore store;
  store.path_ = path;
  store.read_only_ = options.read_only;
  store.info_ = *info;
  auto db = SqliteDb::Open(path, options.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE);
  if (!db) return db.take_status();
  store.db_ = std::move(*db);
  if (Status s = store.Configure(); !s.ok()) return Status(s.code(), path + ": " + s.message());

  if (!options.read_only && info->schema_version < kSchemaVersion) {
    const std::string bak = path + ".v" + std::to_string(info->schema_version) + ".bak";
    if (!PathExists(bak)) {
      if (Status s = BackupToNewFile(store.db_, bak); !s.ok())
        return Status(s.code(), path + ": backup before migration failed: " + s.message());
    }
    if (Status s = Migrate(store.db_, info->schema_version, kSchemaVersion); !s.ok())
      return Status(s.code(),
                    path + ": " + s.message() + " (the file is unchanged; backup " + bak + ")");
    if (Status s = CheckSchemaShape(store.db_); !s.ok())
      return Status(s.code(), path + ": after migration: " + s.message());
    store.info_.schema_version = kSchemaVersion;
    // A migration that rebuilt a table (v3: the nodes) leaves the old pages free; giving them
    // back makes the file as small as a fresh one, which every later open,
    // copy and integrity walk reads. Once per migration; the map is already valid without it.
    if (Status s = store.db_.Exec("VACUUM"); !s.ok())
      return Status(s.code(), path + ": migrated to schema version " +
                                  std::to_string(kSchemaVersion) +
                                  " (intact), but VACUUM failed: " + s.message());
  }
  if (!options.read_only && options.background_checkpoints) {
    auto c = WalCheckpointer::Start(path, options.checkpoint_pages);
    if (!c) return Status(c.status().code(), c.status().message());
    store.checkpointer_ = std::move(*c);
    store.checkpointer_->Attach(store.db_.get());
  }
  return store;
}

MapStore::~MapStore() {
  // The hook points at the checkpointer, which dies first (last member): unhook before.
  if (checkpointer_ && db_.valid()) WalCheckpointer::Detach(db_.get());
}

MapStore& MapStore::operator=(MapStore&& o) {
  if (this != &o) {
    if (checkpointer_ && db_.valid()) WalCheckpointer::Detach(db_.get());
    checkpointer_.reset();
    for (SqliteStatement& st : cached_) st = SqliteStatement();
    db_ = std::move(o.db_);
    for (int i = 0; i < kNumCachedSql; ++i) cached_[i] = std::move(o.cached_[i]);
    checkpointer_ = std::move(o.checkpointer_);
    path_ = std::move(o.path_);
    read_only_ = o.read_only_;
    info_ = std::move(o.info_);
  }
  return *this;
}

Status MapStore::Configure() {
  if (Status s = db_.Exec("PRAGMA foreign_keys = ON"); !s.ok()) return s;
  if (read_only_) return Status::Ok();
  auto mode = db_.QueryText("PRAGMA journal_mode = WAL");
  if (!mode) return mode.take_status();
  if (*mode != "wal") return Status(EIO, "could not switch to WAL (journal_mode is " + *mode + ")");
  return db_.Exec("PRAGMA synchronous = FULL");
}

Result<int64_t> MapStore::AddNode(const NodeRecord& node, std::span<const EdgeRecord> edges) {
  if (read_only_) return Status(EROFS, path_ + ": opened read-only");
  if (Status s = CheckFeatureSet(node.features, "new node"); !s.ok()) return s;
  if (node.features.panorama_width_px < 0 || node.features.panorama_height_px < 0)
    return Status::Invalid("new node: negative panorama size");
  for (const EdgeRecord& e : edges) {
    if (Status s = CheckEdge(e); !s.ok()) return s;
    if (e.from_node != kNewNodeId && e.to_node != kNewNodeId)
      return Status::Invalid("AddNode: every edge must touch the new node (kNewNodeId)");
  }
  const cv::Mat desc = node.features.descriptors.isContinuous() ? node.features.descriptors
                                                                : node.features.descriptors.clone();
  const EncodedDescriptors packed = EncodeDescriptors(desc);
  const std::vector<uint8_t> keypoints = EncodeKeypoints(node.features.features);
  const std::vector<uint8_t> histogram = EncodeFloats(node.histogram);

  auto tx = SqliteTransaction::Begin(db_);
  if (!tx) return tx.take_status();
  auto cached = Cached(kInsertNodeSql);
  if (!cached) return cached.take_status();
  SqliteStatement* st = *cached;
  st->Reset();  // a failed earlier call may have left it mid-step
  // A placeholder name unique in this transaction; replaced by "node-<id>" below when unnamed.
  const std::string name = node.name.empty() ? "\x01unnamed" : node.name;
  const int64_t n = static_cast<int64_t>(node.features.size());
  Status b;
  if (b = st->BindText(1, name); !b.ok()) return b;
  if (b = st->BindInt(2, node.created_unix_ms ? node.created_unix_ms : NowUnixMs()); !b.ok())
    return b;
  if (b = st->BindDouble(3, node.pose.x_m); !b.ok()) return b;
  if (b = st->BindDouble(4, node.pose.y_m); !b.ok()) return b;
  if (b = st->BindDouble(5, node.pose.theta_rad); !b.ok()) return b;
  if (b = st->BindBlob(6, node.panorama_png); !b.ok()) return b;
  if (b = st->BindInt(7, node.features.panorama_width_px); !b.ok()) return b;
  if (b = st->BindInt(8, node.features.panorama_height_px); !b.ok()) return b;
  if (b = st->BindInt(9, n); !b.ok()) return b;
  if (b = st->BindInt(10, kKeypointStrideBytes); !b.ok()) return b;
  if (b = st->BindBlob(11, keypoints); !b.ok()) return b;
  if (b = st->BindInt(12, n); !b.ok()) return b;
  if (b = st->BindInt(13, kDescriptorCols); !b.ok()) return b;
  if (b = st->BindBlob(14, packed.bytes); !b.ok()) return b;
  if (b = st->BindDouble(15, node.score); !b.ok()) return b;
  if (b = st->BindInt(16, static_cast<int64_t>(node.histogram.size())); !b.ok()) return b;
  if (b = st->BindBlob(17, histogram); !b.ok()) return b;
  if (b = st->BindText(18, node.capture.lighting); !b.ok()) return b;
  if (b = st->BindDouble(19, node.capture.mean_intensity); !b.ok()) return b;
  if (b = st->BindText(20, node.capture.extra_json.empty() ? "{}" : node.capture.extra_json);
      !b.ok())
    return b;
  if (b = st->BindInt(21, packed.value_bytes); !b.ok()) return b;
  if (Status s = st->Run(); !s.ok()) {
    if (s.message().find("UNIQUE constraint failed: nodes.name") != std::string::npos)
      return Status(EEXIST, "a node named '" + node.name + "' already exists");
    return s;
  }
  const int64_t id = db_.last_insert_rowid();
  if (node.name.empty()) {
    auto rn = db_.Prepare("UPDATE nodes SET name = 'node-' || id WHERE id = ?1");
    if (!rn) return rn.take_status();
    if (b = rn->BindInt(1, id); !b.ok()) return b;
    if (Status s = rn->Run(); !s.ok()) return s;
  }
  if (!edges.empty()) {
    auto es = Cached(kInsertEdgeSql);
    if (!es) return es.take_status();
    (*es)->Reset();
    for (const EdgeRecord& e : edges) {
      if (b = BindEdge(**es, e, id); !b.ok()) return b;
      if (Status s = (*es)->Run(); !s.ok()) return s;
    }
  }
  if (Status s = tx->Commit(); !s.ok()) return s;
  return id;
}

Result<NodeRecord> MapStore::ReadNodeRow(SqliteStatement& st, bool with_panorama) {
  NodeRecord r;
  r.id = st.ColumnInt(0);
  const std::string what = NodeWhat(r.id);
  r.name = st.ColumnText(1);
  r.created_unix_ms = st.ColumnInt(2);
  r.pose = {st.ColumnDouble(3), st.ColumnDouble(4), st.ColumnDouble(5)};
  r.features.panorama_width_px = static_cast<int>(st.ColumnInt(6));
  r.features.panorama_height_px = static_cast<int>(st.ColumnInt(7));
  const int64_t count = st.ColumnInt(8);
  auto kp = DecodeKeypoints(st.ColumnBlob(10), count, st.ColumnInt(9), what);
  if (!kp) return kp.take_status();
  r.features.features = std::move(*kp);
  if (st.ColumnInt(11) != count)
    return Status(EILSEQ, what + ": " + std::to_string(st.ColumnInt(11)) + " descriptor rows for " +
                              std::to_string(count) + " features");
  auto desc = DecodeDescriptors(st.ColumnBlob(13), st.ColumnInt(11), st.ColumnInt(12),
                                st.ColumnInt(20), what);
  if (!desc) return desc.take_status();
  r.features.descriptors = std::move(*desc);
  r.score = st.ColumnDouble(14);
  auto hist = DecodeFloats(st.ColumnBlob(16), st.ColumnInt(15), what + " histogram");
  if (!hist) return hist.take_status();
  r.histogram = std::move(*hist);
  r.capture.lighting = st.ColumnText(17);
  r.capture.mean_intensity = st.ColumnDouble(18);
  r.capture.extra_json = st.ColumnText(19);
  if (with_panorama) {
    auto png = st.ColumnBlob(21);
    r.panorama_png.assign(png.begin(), png.end());
  }
  return r;
}

Result<NodeRecord> MapStore::GetNode(int64_t id) {
  auto st = db_.Prepare(std::string("SELECT ") + kNodeColumns + " FROM nodes WHERE id = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, id); !s.ok()) return s;
  auto row = st->Step();
  if (!row) return row.take_status();
  if (!*row) return Status(ENOENT, NodeWhat(id) + " not found");
  return ReadNodeRow(*st, true);
}

Result<FeatureSet> MapStore::GetFeatures(int64_t id) {
  auto r = GetNodeWithoutPanorama(id);
  if (!r) return r.take_status();
  return std::move(r->features);
}

Result<NodeRecord> MapStore::GetNodeWithoutPanorama(int64_t id) {
  // Same column order as kNodeColumns up to capture_json, but the panorama is not read at all
  // (SQLite does not load an unreferenced trailing blob's overflow pages).
  auto cached = Cached(kSelectFeaturesSql);
  if (!cached) return cached.take_status();
  SqliteStatement& st = **cached;
  st.Reset();
  struct ResetAtExit {
    SqliteStatement& st;
    ~ResetAtExit() { st.Reset(); }  // ends the read transaction and frees the row
  } reset_at_exit{st};
  if (Status s = st.BindInt(1, id); !s.ok()) return s;
  auto row = st.Step();
  if (!row) return row.take_status();
  if (!*row) return Status(ENOENT, NodeWhat(id) + " not found");
  return ReadNodeRow(st, false);
}

Result<SqliteStatement*> MapStore::Cached(CachedSql which) {
  SqliteStatement& slot = cached_[which];
  if (slot.valid()) return &slot;
  static const std::string kSql[kNumCachedSql] = {
      "INSERT INTO nodes(name, created_unix_ms, pose_x_m, pose_y_m, pose_theta_rad, "
      "panorama_png, panorama_width_px, panorama_height_px, feature_count, keypoint_stride_bytes, "
      "keypoints, descriptor_rows, descriptor_cols, descriptors, score, histogram_bins, "
      "histogram, lighting, mean_intensity, capture_json, descriptor_value_bytes) VALUES (?1, ?2, "
      "?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21)",
      kInsertEdge,
      std::string("SELECT ") + kNodeColumns + " FROM nodes WHERE id = ?1",
  };
  auto st = db_.Prepare(kSql[which]);
  if (!st) return st.take_status();
  slot = std::move(*st);
  return &slot;
}

Result<std::vector<NodeSummary>> MapStore::ListNodes() {
  auto st = db_.Prepare(
      "SELECT id, name, created_unix_ms, pose_x_m, pose_y_m, pose_theta_rad, score, "
      "feature_count, lighting FROM nodes ORDER BY id");
  if (!st) return st.take_status();
  std::vector<NodeSummary> out;
  for (;;) {
    auto row = st->Step();
    if (!row) return row.take_status();
    if (!*row) break;
    out.push_back({st->ColumnInt(0), st->ColumnText(1), st->ColumnInt(2),
                   Pose2{st->ColumnDouble(3), st->ColumnDouble(4), st->ColumnDouble(5)},
                   st->ColumnDouble(6), st->ColumnInt(7), st->ColumnText(8)});
  }
  return out;
}

Result<int64_t> MapStore::CountNodes() {
  return db_.QueryInt("SELECT count(*) FROM nodes");
}

Status MapStore::RenameNode(int64_t id, const std::string& new_name) {
  if (new_name.empty()) return Status::Invalid("a node name cannot be empty");
  auto st = db_.Prepare("UPDATE nodes SET name = ?2 WHERE id = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, id); !s.ok()) return s;
  if (Status s = st->BindText(2, new_name); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) {
    if (s.message().find("UNIQUE") != std::string::npos)
      return Status(EEXIST, "a node named '" + new_name + "' already exists");
    return s;
  }
  return NotFoundIfUnchanged(db_, NodeWhat(id));
}

Status MapStore::UpdateNodePose(int64_t id, const Pose2& pose) {
  auto st = db_.Prepare(
      "UPDATE nodes SET pose_x_m = ?2, pose_y_m = ?3, pose_theta_rad = ?4 WHERE id = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, id); !s.ok()) return s;
  if (Status s = st->BindDouble(2, pose.x_m); !s.ok()) return s;
  if (Status s = st->BindDouble(3, pose.y_m); !s.ok()) return s;
  if (Status s = st->BindDouble(4, pose.theta_rad); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) return s;
  return NotFoundIfUnchanged(db_, NodeWhat(id));
}

Status MapStore::UpdateNodeScore(int64_t id, double score, const std::vector<float>& histogram) {
  auto st =
      db_.Prepare("UPDATE nodes SET score = ?2, histogram_bins = ?3, histogram = ?4 WHERE id = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, id); !s.ok()) return s;
  if (Status s = st->BindDouble(2, score); !s.ok()) return s;
  if (Status s = st->BindInt(3, static_cast<int64_t>(histogram.size())); !s.ok()) return s;
  if (Status s = st->BindBlob(4, EncodeFloats(histogram)); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) return s;
  return NotFoundIfUnchanged(db_, NodeWhat(id));
}

Status MapStore::RemoveNode(int64_t id) {
  auto st = db_.Prepare("DELETE FROM nodes WHERE id = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, id); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) return s;
  return NotFoundIfUnchanged(db_, NodeWhat(id));
}

Result<std::optional<int64_t>> MapStore::FindNodeByName(const std::string& name) {
  auto st = db_.Prepare("SELECT id FROM nodes WHERE name = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindText(1, name); !s.ok()) return s;
  auto row = st->Step();
  if (!row) return row.take_status();
  if (!*row) return std::optional<int64_t>();
  return std::optional<int64_t>(st->ColumnInt(0));
}

Result<int64_t> MapStore::AddEdge(const EdgeRecord& edge) {
  if (Status s = CheckEdge(edge); !s.ok()) return s;
  if (edge.from_node == kNewNodeId || edge.to_node == kNewNodeId)
    return Status::Invalid("AddEdge: kNewNodeId is only meaningful in AddNode");
  auto st = db_.Prepare(kInsertEdge);
  if (!st) return st.take_status();
  if (Status s = BindEdge(*st, edge, 0); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) {
    if (s.message().find("FOREIGN KEY") != std::string::npos)
      return Status(ENOENT, "edge " + std::to_string(edge.from_node) + " -> " +
                                std::to_string(edge.to_node) + ": no such node");
    if (s.message().find("UNIQUE") != std::string::npos)
      return Status(EEXIST, "edge " + std::to_string(edge.from_node) + " -> " +
                                std::to_string(edge.to_node) + " already exists");
    return s;
  }
  return db_.last_insert_rowid();
}

Status MapStore::RemoveEdge(int64_t from_node, int64_t to_node) {
  auto st = db_.Prepare("DELETE FROM edges WHERE from_node = ?1 AND to_node = ?2");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, from_node); !s.ok()) return s;
  if (Status s = st->BindInt(2, to_node); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) return s;
  return NotFoundIfUnchanged(
      db_, "edge " + std::to_string(from_node) + " -> " + std::to_string(to_node));
}

Status MapStore::SetEdgeBlocked(int64_t from_node, int64_t to_node, bool blocked) {
  auto st = db_.Prepare("UPDATE edges SET blocked = ?3 WHERE from_node = ?1 AND to_node = ?2");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, from_node); !s.ok()) return s;
  if (Status s = st->BindInt(2, to_node); !s.ok()) return s;
  if (Status s = st->BindInt(3, blocked ? 1 : 0); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) return s;
  return NotFoundIfUnchanged(
      db_, "edge " + std::to_string(from_node) + " -> " + std::to_string(to_node));
}

Status MapStore::SetEdgeCost(int64_t from_node, int64_t to_node, double cost) {
  if (!(cost >= 0)) return Status::Invalid("edge cost must be >= 0");
  auto st = db_.Prepare("UPDATE edges SET cost = ?3 WHERE from_node = ?1 AND to_node = ?2");
  if (!st) return st.take_status();
  if (Status s = st->BindInt(1, from_node); !s.ok()) return s;
  if (Status s = st->BindInt(2, to_node); !s.ok()) return s;
  if (Status s = st->BindDouble(3, cost); !s.ok()) return s;
  if (Status s = st->Run(); !s.ok()) return s;
  return NotFoundIfUnchanged(
      db_, "edge " + std::to_string(from_node) + " -> " + std::to_string(to_node));
}

Result<std::vector<EdgeRecord>> MapStore::ListEdges() {
  auto st = db_.Prepare(
      "SELECT id, from_node, to_node, dx_m, dy_m, dtheta_rad, cost, blocked FROM edges ORDER BY "
      "id");
  if (!st) return st.take_status();
  std::vector<EdgeRecord> out;
  for (;;) {
    auto row = st->Step();
    if (!row) return row.take_status();
    if (!*row) break;
    out.push_back({st->ColumnInt(0), st->ColumnInt(1), st->ColumnInt(2), st->ColumnDouble(3),
                   st->ColumnDouble(4), st->ColumnDouble(5), st->ColumnDouble(6),
                   st->ColumnInt(7) != 0});
  }
  return out;
}

Result<std::map<std::string, std::string>> MapStore::Metadata() {
  auto st = db_.Prepare("SELECT key, value FROM meta ORDER BY key");
  if (!st) return st.take_status();
  std::map<std::string, std::string> out;
  for (;;) {
    auto row = st->Step();
    if (!row) return row.take_status();
    if (!*row) break;
    out[st->ColumnText(0)] = st->ColumnText(1);
  }
  return out;
}

Status MapStore::SetMetadata(const std::string& key, const std::string& value) {
  if (key.empty()) return Status::Invalid("metadata key cannot be empty");
  auto st = db_.Prepare(
      "INSERT INTO meta(key, value) VALUES (?1, ?2) ON CONFLICT(key) DO UPDATE "
      "SET value = excluded.value");
  if (!st) return st.take_status();
  if (Status s = st->BindText(1, key); !s.ok()) return s;
  if (Status s = st->BindText(2, value); !s.ok()) return s;
  return st->Run();
}

Status MapStore::PutIndexBlob(const std::string& name, std::span<const uint8_t> data) {
  auto st = db_.Prepare(
      "INSERT INTO index_blobs(name, data) VALUES (?1, ?2) ON CONFLICT(name) DO "
      "UPDATE SET data = excluded.data");
  if (!st) return st.take_status();
  if (Status s = st->BindText(1, name); !s.ok()) return s;
  if (Status s = st->BindBlob(2, data); !s.ok()) return s;
  return st->Run();
}

Result<std::optional<std::vector<uint8_t>>> MapStore::GetIndexBlob(const std::string& name) {
  auto st = db_.Prepare("SELECT data FROM index_blobs WHERE name = ?1");
  if (!st) return st.take_status();
  if (Status s = st->BindText(1, name); !s.ok()) return s;
  auto row = st->Step();
  if (!row) return row.take_status();
  if (!*row) return std::optional<std::vector<uint8_t>>();
  auto b = st->ColumnBlob(0);
  return std::optional<std::vector<uint8_t>>(std::vector<uint8_t>(b.begin(), b.end()));
}

Status MapStore::PutNodeWords(int64_t node_id, const std::string& vocabulary,
                              const std::vector<uint32_t>& words) {
  return PutNodeWordsBatch(vocabulary, {{node_id, words}});
}

Status MapStore::PutNodeWordsBatch(
    const std::string& vocabulary,
    const std::vector<std::pair<int64_t, std::vector<uint32_t>>>& words) {
  auto tx = SqliteTransaction::Begin(db_);
  if (!tx) return tx.take_status();
  auto st = db_.Prepare(
      "INSERT INTO node_words(node_id, vocabulary, word_count, words) VALUES (?1, ?2, ?3, ?4) "
      "ON CONFLICT(node_id) DO UPDATE SET vocabulary = excluded.vocabulary, word_count = "
      "excluded.word_count, words = excluded.words");
  if (!st) return st.take_status();
  for (const auto& [id, w] : words) {
    if (Status s = st->BindInt(1, id); !s.ok()) return s;
    if (Status s = st->BindText(2, vocabulary); !s.ok()) return s;
    if (Status s = st->BindInt(3, static_cast<int64_t>(w.size())); !s.ok()) return s;
    if (Status s = st->BindBlob(4, EncodeU32(w)); !s.ok()) return s;
    if (Status s = st->Run(); !s.ok()) {
      if (s.message().find("FOREIGN KEY") != std::string::npos)
        return Status(ENOENT, NodeWhat(id) + " not found (index words)");
      return s;
    }
  }
  return tx->Commit();
}

Result<std::vector<std::pair<int64_t, std::vector<uint32_t>>>> MapStore::LoadNodeWords(
    const std::string& vocabulary) {
  auto st = db_.Prepare(
      "SELECT node_id, word_count, words FROM node_words WHERE vocabulary = ?1 ORDER BY node_id");
  if (!st) return st.take_status();
  if (Status s = st->BindText(1, vocabulary); !s.ok()) return s;
  std::vector<std::pair<int64_t, std::vector<uint32_t>>> out;
  for (;;) {
    auto row = st->Step();
    if (!row) return row.take_status();
    if (!*row) break;
    const int64_t id = st->ColumnInt(0);
    auto w = DecodeU32(st->ColumnBlob(2), st->ColumnInt(1), NodeWhat(id) + " words");
    if (!w) return w.take_status();
    out.emplace_back(id, std::move(*w));
  }
  return out;
}

Result<std::vector<int64_t>> MapStore::NodesMissingWords(const std::string& vocabulary) {
  auto st = db_.Prepare(
      "SELECT n.id FROM nodes n LEFT JOIN node_words w ON w.node_id = n.id AND w.vocabulary = ?1 "
      "WHERE w.node_id IS NULL ORDER BY n.id");
  if (!st) return st.take_status();
  if (Status s = st->BindText(1, vocabulary); !s.ok()) return s;
  std::vector<int64_t> out;
  for (;;) {
    auto row = st->Step();
    if (!row) return row.take_status();
    if (!*row) break;
    out.push_back(st->ColumnInt(0));
  }
  return out;
}

Status MapStore::ExportTo(const std::string& dest_path) {
  return BackupToNewFile(db_, dest_path);
}

Status MapStore::CheckIntegrity() {
  auto st = db_.Prepare("PRAGMA integrity_check(20)");
  if (!st) return st.take_status();
  std::string problems;
  for (;;) {
    auto row = st->Step();
    if (!row) return row.take_status();
    if (!*row) break;
    const std::string line = st->ColumnText(0);
    if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
  }
  if (!problems.empty()) return Status(EILSEQ, path_ + ": integrity check: " + problems);
  return Status::Ok();
}

}  // namespace omninav::storage
