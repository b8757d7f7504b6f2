#include "daemon/services/node_storage.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "tests/daemon/services_fixture.h"

namespace omninav::services {
namespace {

class ServicesNodeStorage : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() /
             ("omninav-services-" + std::to_string(::getpid()) + ".db"))
                .string();
    storage::MapStoreOptions o;
    o.create_if_missing = true;
    auto s = storage::MapStore::Open(path_, o);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_.emplace(std::move(*s));
  }
  void TearDown() override {
    store_.reset();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
  }
  std::string path_;
  std::optional<storage::MapStore> store_;
};

TEST_F(ServicesNodeStorage, StoresConnectsScoresAndLoadsBack) {
  testing::Views views;
  sm::Effect first;
  first.kind = sm::EffectKind::kStoreNode;
  first.request_id = 3;
  first.pose = {1.0, 1.0, 0.0};
  first.node = sm::kNoNode;
  const FeatureSet fa = views.At(1.0, 1.0, 0.0);
  const Result<uint32_t> a = StoreNode(*store_, first, {fa, "day", 120.0});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  const sm::Command ca = NodeStoredCommand(3, a);
  EXPECT_EQ(ca.kind, sm::CommandKind::kNodeStored);
  EXPECT_TRUE(ca.ok);
  EXPECT_EQ(ca.node, *a);
  EXPECT_EQ(ca.request_id, 3u);

  sm::Effect second = first;
  second.request_id = 4;
  second.pose = {3.8, 0.8, 0.1};
  second.node = *a;
  const Result<uint32_t> b = StoreNode(*store_, second, {views.At(3.8, 0.8, 0.1), "night", 60.0});
  ASSERT_TRUE(b.ok());

  const ScoredNode s = ScoreNode(*store_, *b, Observe(views.At(3.5, 0.8, 0.1), fa));
  EXPECT_TRUE(s.write.ok()) << s.write.ToString();

  auto g = LoadGraph(*store_);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  ASSERT_EQ(g->nodes.size(), 2u);
  EXPECT_EQ(g->nodes[0].id, *a);
  EXPECT_EQ(g->nodes[0].features.size(), fa.size());
  EXPECT_DOUBLE_EQ(g->nodes[1].map_pose.x_m, 3.8);
  EXPECT_DOUBLE_EQ(g->nodes[1].score, s.score.entropy);
  // The scoring view's match count comes back with it (homing's arrival reference); a node never
  // scored has none.
  EXPECT_EQ(g->nodes[1].score_matches, static_cast<int32_t>(s.score.matches));
  EXPECT_GT(g->nodes[1].score_matches, 0);
  EXPECT_EQ(g->nodes[0].score_matches, 0);
  ASSERT_EQ(g->edges.size(), 1u);
  EXPECT_EQ(g->edges[0], (EdgeView{*a, *b}));
  const auto views_of = ViewsOf(g->nodes);
  ASSERT_EQ(views_of.size(), 2u);
  EXPECT_EQ(views_of[1].features, &g->nodes[1].features);
}

