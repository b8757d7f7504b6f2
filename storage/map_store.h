// MapStore: the SQLite map file of one robot — nodes, directed edges, metadata and the
// localization index — with every write in a transaction that is durable when the call returns.
//
// Opening: the file is inspected without writing (map_file.h: header, quick_check, application_id,
// schema version); a damaged or foreign file is reported and left untouched, a newer schema is
// refused, an older one is migrated forward after a backup copy "<path>.v<N>.bak" (and VACUUMed
// once, so a table rebuild's old pages are given back). Then it is
// opened read-write with journal_mode=WAL, synchronous=FULL (a commit reaches the disk before
// COMMIT returns, so an acknowledged node survives kill -9 and power loss; NORMAL would only lose
// the last commits on power loss, but "saved" must mean saved) and foreign_keys=ON (removing a
// node removes its edges and index rows).
//
// Thread-safety: one thread owns a MapStore (the daemon's storage thread; tools own their own).
// Other processes may read the same file concurrently (WAL). A read-write MapStore runs one
// internal thread of its own, the WAL checkpointer, which touches nothing but its own connection.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "drivers/base/status.h"
#include "storage/map_file.h"
#include "storage/map_records.h"
#include "storage/sqlite_db.h"
#include "storage/wal_checkpointer.h"

namespace omninav::storage {

struct MapStoreOptions {
  bool read_only = false;
  bool create_if_missing = false;
  IntegrityCheck check = IntegrityCheck::kQuick;
  // Read-write opens: WAL checkpoints on a background thread (wal_checkpointer.h) instead of
  // inside the commit that crosses the threshold; false = SQLite's automatic checkpoint.
  bool background_checkpoints = true;
  int checkpoint_pages = 1000;  // WAL pages that wake the checkpointer (SQLite's default too)
};

// In AddNode's edge list, stands for the id of the node being added.
inline constexpr int64_t kNewNodeId = -1;

class MapStore {
 public:
  static Result<MapStore> Open(const std::string& path, const MapStoreOptions& options = {});

  MapStore(MapStore&&) = default;
  MapStore& operator=(MapStore&&);
  ~MapStore();

  const std::string& path() const { return path_; }
  bool read_only() const { return read_only_; }
  const MapFileInfo& opened_info() const { return info_; }

  // --- nodes ---
  // Inserts the node and `edges` (whose from/to may be kNewNodeId) in one transaction; returns the
  // new id once committed. Blob sizes are checked first (descriptors N x 128 CV_32F, N = features).
  // Descriptors are stored as uint8 when every value is an integer 0..255 (SIFT), else float32;
  // reads always give CV_32F back, bit for bit (blob_codec.h).
  Result<int64_t> AddNode(const NodeRecord& node, std::span<const EdgeRecord> edges = {});
  Result<NodeRecord> GetNode(int64_t id);
  // Only the features (for matching a shortlist): no panorama decode.
  Result<FeatureSet> GetFeatures(int64_t id);
  // Everything but the panorama PNG (features, score, histogram, capture conditions): what the
  // daemon's catalog holds of every node.
  Result<NodeRecord> GetNodeWithoutPanorama(int64_t id);
  Result<std::vector<NodeSummary>> ListNodes();
  Result<int64_t> CountNodes();
  Status RenameNode(int64_t id, const std::string& new_name);
  Status UpdateNodePose(int64_t id, const Pose2& pose);
  Status UpdateNodeScore(int64_t id, double score, const std::vector<float>& histogram);
  // Removes the node, its edges (both directions) and its index words.
  Status RemoveNode(int64_t id);
  Result<std::optional<int64_t>> FindNodeByName(const std::string& name);

  // --- edges ---
  Result<int64_t> AddEdge(const EdgeRecord& edge);
  Status RemoveEdge(int64_t from_node, int64_t to_node);
  Status SetEdgeBlocked(int64_t from_node, int64_t to_node, bool blocked);
  Status SetEdgeCost(int64_t from_node, int64_t to_node, double cost);
  Result<std::vector<EdgeRecord>> ListEdges();

  // --- metadata (map_uuid, created_unix_ms, created_by, and whatever tools add) ---
  Result<std::map<std::string, std::string>> Metadata();
  Status SetMetadata(const std::string& key, const std::string& value);

  // --- localization index (owned by nav/localization; stored here so a map opens ready) ---
  Status PutIndexBlob(const std::string& name, std::span<const uint8_t> data);
  Result<std::optional<std::vector<uint8_t>>> GetIndexBlob(const std::string& name);
  // Visual-word ids of each node under the vocabulary called `vocabulary`.
  Status PutNodeWords(int64_t node_id, const std::string& vocabulary,
                      const std::vector<uint32_t>& words);
  // Several nodes in one transaction (building the index for a whole map).
  Status PutNodeWordsBatch(const std::string& vocabulary,
                           const std::vector<std::pair<int64_t, std::vector<uint32_t>>>& words);
  Result<std::vector<std::pair<int64_t, std::vector<uint32_t>>>> LoadNodeWords(
      const std::string& vocabulary);
  // Nodes with features but no words under `vocabulary` (added since the index was built).
  Result<std::vector<int64_t>> NodesMissingWords(const std::string& vocabulary);

  // --- files ---
  // A consistent copy of the whole map into a new file (for another robot); EEXIST if it exists.
  Status ExportTo(const std::string& dest_path);
  // PRAGMA integrity_check on the open database ("ok" or the problems).
  Status CheckIntegrity();

  SqliteDb& db() { return db_; }
  // The background checkpointer, or nullptr (read-only, or background_checkpoints = false).
  const WalCheckpointer* checkpointer() const { return checkpointer_.get(); }

 private:
  MapStore() = default;
  Status Configure();
  Result<NodeRecord> ReadNodeRow(SqliteStatement& st, bool with_panorama);
  // The statements of the hot paths (AddNode, GetFeatures), prepared once per connection: each
  // prepare parses the SQL and plans it again (tens of microseconds, every call).
  enum CachedSql { kInsertNodeSql, kInsertEdgeSql, kSelectFeaturesSql, kNumCachedSql };
  Result<SqliteStatement*> Cached(CachedSql which);

  std::string path_;
  bool read_only_ = false;
  MapFileInfo info_;
  SqliteDb db_;
  SqliteStatement cached_[kNumCachedSql];  // after db_: finalized first (close_v2 regardless)
  // Last member: stopped (and its connection closed) before db_ closes, so db_ is the last
  // connection and its close checkpoints the WAL completely and removes it.
  std::unique_ptr<WalCheckpointer> checkpointer_;
};

}  // namespace omninav::storage
