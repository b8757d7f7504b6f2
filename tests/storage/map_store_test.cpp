#include "storage/map_store.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <filesystem>

#include "storage/schema.h"
#include "tests/storage/test_util.h"

namespace omninav::storage {
namespace {

using testing::MakeNode;
using testing::TempDir;

MapStore OpenNew(const std::string& path) {
  auto s = MapStore::Open(path, {.create_if_missing = true});
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(*s);
}

TEST(MapStore, MissingFileIsNotCreatedUnlessAsked) {
  TempDir dir;
  auto s = MapStore::Open(dir.file("map.db"));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), ENOENT);
  EXPECT_FALSE(std::filesystem::exists(dir.file("map.db")));
}

TEST(MapStore, NewMapHasSchemaPragmasAndMetadata) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  EXPECT_EQ(*store.db().QueryInt("PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(*store.db().QueryInt("PRAGMA application_id"), kApplicationId);
  EXPECT_EQ(*store.db().QueryText("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(*store.db().QueryInt("PRAGMA synchronous"), 2);  // FULL
  EXPECT_EQ(*store.db().QueryInt("PRAGMA foreign_keys"), 1);
  auto meta = store.Metadata();
  ASSERT_TRUE(meta.ok());
  EXPECT_EQ(meta->at("map_uuid").size(), 32u);
  EXPECT_TRUE(meta->count("created_unix_ms"));
  ASSERT_TRUE(store.SetMetadata("robot", "r2").ok());
  EXPECT_EQ(store.Metadata()->at("robot"), "r2");
  EXPECT_EQ(*store.CountNodes(), 0);
}

TEST(MapStore, NodeRoundTripsEveryField) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  NodeRecord in = MakeNode(7, 123, "kitchen");
  in.capture.extra_json = R"({"exposure_ms":8})";
  auto id = store.AddNode(in);
  ASSERT_TRUE(id.ok()) << id.status().ToString();
  auto out = store.GetNode(*id);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->id, *id);
  EXPECT_EQ(out->name, "kitchen");
  EXPECT_GT(out->created_unix_ms, 0);
  EXPECT_DOUBLE_EQ(out->pose.x_m, in.pose.x_m);
  EXPECT_DOUBLE_EQ(out->pose.theta_rad, in.pose.theta_rad);
  EXPECT_EQ(out->panorama_png, in.panorama_png);
  ASSERT_EQ(out->features.size(), 123u);
  EXPECT_EQ(out->features.panorama_width_px, 720);
  for (size_t i = 0; i < 123; ++i) {
    EXPECT_EQ(out->features.features[i].x_px, in.features.features[i].x_px);
    EXPECT_EQ(out->features.features[i].octave, in.features.features[i].octave);
    EXPECT_EQ(out->features.features[i].angle_deg, in.features.features[i].angle_deg);
  }
  EXPECT_EQ(cv::norm(out->features.descriptors, in.features.descriptors, cv::NORM_INF), 0.0);
  EXPECT_EQ(out->histogram, in.histogram);
  EXPECT_DOUBLE_EQ(out->score, in.score);
  EXPECT_EQ(out->capture.lighting, in.capture.lighting);
  EXPECT_EQ(out->capture.extra_json, in.capture.extra_json);

  auto fs = store.GetFeatures(*id);
  ASSERT_TRUE(fs.ok());
  EXPECT_EQ(fs->size(), 123u);
}

TEST(MapStore, UnnamedNodesGetIdNamesAndNamesAreUnique) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  auto a = store.AddNode(MakeNode(1, 3));
  auto b = store.AddNode(MakeNode(2, 3));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(store.GetNode(*a)->name, "node-" + std::to_string(*a));
  EXPECT_EQ(store.GetNode(*b)->name, "node-" + std::to_string(*b));
  auto dup = store.AddNode(MakeNode(3, 3, "node-" + std::to_string(*a)));
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.status().code(), EEXIST);
  EXPECT_EQ(store.RenameNode(*b, "node-" + std::to_string(*a)).code(), EEXIST);
  ASSERT_TRUE(store.RenameNode(*b, "hall").ok());
  EXPECT_EQ(*store.FindNodeByName("hall"), std::optional<int64_t>(*b));
  EXPECT_EQ(store.RenameNode(999, "x").code(), ENOENT);
  EXPECT_EQ(store.RenameNode(*b, "").code(), EINVAL);
}

TEST(MapStore, RejectsInconsistentFeatureSetsWithoutWriting) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  NodeRecord bad = MakeNode(1, 10);
  bad.features.descriptors = bad.features.descriptors.rowRange(0, 9).clone();
  auto r = store.AddNode(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("10 features but 9 descriptor rows"), std::string::npos)
      << r.status().message();
  NodeRecord bad_cols = MakeNode(2, 4);
  bad_cols.features.descriptors = cv::Mat::zeros(4, 64, CV_32F);
  EXPECT_FALSE(store.AddNode(bad_cols).ok());
  NodeRecord bad_type = MakeNode(3, 4);
  bad_type.features.descriptors = cv::Mat::zeros(4, 128, CV_8U);
  EXPECT_FALSE(store.AddNode(bad_type).ok());
  EXPECT_EQ(*store.CountNodes(), 0);
}

