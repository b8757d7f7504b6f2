#include "nav/localization/localizer.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <map>
#include <random>
#include <set>

#include "nav/localization/bow_index.h"
#include "nav/localization/map_index.h"
#include "nav/localization/vocabulary.h"
#include "tests/storage/test_util.h"

namespace omninav::localization {
namespace {

// A place: `n` features with SIFT-like descriptors drawn from a pool of "landmark" descriptors
// (so places share some appearance, as real rooms do) plus its own.
FeatureSet Place(uint32_t seed, int n, const cv::Mat& shared_pool) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  FeatureSet fs;
  fs.panorama_width_px = 720;
  fs.panorama_height_px = 180;
  fs.descriptors.create(n, 128, CV_32F);
  for (int i = 0; i < n; ++i) {
    Feature f;
    f.bearing_rad = 6.28f * u(rng) - 3.14f;
    f.elevation_rad = 0.2f * u(rng);
    f.scale = 2 + 4 * u(rng);
    f.octave = 1;
    fs.features.push_back(f);
    if (i % 4 == 0) {  // a quarter comes from the shared pool
      shared_pool.row(static_cast<int>(rng() % static_cast<unsigned>(shared_pool.rows)))
          .copyTo(fs.descriptors.row(i));
    } else {
      for (int k = 0; k < 128; ++k)
        fs.descriptors.at<float>(i, k) =
            static_cast<float>(static_cast<int>(u(rng) * u(rng) * 120));
    }
  }
  return fs;
}

// The same place seen again: each descriptor perturbed, a fifth of the features missing,
// the robot turned by `turn_rad` (every bearing shifts by -turn).
FeatureSet SeenAgain(const FeatureSet& p, uint32_t seed, float turn_rad) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 4.f);
  FeatureSet q;
  q.panorama_width_px = p.panorama_width_px;
  q.panorama_height_px = p.panorama_height_px;
  std::vector<cv::Mat> rows;
  for (size_t i = 0; i < p.size(); ++i) {
    if (rng() % 5 == 0) continue;
    Feature f = p.features[i];
    f.bearing_rad -= turn_rad;
    if (f.bearing_rad <= -3.14159265f) f.bearing_rad += 6.2831853f;
    q.features.push_back(f);
    cv::Mat r = p.descriptors.row(static_cast<int>(i)).clone();
    for (int k = 0; k < 128; ++k) r.at<float>(k) = std::max(0.f, r.at<float>(k) + noise(rng));
    rows.push_back(r);
  }
  cv::vconcat(rows, q.descriptors);
  return q;
}

// A node that shares `shared` of the view `q`'s own features (same bearings after a turn of
// `turn_rad`, same elevations and scales: the same landmarks seen from about the same place, each
// descriptor perturbed) and has `own` features of its own.
FeatureSet SharesWith(const FeatureSet& q, int shared, int own, uint32_t seed, float turn_rad,
                      const cv::Mat& pool) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 4.f);
  FeatureSet fs = Place(seed, own, pool);
  std::vector<cv::Mat> rows = {fs.descriptors};
  // Features i % 4 == 0 of a Place come from the shared pool (other nodes hold them too); take
  // the place's own ones.
  for (int n = 0, i = 1; n < shared; ++n, i += (i % 4 == 3) ? 2 : 1) {
    Feature f = q.features[static_cast<size_t>(i)];
    f.bearing_rad = static_cast<float>(WrapPi(static_cast<double>(f.bearing_rad + turn_rad)));
    fs.features.push_back(f);
    cv::Mat r = q.descriptors.row(i).clone();
    for (int k = 0; k < 128; ++k) r.at<float>(k) = std::max(0.f, r.at<float>(k) + noise(rng));
    rows.push_back(r);
  }
  cv::vconcat(rows, fs.descriptors);
  return fs;
}

