// Schema migrations on real older files: a version-2 map (descriptors as float32) brought to
// version 3 (uint8 where exact) keeps every value, edge, index row and retired id; a v2 file that
// cannot be migrated is refused and left byte for byte as it was.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cstring>
#include <filesystem>

#include "storage/blob_codec.h"
#include "storage/map_store.h"
#include "storage/schema.h"
#include "tests/storage/test_util.h"

namespace omninav::storage {
namespace {

using testing::FileHash;
using testing::MakeNode;
using testing::TempDir;

// Inserts `n` as the version-2 schema stored it: descriptors as raw float32. Returns its id.
int64_t InsertV2Node(SqliteDb& db, const NodeRecord& n) {
  auto st = db.Prepare(
      "INSERT INTO nodes(name, created_unix_ms, pose_x_m, pose_y_m, pose_theta_rad, panorama_png, "
      "panorama_width_px, panorama_height_px, feature_count, keypoint_stride_bytes, keypoints, "
      "descriptor_rows, descriptor_cols, descriptors, score, histogram_bins, histogram, lighting, "
      "mean_intensity, capture_json) VALUES (?1, 5, ?2, ?3, ?4, ?5, 720, 160, ?6, 32, ?7, ?6, 128, "
      "?8, ?9, ?10, ?11, ?12, ?13, '{}')");
  EXPECT_TRUE(st.ok()) << st.status().ToString();
  const cv::Mat& d = n.features.descriptors;
  const std::span<const uint8_t> f32(d.empty() ? nullptr : d.ptr<uint8_t>(0),
                                     d.empty() ? 0 : d.total() * 4);
  const auto count = static_cast<int64_t>(n.features.size());
  EXPECT_TRUE(st->BindText(1, n.name).ok());
  EXPECT_TRUE(st->BindDouble(2, n.pose.x_m).ok());
  EXPECT_TRUE(st->BindDouble(3, n.pose.y_m).ok());
  EXPECT_TRUE(st->BindDouble(4, n.pose.theta_rad).ok());
  EXPECT_TRUE(st->BindBlob(5, n.panorama_png).ok());
  EXPECT_TRUE(st->BindInt(6, count).ok());
  EXPECT_TRUE(st->BindBlob(7, EncodeKeypoints(n.features.features)).ok());
  EXPECT_TRUE(st->BindBlob(8, f32).ok());
  EXPECT_TRUE(st->BindDouble(9, n.score).ok());
  EXPECT_TRUE(st->BindInt(10, static_cast<int64_t>(n.histogram.size())).ok());
  EXPECT_TRUE(st->BindBlob(11, EncodeFloats(n.histogram)).ok());
  EXPECT_TRUE(st->BindText(12, n.capture.lighting).ok());
  EXPECT_TRUE(st->BindDouble(13, n.capture.mean_intensity).ok());
  Status s = st->Run();
  EXPECT_TRUE(s.ok()) << s.ToString();
  return db.last_insert_rowid();
}

SqliteDb NewV2File(const std::string& path) {
  auto db = SqliteDb::Open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  EXPECT_TRUE(db.ok());
  EXPECT_TRUE(db->Exec("PRAGMA journal_mode = WAL").ok());
  EXPECT_TRUE(Migrate(*db, 0, 2).ok());
  EXPECT_TRUE(db->Exec("PRAGMA foreign_keys = ON").ok());
  return std::move(*db);
}

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  return a.rows == b.rows && a.cols == b.cols && a.type() == b.type() &&
         (a.empty() || std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0);
}

TEST(Migration, Version2MapBecomesVersion3WithEveryValueEdgeAndRetiredId) {
  TempDir dir;
  const std::string path = dir.file("v2.db");
  std::vector<NodeRecord> nodes;
  {
    SqliteDb db = NewV2File(path);
    for (uint32_t i = 0; i < 20; ++i)
      nodes.push_back(MakeNode(i + 1, 200, "p" + std::to_string(i)));
    // A RootSIFT-like node (fractional values) must stay float32, exactly.
    for (int k = 0; k < 128; ++k) nodes[3].features.descriptors.at<float>(5, k) = 0.125f * k;
    nodes[4].features = {};  // a featureless view
    for (const NodeRecord& n : nodes) InsertV2Node(db, n);
    ASSERT_TRUE(db.Exec("INSERT INTO edges(from_node, to_node, dx_m, dy_m, dtheta_rad, cost) "
                        "VALUES (1, 2, 0.5, 0, 0, 0.5), (2, 1, -0.5, 0, 0, 0.5), "
                        "(2, 20, 1, 1, 0, 1.4);"
                        "INSERT INTO node_words(node_id, vocabulary, word_count, words) "
                        "VALUES (2, 'v', 1, x'07000000');"
                        "DELETE FROM nodes WHERE id = 20")  // id 20 retired; its edge goes too
                    .ok());
    nodes.pop_back();
  }
  const uint64_t v2_hash = FileHash(path);
  const auto v2_size = std::filesystem::file_size(path);
  ASSERT_EQ(InspectMapFile(path)->schema_version, 2);

  {
    auto store = MapStore::Open(path);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    EXPECT_EQ(*store->db().QueryInt("PRAGMA user_version"), 3);
    EXPECT_EQ(*store->db().QueryInt("PRAGMA foreign_keys"), 1);
    EXPECT_TRUE(store->CheckIntegrity().ok());
    // The backup is the v2 file as it was.
    ASSERT_TRUE(std::filesystem::exists(path + ".v2.bak"));
    EXPECT_EQ(InspectMapFile(path + ".v2.bak")->schema_version, 2);

    for (size_t i = 0; i < nodes.size(); ++i) {
      const int64_t id = static_cast<int64_t>(i) + 1;
      auto n = store->GetNode(id);
      ASSERT_TRUE(n.ok()) << n.status().ToString();
      EXPECT_EQ(n->name, nodes[i].name);
      EXPECT_EQ(n->histogram, nodes[i].histogram);
      EXPECT_EQ(n->panorama_png, nodes[i].panorama_png);
      EXPECT_EQ(n->capture.lighting, nodes[i].capture.lighting);
      ASSERT_EQ(n->features.size(), nodes[i].features.size());
      if (!nodes[i].features.features.empty()) {
        EXPECT_TRUE(SameBits(n->features.descriptors, nodes[i].features.descriptors)) << id;
        EXPECT_EQ(n->features.features.back().bearing_rad,
                  nodes[i].features.features.back().bearing_rad);
      }
      const int64_t bytes = *store->db().QueryInt(
          "SELECT descriptor_value_bytes FROM nodes WHERE id = " + std::to_string(id));
      EXPECT_EQ(bytes, id == 4 ? kDescriptorF32 : kDescriptorU8) << id;
    }

    auto edges = store->ListEdges();
    ASSERT_TRUE(edges.ok());
    ASSERT_EQ(edges->size(), 2u);
    EXPECT_EQ((*edges)[1].from_node, 2);
    EXPECT_DOUBLE_EQ((*edges)[1].dx_m, -0.5);
    auto words = store->LoadNodeWords("v");
    ASSERT_TRUE(words.ok());
    ASSERT_EQ(words->size(), 1u);
    EXPECT_EQ((*words)[0].second, std::vector<uint32_t>{7});
    // The AUTOINCREMENT counter came along: id 20 stays retired.
    auto fresh = store->AddNode(MakeNode(99, 10));
    ASSERT_TRUE(fresh.ok());
    EXPECT_EQ(*fresh, 21);
    // The edges' foreign keys point at the rebuilt table: removing a node still removes its edges
    // and index words.
    ASSERT_TRUE(store->RemoveNode(2).ok());
    EXPECT_TRUE(store->ListEdges()->empty());
    EXPECT_TRUE(store->LoadNodeWords("v")->empty());
  }
  // Closed (WAL checkpointed): nineteen 200-feature nodes had 100 KB of float32 descriptors each,
  // now 25 KB (one of them still 100 KB), and VACUUM gave the old pages back.
  EXPECT_NE(FileHash(path), v2_hash);
  EXPECT_LT(std::filesystem::file_size(path), v2_size / 2)
      << v2_size << " -> " << std::filesystem::file_size(path);
  auto again = InspectMapFile(path);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->schema_version, 3);
  EXPECT_EQ(again->node_count, 19);
}