// A route that comes back within link_radius_m of a node it left: the new node is linked to it
// as well as to the previous one, but only if its view sees that node (a map pose that drifted
// next to another place is not linked).
TEST_F(ServicesNodeStorage, LinksANodeToANearbyNodeItSees) {
  testing::Views views;
  sm::Effect e;
  e.kind = sm::EffectKind::kStoreNode;
  e.node = sm::kNoNode;
  e.pose = {1.0, 1.0, 0.0};
  const Result<uint32_t> a = StoreNode(*store_, e, {views.At(1.0, 1.0, 0.0), "day", 120.0});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  e.node = *a;
  e.pose = {3.8, 0.8, 0.0};
  const Result<uint32_t> b = StoreNode(*store_, e, {views.At(3.8, 0.8, 0.0), "day", 120.0});
  ASSERT_TRUE(b.ok());
  // Back near a, 0.35 m from it: linked to b (previous) and to a (seen).
  e.node = *b;
  e.pose = {1.35, 1.0, 0.0};
  const Result<uint32_t> c = StoreNode(*store_, e, {views.At(1.35, 1.0, 0.0), "day", 120.0});
  ASSERT_TRUE(c.ok());
  // A map pose 0.3 m from b whose view is of another place (8 m away): not linked to b.
  const FeatureSet far = views.At(8.0, 1.0, 0.0);
  ASSERT_LT(Observe(far, views.At(3.8, 0.8, 0.0)).positive, StoreNodeOptions{}.link_min_matches);
  e.node = *c;
  e.pose = {3.8, 1.1, 0.0};
  const Result<uint32_t> d = StoreNode(*store_, e, {far, "day", 120.0});
  ASSERT_TRUE(d.ok());
  auto g = LoadGraph(*store_);
  ASSERT_TRUE(g.ok()) << g.status().ToString();
  std::vector<EdgeView> want{{*a, *b}, {*b, *c}, {*a, *c}, {*c, *d}};
  std::sort(want.begin(), want.end());
  std::vector<EdgeView> got = g->edges;
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, want);
  // With linking off, only the previous node's edge.
  e.node = *d;
  e.pose = {1.3, 1.05, 0.0};
  const Result<uint32_t> f = StoreNode(*store_, e, {views.At(1.3, 1.05, 0.0), "day", 120.0},
                                       {.link_radius_m = 0, .pass_radius_m = 0});
  ASSERT_TRUE(f.ok());
  g = LoadGraph(*store_);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->edges.size(), want.size() + 1);
}

// A drive from the previous node that goes through another node's place joins that node to the
// new one (the drive showed the leg drivable); a node beside the drive, farther than
// pass_radius_m, is not joined.
TEST_F(ServicesNodeStorage, LinksANodeTheDriveWentThrough) {
  testing::Views views;
  std::vector<uint32_t> ids;
  sm::Effect e;
  e.kind = sm::EffectKind::kStoreNode;
  e.node = sm::kNoNode;
  const std::vector<std::pair<double, double>> route = {
      {1.0, 1.0}, {2.4, 0.9}, {4.2, 2.0}, {3.8, 0.8}, {1.0, 0.7}, {3.0, 3.3}, {1.0, 3.3}};
  for (const auto& [x, y] : route) {
    e.travelled_m = std::hypot(x - e.pose.x_m, y - e.pose.y_m);  // driven straight
    e.pose = {x, y, 0.0};
    const Result<uint32_t> id = StoreNode(*store_, e, {views.At(x, y, 0.0), "day", 120.0});
    ASSERT_TRUE(id.ok()) << id.status().ToString();
    ids.push_back(*id);
    e.node = *id;
  }
  const uint32_t a = ids[0], b = ids[1], c = ids[2], d = ids[3], f = ids[4], g = ids[5], h = ids[6];
  auto graph = LoadGraph(*store_);
  ASSERT_TRUE(graph.ok()) << graph.status().ToString();
  // Driven: a-b-c-d-f-g-h. Near: f is 0.3 m from a. Driven through: d -> f passes b (0.1 m off
  // the drive), f -> g passes a (0.18 m off, just after leaving f). g -> h passes nothing.
  std::vector<EdgeView> want{{a, b}, {b, c}, {c, d}, {d, f}, {f, g},
                             {g, h}, {a, f}, {b, f}, {a, g}};
  std::sort(want.begin(), want.end());
  std::vector<EdgeView> got = graph->edges;
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, want);

  // A drive that went round (its path 1.5 x the line) is not that line: d -> f again, through
  // b's place on the map, gives only the previous node's edge and the near one.
  e.node = d;
  e.pose = {1.0, 0.7, 0.0};
  e.travelled_m = 1.5 * std::hypot(3.8 - 1.0, 0.8 - 0.7);
  const Result<uint32_t> round = StoreNode(*store_, e, {views.At(1.0, 0.7, 0.0), "day", 120.0});
  ASSERT_TRUE(round.ok());
  graph = LoadGraph(*store_);
  ASSERT_TRUE(graph.ok());
  size_t to_b = 0;
  for (const EdgeView& ev : graph->edges)
    if ((ev.first == b && ev.second == *round) || (ev.first == *round && ev.second == b)) ++to_b;
  EXPECT_EQ(to_b, 0u);
  want.push_back({d, *round});
  want.push_back({a, *round});
  want.push_back({f, *round});

  // Off: only the previous node's edge.
  e.node = h;
  e.pose = {3.9, 0.85, 0.0};  // 0.1 m from d: would be linked to it
  const Result<uint32_t> k = StoreNode(*store_, e, {views.At(3.9, 0.85, 0.0), "day", 120.0},
                                       {.link_radius_m = 0, .pass_radius_m = 0});
  ASSERT_TRUE(k.ok());
  graph = LoadGraph(*store_);
  ASSERT_TRUE(graph.ok());
  EXPECT_EQ(graph->edges.size(), want.size() + 1);
}