void ExpectFirstTwo(const LocalizationResult& r, int64_t first, int64_t second) {
  ASSERT_GE(r.candidates.size(), 2u);
  EXPECT_EQ(r.candidates[0].node, first);
  EXPECT_EQ(r.candidates[1].node, second);
}

class LocalizerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    pool_.create(200, 128, CV_32F);
    cv::RNG rng(3);
    rng.fill(pool_, cv::RNG::UNIFORM, 0, 100);
    for (uint32_t i = 1; i <= 60; ++i) places_[i] = Place(i, 150, pool_);
    std::vector<cv::Mat> all;
    for (auto& [id, p] : places_) all.push_back(p.descriptors);
    cv::Mat train;
    cv::vconcat(all, train);
    auto v = VocabularyTree::Train(train, {.branching = 8, .depth = 3});
    ASSERT_TRUE(v.ok()) << v.status().ToString();
    vocab_ = std::move(*v);
  }
  Localizer Make(LocalizerOptions o = {}, bool verify_words = false) {
    KeypointProvider keypoints = nullptr;
    if (verify_words) {
      keypoints = [this](int64_t id) -> Result<std::vector<Feature>> {
        auto it = places_.find(static_cast<uint32_t>(id));
        if (it == places_.end()) return Status(ENOENT, "no node");
        return it->second.features;
      };
    }
    Localizer loc(
        vocab_,
        [this](int64_t id) -> Result<FeatureSet> {
          ++fetches_;
          auto it = places_.find(static_cast<uint32_t>(id));
          if (it == places_.end()) return Status(ENOENT, "no node");
          return it->second;
        },
        o, keypoints);
    for (auto& [id, p] : places_) loc.AddNode(id, p);
    return loc;
  }
  // These tests are about the decision: every node is matched exactly (no shortlist effects).
  static LocalizerOptions MatchEveryNode() {
    LocalizerOptions o;
    o.shortlist_size = 1000;
    return o;
  }
  cv::Mat pool_;
  std::map<uint32_t, FeatureSet> places_;
  VocabularyTree vocab_;
  int fetches_ = 0;
};

TEST_F(LocalizerTest, AcceptsTheRightPlaceEvenAfterATurn) {
  Localizer loc = Make();
  for (uint32_t id : {3u, 17u, 42u, 60u}) {
    auto r = loc.Localize(SeenAgain(places_[id], id * 7, 1.0f));
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_TRUE(r->accepted) << r->reason;
    EXPECT_EQ(r->node, id);
    EXPECT_NEAR(r->rotation_rad, 1.0, 0.1);
    ASSERT_GE(r->candidates.size(), 2u);
    EXPECT_EQ(r->candidates[0].node, id);
    EXPECT_LE(r->second_over_best, 0.7);
    EXPECT_GE(r->candidates[0].ratio, r->candidates[1].ratio);
    EXPECT_NE(r->reason.find("accepted"), std::string::npos);
  }
}

TEST_F(LocalizerTest, TwoIdenticalPlacesAreAmbiguousNotGuessed) {
  places_[61] = places_[5];  // a second node that looks exactly like node 5
  Localizer loc = Make();
  auto r = loc.Localize(SeenAgain(places_[5], 99, 0.0f));
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->accepted);
  EXPECT_EQ(r->node, 0);
  EXPECT_NE(r->reason.find("ambiguous"), std::string::npos) << r->reason;
  ASSERT_GE(r->candidates.size(), 2u);
  std::set<int64_t> top2 = {r->candidates[0].node, r->candidates[1].node};
  EXPECT_EQ(top2, (std::set<int64_t>{5, 61}));
  EXPECT_GT(r->second_over_best, 0.7);
}