TEST(MapStore, NodeWithEdgesIsOneTransaction) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  auto a = store.AddNode(MakeNode(1, 5));
  ASSERT_TRUE(a.ok());
  const EdgeRecord edges[] = {
      {0, *a, kNewNodeId, 1.0, 0.5, 0.1, 1.12, false},
      {0, kNewNodeId, *a, -1.0, -0.5, -0.1, 1.12, false},
  };
  auto b = store.AddNode(MakeNode(2, 5), edges);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  auto list = store.ListEdges();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 2u);
  EXPECT_EQ((*list)[0].from_node, *a);
  EXPECT_EQ((*list)[0].to_node, *b);
  EXPECT_DOUBLE_EQ((*list)[0].dy_m, 0.5);
  EXPECT_EQ((*list)[1].from_node, *b);

  // An edge to a node that does not exist rolls the whole insert back.
  const EdgeRecord dangling[] = {{0, 4242, kNewNodeId, 0, 0, 0, 1, false}};
  EXPECT_FALSE(store.AddNode(MakeNode(3, 5), dangling).ok());
  EXPECT_EQ(*store.CountNodes(), 2);
  const EdgeRecord negative[] = {{0, *a, kNewNodeId, 0, 0, 0, -1, false}};
  EXPECT_EQ(store.AddNode(MakeNode(4, 5), negative).status().code(), EINVAL);
}

TEST(MapStore, EdgesBlockRemoveAndCascade) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  const int64_t a = *store.AddNode(MakeNode(1, 2));
  const int64_t b = *store.AddNode(MakeNode(2, 2));
  const int64_t c = *store.AddNode(MakeNode(3, 2));
  ASSERT_TRUE(store.AddEdge({0, a, b, 1, 0, 0, 1, false}).ok());
  ASSERT_TRUE(store.AddEdge({0, b, c, 1, 0, 0, 1, false}).ok());
  ASSERT_TRUE(store.AddEdge({0, c, a, 1, 0, 0, 2, false}).ok());
  EXPECT_EQ(store.AddEdge({0, a, b, 1, 0, 0, 1, false}).status().code(), EEXIST);
  EXPECT_EQ(store.AddEdge({0, a, 77, 1, 0, 0, 1, false}).status().code(), ENOENT);
  EXPECT_EQ(store.AddEdge({0, a, a, 1, 0, 0, 1, false}).status().code(), EINVAL);
  ASSERT_TRUE(store.SetEdgeBlocked(a, b, true).ok());
  EXPECT_TRUE((*store.ListEdges())[0].blocked);
  ASSERT_TRUE(store.SetEdgeCost(a, b, 3.5).ok());
  EXPECT_DOUBLE_EQ((*store.ListEdges())[0].cost, 3.5);
  EXPECT_EQ(store.SetEdgeBlocked(b, a, true).code(), ENOENT);
  ASSERT_TRUE(store.RemoveEdge(c, a).ok());
  EXPECT_EQ(store.RemoveEdge(c, a).code(), ENOENT);
  EXPECT_EQ(store.ListEdges()->size(), 2u);
  ASSERT_TRUE(store.PutNodeWords(b, "v1", {1, 2, 3}).ok());
  ASSERT_TRUE(store.RemoveNode(b).ok());  // cascades to a->b, b->c and b's words
  EXPECT_EQ(store.ListEdges()->size(), 0u);
  EXPECT_TRUE(store.LoadNodeWords("v1")->empty());
  EXPECT_EQ(store.RemoveNode(b).code(), ENOENT);
  // Ids are never reused.
  EXPECT_GT(*store.AddNode(MakeNode(4, 2)), c);
}

TEST(MapStore, IndexBlobsAndWords) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  const int64_t a = *store.AddNode(MakeNode(1, 2));
  const int64_t b = *store.AddNode(MakeNode(2, 2));
  EXPECT_FALSE(store.GetIndexBlob("vocab")->has_value());
  const std::vector<uint8_t> blob = {1, 2, 3, 4, 5};
  ASSERT_TRUE(store.PutIndexBlob("vocab", blob).ok());
  EXPECT_EQ(**store.GetIndexBlob("vocab"), blob);
  ASSERT_TRUE(store.PutNodeWordsBatch("vocab", {{a, {5, 6}}}).ok());
  EXPECT_EQ(*store.NodesMissingWords("vocab"), std::vector<int64_t>{b});
  auto words = store.LoadNodeWords("vocab");
  ASSERT_EQ(words->size(), 1u);
  EXPECT_EQ((*words)[0].second, (std::vector<uint32_t>{5, 6}));
  EXPECT_EQ(store.PutNodeWords(999, "vocab", {1}).code(), ENOENT);
}