TEST_F(ServicesNodeStorage, AFailedStoreAnswersNotOkAndLosesNothing) {
  storage::MapStoreOptions ro;
  ro.read_only = true;
  auto readonly = storage::MapStore::Open(path_, ro);
  ASSERT_TRUE(readonly.ok()) << readonly.status().ToString();
  sm::Effect e;
  e.kind = sm::EffectKind::kStoreNode;
  e.node = sm::kNoNode;
  testing::Views views;
  const Result<uint32_t> r = StoreNode(*readonly, e, {views.At(1.0, 1.0, 0.0), "day", 120.0});
  EXPECT_FALSE(r.ok());
  const sm::Command c = NodeStoredCommand(8, r);
  EXPECT_EQ(c.kind, sm::CommandKind::kNodeStored);
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.request_id, 8u);
  EXPECT_NE(c.error, 0);
  EXPECT_NE(c.error, ENODATA) << "the features were enough; the file was the problem";
  auto n = store_->CountNodes();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0);
}

TEST_F(ServicesNodeStorage, RefusesAViewWithTooFewFeaturesAndWritesNothing) {
  testing::Views views;
  FeatureSet few = views.At(1.0, 1.0, 0.0);
  ASSERT_GE(few.size(), kMinNodeFeatures);
  few.features.resize(kMinNodeFeatures - 1);
  few.descriptors = few.descriptors.rowRange(0, static_cast<int>(kMinNodeFeatures - 1)).clone();
  sm::Effect e;
  e.kind = sm::EffectKind::kStoreNode;
  e.node = sm::kNoNode;
  const Result<uint32_t> r = StoreNode(*store_, e, {few, "night", 12.0});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ENODATA);
  EXPECT_NE(r.status().message().find("39 features"), std::string::npos) << r.status().message();
  EXPECT_EQ(NodeStoredCommand(2, r).error, ENODATA);
  auto n = store_->CountNodes();
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0);
}

TEST_F(ServicesNodeStorage, StoresTheRequestedNameAndRefusesItTwice) {
  testing::Views views;
  sm::Effect e;
  e.kind = sm::EffectKind::kStoreNode;
  e.node = sm::kNoNode;
  std::snprintf(e.name, sizeof(e.name), "%s", "kitchen");
  const Result<uint32_t> a = StoreNode(*store_, e, {views.At(1.0, 1.0, 0.0), "day", 120.0});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  auto g = LoadGraph(*store_);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->nodes[0].name, "kitchen");
  e.node = *a;
  const Result<uint32_t> b = StoreNode(*store_, e, {views.At(2.0, 1.0, 0.0), "day", 120.0});
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(NodeStoredCommand(3, b).error, EEXIST);
  e.name[0] = '\0';
  const Result<uint32_t> c = StoreNode(*store_, e, {views.At(2.0, 1.0, 0.0), "day", 120.0});
  ASSERT_TRUE(c.ok());
  g = LoadGraph(*store_);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->nodes[1].name, "node-" + std::to_string(*c));
}

}  // namespace
}  // namespace omninav::services