// Look-alikes: nodes that see the same landmarks (identical descriptors, so tf-idf cannot tell
// them apart and ranks them first by id) from a few tenths of a metre away (each bearing moved by
// 5-20 deg of parallax). Word-level verification must bring the node the robot is at into an
// exact-matching shortlist of one; tf-idf order alone does not.
TEST_F(LocalizerTest, WordVerificationFindsThePlaceAmongLookAlikes) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> parallax(0.09f, 0.35f);
  for (uint32_t id = 1; id <= 4; ++id) {
    FeatureSet fs = places_[40];
    for (Feature& f : fs.features)
      f.bearing_rad = static_cast<float>(
          WrapPi(static_cast<double>(f.bearing_rad + (rng() % 2 ? 1.f : -1.f) * parallax(rng))));
    places_[id] = fs;
  }
  LocalizerOptions o;
  o.shortlist_size = 1;
  o.prefilter_size = 10;
  const FeatureSet query = SeenAgain(places_[40], 77, -0.8f);
  Localizer plain = Make(o);
  auto r0 = plain.Localize(query);
  ASSERT_TRUE(r0.ok());
  ASSERT_EQ(r0->candidates.size(), 1u);
  EXPECT_NE(r0->candidates[0].node, 40);  // a look-alike took the only slot
  Localizer verified = Make(o, true);
  auto r = verified.Localize(query);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->candidates.size(), 1u);
  EXPECT_EQ(r->candidates[0].node, 40);
  EXPECT_TRUE(r->accepted) << r->reason;
  EXPECT_EQ(r->node, 40);
  EXPECT_NEAR(r->rotation_rad, -0.8, 0.05);
}

// Session 3's wrong accept, in small: the node the robot stands at has no features (its view was
// dark), so it cannot be matched; two nodes nearby each re-find a few of the current features
// (14 and 9: far landmarks that survive the parallax). The point ratios pass the paper's rule
// (0.64 <= 0.7) on counts that differ by chance; the rule on the ratios' bounds must not.
TEST_F(LocalizerTest, AFeaturelessTrueNodeIsNotReplacedByANeighbourOnSmallCounts) {
  const FeatureSet query = Place(6100, 150, pool_);
  places_[61] = FeatureSet{};  // the true node: a dark view, no features
  places_[61].descriptors.create(0, 128, CV_32F);
  places_[62] = SharesWith(query, 14, 136, 6200, 0.5f, pool_);
  places_[63] = SharesWith(query, 9, 141, 6300, 0.5f, pool_);
  Localizer loc = Make(MatchEveryNode());
  auto r = loc.Localize(query);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ExpectFirstTwo(*r, 62, 63);
  // The situation the old rule accepted: enough positives, point ratios within 0.7.
  EXPECT_GE(r->candidates[0].positive_matches, 12);
  EXPECT_LE(r->second_over_best, 0.7);
  EXPECT_FALSE(r->accepted) << r->reason;
  EXPECT_EQ(r->node, 0);
  EXPECT_NE(r->reason.find("ambiguous"), std::string::npos) << r->reason;
  EXPECT_GT(r->second_over_best_bound, 0.7);
}

// The night case: the true node is matched but weakly (9 positives), a neighbour by chance a
// little better (14). Neither ranking is trustworthy on such counts: candidates, not a guess.
TEST_F(LocalizerTest, AWeaklySeenTrueNodeIsNotOutvotedByChance) {
  const FeatureSet query = Place(6400, 150, pool_);
  places_[64] = SharesWith(query, 9, 141, 6410, -1.2f, pool_);   // the true node
  places_[65] = SharesWith(query, 14, 136, 6510, -1.2f, pool_);  // a neighbour
  Localizer loc = Make(MatchEveryNode());
  auto r = loc.Localize(query);
  ASSERT_TRUE(r.ok());
  ExpectFirstTwo(*r, 65, 64);
  EXPECT_LE(r->second_over_best, 0.7);
  EXPECT_FALSE(r->accepted) << r->reason;
}