TEST(MapStore, ReopenKeepsEverythingAndReadOnlyRefusesWrites) {
  TempDir dir;
  const std::string path = dir.file("map.db");
  {
    MapStore store = OpenNew(path);
    for (uint32_t i = 0; i < 5; ++i) ASSERT_TRUE(store.AddNode(MakeNode(i, 10)).ok());
  }
  auto ro = MapStore::Open(path, {.read_only = true});
  ASSERT_TRUE(ro.ok()) << ro.status().ToString();
  EXPECT_EQ(*ro->CountNodes(), 5);
  EXPECT_EQ(ro->AddNode(MakeNode(9, 1)).status().code(), EROFS);
  EXPECT_EQ(ro->opened_info().node_count, 5);
}

TEST(MapStore, ExportImportMovesAMapBetweenRobots) {
  TempDir dir;
  const std::string path = dir.file("map.db");
  MapStore store = OpenNew(path);
  const int64_t a = *store.AddNode(MakeNode(1, 20, "a"));
  const int64_t b = *store.AddNode(MakeNode(2, 20, "b"));
  ASSERT_TRUE(store.AddEdge({0, a, b, 1, 2, 3, 4, true}).ok());
  ASSERT_TRUE(store.ExportTo(dir.file("export.omap")).ok());
  EXPECT_EQ(store.ExportTo(dir.file("export.omap")).code(), EEXIST);
  ASSERT_TRUE(ImportMapFile(dir.file("export.omap"), dir.file("robot2.db")).ok());
  EXPECT_EQ(ImportMapFile(dir.file("export.omap"), dir.file("robot2.db")).code(), EEXIST);
  auto other = MapStore::Open(dir.file("robot2.db"));
  ASSERT_TRUE(other.ok()) << other.status().ToString();
  EXPECT_EQ(*other->CountNodes(), 2);
  EXPECT_EQ(other->GetNode(b)->name, "b");
  EXPECT_TRUE((*other->ListEdges())[0].blocked);
  EXPECT_EQ(other->Metadata()->at("map_uuid"), store.Metadata()->at("map_uuid"));
  EXPECT_EQ(*other->db().QueryText("PRAGMA journal_mode"), "wal");
}

TEST(MapStore, DescriptorsAreStoredAsUint8WhenExactAndAsFloat32Otherwise) {
  TempDir dir;
  MapStore store = OpenNew(dir.file("map.db"));
  const NodeRecord sift = MakeNode(3, 40);
  NodeRecord root = MakeNode(4, 40);  // RootSIFT-like: square roots, not integers
  cv::sqrt(root.features.descriptors, root.features.descriptors);
  const int64_t a = *store.AddNode(sift), b = *store.AddNode(root);
  auto width = [&](int64_t id) {
    return *store.db().QueryInt(
        "SELECT descriptor_value_bytes * 1000000 + length(descriptors) "
        "FROM nodes WHERE id = " +
        std::to_string(id));
  };
  EXPECT_EQ(width(a), 1 * 1000000 + 40 * 128);
  EXPECT_EQ(width(b), 4 * 1000000 + 40 * 128 * 4);
  using Case = std::pair<int64_t, const NodeRecord*>;
  for (const auto& [id, in] : {Case{a, &sift}, Case{b, &root}}) {
    auto fs = store.GetFeatures(id);
    ASSERT_TRUE(fs.ok()) << fs.status().ToString();
    ASSERT_EQ(fs->descriptors.type(), CV_32F);
    EXPECT_EQ(cv::norm(fs->descriptors, in->features.descriptors, cv::NORM_INF), 0.0) << id;
  }
}

TEST(MapStore, MigratesVersion1FileAfterBackingItUp) {
  TempDir dir;
  const std::string path = dir.file("old.db");
  {
    auto db = SqliteDb::Open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    ASSERT_TRUE(db.ok());
    ASSERT_TRUE(db->Exec("PRAGMA journal_mode = WAL").ok());
    ASSERT_TRUE(Migrate(*db, 0, 1).ok());
    ASSERT_TRUE(db->Exec("INSERT INTO nodes(name, created_unix_ms, pose_x_m, pose_y_m, "
                         "pose_theta_rad, panorama_png, panorama_width_px, panorama_height_px, "
                         "feature_count, keypoint_stride_bytes, keypoints, descriptor_rows, "
                         "descriptor_cols, descriptors, score, histogram_bins, histogram) VALUES "
                         "('v1-node', 5, 1, 2, 3, x'', 0, 0, 0, 32, x'', 0, 128, x'', 4.5, 1, "
                         "x'0000803f')")
                    .ok());
  }
  EXPECT_EQ(InspectMapFile(path)->schema_version, 1);
  auto ro = MapStore::Open(path, {.read_only = true});
  EXPECT_EQ(ro.status().code(), ENOTSUP);
  auto store = MapStore::Open(path);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  EXPECT_EQ(*store->db().QueryInt("PRAGMA user_version"), kSchemaVersion);
  auto n = store->GetNode(1);
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(n->name, "v1-node");
  EXPECT_EQ(n->histogram, std::vector<float>{1.0f});
  EXPECT_EQ(n->capture.lighting, "");
  ASSERT_TRUE(std::filesystem::exists(path + ".v1.bak"));
  EXPECT_EQ(InspectMapFile(path + ".v1.bak")->schema_version, 1);
}

}  // namespace
}  // namespace omninav::storage