TEST(Migration, WrongSizeDescriptorBlobInAVersion2FileIsRefusedAndTheFileKept) {
  TempDir dir;
  const std::string path = dir.file("v2.db");
  {
    SqliteDb db = NewV2File(path);
    InsertV2Node(db, MakeNode(1, 30, "a"));
    InsertV2Node(db, MakeNode(2, 30, "b"));
    // A hand edit past the v2 CHECK constraints: node 2's descriptors cut to 1000 bytes.
    ASSERT_TRUE(db.Exec("PRAGMA ignore_check_constraints = ON;"
                        "UPDATE nodes SET descriptors = substr(descriptors, 1, 1000) WHERE id = 2")
                    .ok());
  }
  const uint64_t before = FileHash(path);
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto store = MapStore::Open(path);
    ASSERT_FALSE(store.ok());
    const std::string& m = store.status().message();
    EXPECT_NE(m.find("migration to version 3"), std::string::npos) << m;
    EXPECT_NE(m.find("node 2: descriptors blob is 1000 bytes, expected 30 x 128 x 4"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("the file is unchanged"), std::string::npos) << m;
    EXPECT_EQ(FileHash(path), before) << "attempt " << attempt;
  }
  EXPECT_EQ(InspectMapFile(path)->schema_version, 2);
  EXPECT_TRUE(std::filesystem::exists(path + ".v2.bak"));
}

TEST(Migration, RestoresTheCallersForeignKeySetting) {
  TempDir dir;
  auto db = SqliteDb::Open(dir.file("m.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(Migrate(*db, 0, 2).ok());
  ASSERT_TRUE(db->Exec("PRAGMA foreign_keys = ON").ok());
  ASSERT_TRUE(Migrate(*db, 2, 3).ok());
  EXPECT_EQ(*db->QueryInt("PRAGMA foreign_keys"), 1);
  EXPECT_EQ(*db->QueryInt("PRAGMA user_version"), 3);
  EXPECT_TRUE(CheckSchemaShape(*db).ok());
  auto db2 = SqliteDb::Open(dir.file("n.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  ASSERT_TRUE(Migrate(*db2, 0, 3).ok());
  EXPECT_EQ(*db2->QueryInt("PRAGMA foreign_keys"), 0);
}

}  // namespace
}  // namespace omninav::storage