// A node too poor to be matched (20 features) re-finds 14 of the current ones: r = 0.7, far above
// the true node's 45 / 150 = 0.3, and even its lower bound passes the rule. It is a ratio of tiny
// numbers; it must not be accepted, and neither may the true node behind it (that would be a
// guess over an unjudgeable candidate).
TEST_F(LocalizerTest, ANodeWithTooFewFeaturesIsNeverAccepted) {
  const FeatureSet query = Place(6600, 150, pool_);
  places_[66] = SharesWith(query, 45, 105, 6610, 2.0f, pool_);  // the true node
  FeatureSet poor = SharesWith(query, 64, 6, 6710, 2.0f, pool_);
  // Keep 14 of the shared features (from the end: not the true node's 45) and the 6 own ones.
  std::vector<int> keep;
  for (int i = 0; i < 6; ++i) keep.push_back(i);
  for (int i = 70 - 14; i < 70; ++i) keep.push_back(i);
  FeatureSet small;
  small.panorama_width_px = poor.panorama_width_px;
  small.panorama_height_px = poor.panorama_height_px;
  std::vector<cv::Mat> rows;
  for (int i : keep) {
    small.features.push_back(poor.features[static_cast<size_t>(i)]);
    rows.push_back(poor.descriptors.row(i));
  }
  cv::vconcat(rows, small.descriptors);
  places_[67] = small;
  Localizer loc = Make(MatchEveryNode());
  auto r = loc.Localize(query);
  ASSERT_TRUE(r.ok());
  ExpectFirstTwo(*r, 67, 66);
  EXPECT_EQ(r->candidates[0].node_features, 20);
  EXPECT_GE(r->candidates[0].positive_matches, 12);
  EXPECT_FALSE(r->accepted) << r->reason;
  EXPECT_NE(r->reason.find("too few features"), std::string::npos) << r->reason;
  // Without the poor node the true one is accepted.
  loc.RemoveNode(67);
  auto r2 = loc.Localize(query);
  ASSERT_TRUE(r2.ok());
  EXPECT_TRUE(r2->accepted) << r2->reason;
  EXPECT_EQ(r2->node, 66);
}

TEST_F(LocalizerTest, AnUnknownPlaceIsNotAccepted) {
  Localizer loc = Make();
  auto r = loc.Localize(Place(5000, 150, pool_));
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->accepted) << r->reason;
}

TEST_F(LocalizerTest, EmptyInputsAndRemovals) {
  Localizer loc = Make();
  auto empty = loc.Localize(FeatureSet{});
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(empty->accepted);
  EXPECT_EQ(empty->reason, "no features in the current view");
  FeatureSet bad = places_[1];
  bad.descriptors = bad.descriptors.colRange(0, 64).clone();
  EXPECT_EQ(loc.Localize(bad).status().code(), EINVAL);
  loc.RemoveNode(9);
  auto r = loc.Localize(SeenAgain(places_[9], 1, 0.f));
  ASSERT_TRUE(r.ok());
  for (const auto& c : r->candidates) EXPECT_NE(c.node, 9);
  EXPECT_FALSE(r->accepted && r->node == 9);
  Localizer none(vocab_, [](int64_t) -> Result<FeatureSet> { return FeatureSet{}; });
  EXPECT_EQ(none.Localize(places_[1])->reason, "the map has no indexed nodes");
}

TEST_F(LocalizerTest, OnlyTheShortlistIsMatchedExactly) {
  LocalizerOptions o;
  o.shortlist_size = 5;
  Localizer loc = Make(o);
  fetches_ = 0;
  auto r = loc.Localize(SeenAgain(places_[20], 3, 0.3f));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->candidates.size(), 5u);
  EXPECT_EQ(fetches_, 5);
  EXPECT_EQ(r->node, 20);
  fetches_ = 0;
  (void)loc.Localize(SeenAgain(places_[20], 4, 0.3f));
  EXPECT_LT(fetches_, 5);  // cached
}

TEST(Vocabulary, SerializeRoundTripAndRejectsDamage) {
  cv::Mat train(500, 128, CV_32F);
  cv::RNG(1).fill(train, cv::RNG::UNIFORM, 0, 255);
  auto v = VocabularyTree::Train(train, {.branching = 5, .depth = 2});
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->num_words(), 25u);
  auto blob = v->Serialize();
  auto back = VocabularyTree::Deserialize(blob);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  for (int i = 0; i < 50; ++i)
    EXPECT_EQ(back->Quantize(train.ptr<float>(i)), v->Quantize(train.ptr<float>(i)));
  auto cut = blob;
  cut.resize(cut.size() - 4);
  EXPECT_EQ(VocabularyTree::Deserialize(cut).status().code(), EILSEQ);
  auto bad = blob;
  bad[0] ^= 0xff;
  EXPECT_FALSE(VocabularyTree::Deserialize(bad).ok());
  EXPECT_FALSE(VocabularyTree::Train(train.colRange(0, 64), {}).ok());
}

TEST(BowIndex, RanksBySharedRareWords) {
  BowIndex idx(10);
  idx.Add(1, {0, 1, 2, 3});
  idx.Add(2, {0, 1, 4, 5});
  idx.Add(3, {0, 6, 7, 8});
  auto s = idx.Query({0, 1, 4}, 2);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].node, 2);
  EXPECT_EQ(s[1].node, 1);
  EXPECT_GT(s[0].score, s[1].score);
  EXPECT_TRUE(idx.Query({0}, 3).empty());  // word 0 is in every node (idf 0): uninformative
  idx.Remove(2);
  EXPECT_TRUE(idx.Query({4, 5}, 3).empty());
}

TEST(MapIndex, BuildStoreAndReopenReadyToLocalize) {
  storage::testing::TempDir dir;
  const std::string path = dir.file("map.db");
  cv::Mat pool(200, 128, CV_32F);
  cv::RNG(3).fill(pool, cv::RNG::UNIFORM, 0, 100);
  std::map<int64_t, FeatureSet> placed;
  {
    auto store = storage::MapStore::Open(path, {.create_if_missing = true});
    ASSERT_TRUE(store.ok());
    EXPECT_EQ(LoadLocalizer(*store, nullptr).status().code(), ENODATA);
    for (uint32_t i = 1; i <= 30; ++i) {
      storage::NodeRecord n;
      n.features = Place(i, 120, pool);
      placed[*store->AddNode(n)] = n.features;
    }
    auto rep = BuildMapIndex(*store, {.vocabulary = {.branching = 6, .depth = 3}});
    ASSERT_TRUE(rep.ok()) << rep.status().ToString();
    EXPECT_TRUE(rep->trained);
    EXPECT_EQ(rep->nodes_indexed, 30u);
    // A node added later gets its words at the next build without retraining.
    storage::NodeRecord late;
    late.features = Place(77, 120, pool);
    placed[*store->AddNode(late)] = late.features;
    auto rep2 = BuildMapIndex(*store);
    ASSERT_TRUE(rep2.ok());
    EXPECT_FALSE(rep2->trained);
    EXPECT_EQ(rep2->nodes_indexed, 1u);
  }
  auto store = storage::MapStore::Open(path, {.read_only = true});
  ASSERT_TRUE(store.ok());
  auto reader = storage::MapStore::Open(path, {.read_only = true});
  ASSERT_TRUE(reader.ok());
  auto loc = LoadLocalizer(*store, [&](int64_t id) { return reader->GetFeatures(id); });
  ASSERT_TRUE(loc.ok()) << loc.status().ToString();
  EXPECT_EQ(loc->size(), 31u);
  const int64_t target = placed.rbegin()->first;
  auto r = loc->Localize(SeenAgain(placed[target], 5, -0.5f));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->accepted) << r->reason;
  EXPECT_EQ(r->node, target);
}

}  // namespace
}  // namespace omninav::localization
