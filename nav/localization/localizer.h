// Localizer: which map node is the robot at? The paper's rule on top of an index that scales.
//
// 1. Quantize the current view's SIFT descriptors with the map's VocabularyTree.
// 2. Take the `prefilter_size` nodes with the highest tf-idf similarity (BowIndex) and re-rank
//    them by word-level place verification (below): feature pairs that share a visual word and
//    agree on one rotation and on elevation, counted against the node's features. Keep the best
//    `shortlist_size`. In a dense map (nodes 0.2-0.4 m apart) a dozen neighbours look alike to
//    tf-idf and the node the robot stands at is often not among the top 12 by similarity alone,
//    but it is the one with the most geometrically consistent words. This needs only the nodes'
//    keypoint geometry (a KeypointProvider, ~1 KB per node, cached), not their descriptors.
// 3. Match the current features exactly against each shortlisted node (nav/vision: L2 nearest
//    neighbour, Lowe ratio, cross-check), verify the matches as views from the same place (below)
//    and compute the matching ratio r = positive matches / the node's feature count (vision's
//    MatchingRatio).
// 4. Rank by r. Accept the best node by the paper's rule r_second / r_best <= 0.7, judged on the
//    ratios' confidence bounds, for a node with enough features and positive matches
//    (acceptance.h says why the point ratios accepted wrong nodes); otherwise report the ranked
//    candidates and why. With a single shortlisted node r_second is 0.
//
// Place verification. The question is "is the robot at this node?". A view taken at a node differs
// from the node's own view only by a rotation: every true match keeps its elevation and shifts its
// bearing by one common angle, to within the keypoint precision and keeps its SIFT scale. From a
// neighbouring node 0.2-0.4 m away, landmarks 1-4 m off move by several degrees of parallax, in
// bearing and in elevation. Homing's rejection window (45 deg, meant for views metres apart) lets
// every neighbour keep almost all its matches, and then the ratio ranks neighbours with fewer
// features first: that was why only 2 in 3 queries ranked the true node first. So the windows
// here are as tight as the keypoints repeat (0.5 deg bearing residual around the consensus
// rotation, 0.3 deg elevation change, scale within 2^0.5): the node the robot stands at keeps its
// matches, its neighbours keep only their far landmarks, and wrong places almost none. The
// windows are the measured precision: `omninav-bench localize --residuals` gives, for the matches
// between a query and the view stored at the same place (SIFT at detection_scale 0.5 on the
// 720 x 180 panorama, day and night queries, small and hall worlds), p95 0.36-0.50 deg in bearing
// and 0.29-0.33 deg in elevation, against p50 0.5-0.7 / 0.5-0.8 deg and p90 3-3.7 / 1.7-2.4 deg
// at the nearest node 0.24-0.52 m away. Session 3's 2 deg / 1 deg kept 4-6 times more of the
// neighbours' parallax than the true node needs, so 0.2 m neighbours often outranked it.
// A robot between nodes still ranks the nearest first (least parallax) but with fewer positives;
// a camera with coarser keypoints (a real lens, another resolution) needs its own measurement,
// and sparse maps wider windows.
//
// The index only decides which nodes are matched exactly; the decision itself is the paper's.
// Stored features are fetched through a FeatureProvider (typically MapStore::GetFeatures on the
// localizer's own read-only connection) and kept in a small LRU cache.
//
// Thread-safety: one owner thread (the vision thread in the daemon). Not shared.
#pragma once

#include <cstdint>
#include <functional>
#include <list>
#include <string>
#include <unordered_map>
#include <vector>

#include "drivers/base/status.h"
#include "nav/localization/acceptance.h"
#include "nav/localization/bow_index.h"
#include "nav/localization/vocabulary.h"
#include "nav/vision/angles.h"
#include "nav/vision/feature_set.h"
#include "nav/vision/matcher.h"
#include "nav/vision/outlier_rejection.h"

namespace omninav::localization {

using FeatureProvider = std::function<Result<FeatureSet>(int64_t node)>;
// A node's keypoints only (bearing, elevation ...), in feature order (MapStore::GetKeypoints).
using KeypointProvider = std::function<Result<std::vector<Feature>>(int64_t node)>;

struct LocalizerOptions {
  size_t prefilter_size = 64;  // tf-idf candidates re-ranked by word-level verification
  size_t shortlist_size = 8;   // of those, matched exactly
  size_t keypoint_cache_nodes = 20000;
  AcceptanceOptions acceptance;  // the paper's rule and its floors
  size_t feature_cache_nodes = 128;
  MatchOptions match;
  // Same-place verification (see above): the bearing window around the consensus rotation, the
  // scale window, and the elevation window.
  RejectionOptions rejection = {.max_bearing_residual_rad = RadFromDeg(0.5),
                                .max_abs_log2_scale_ratio = 0.5,
                                .min_inliers = 3};
  double max_elevation_residual_rad = RadFromDeg(0.3);
};

struct LocalizationResult {
  bool accepted = false;
  int64_t node = 0;  // the accepted node (0 when not accepted)
  double rotation_rad = 0;
  double second_over_best = 0;        // r_second / r_best (0 when r_best is 0)
  double second_over_best_bound = 0;  // the same on the ratios' bounds: what was judged
  std::vector<Candidate> candidates;  // ranked by ratio, best first
  std::string reason;
  // Where the time went, ms.
  double quantize_ms = 0, shortlist_ms = 0, verify_words_ms = 0, fetch_ms = 0, match_ms = 0;
};

class Localizer {
 public:
  // Without a KeypointProvider the word-level re-ranking is skipped (tf-idf order only).
  Localizer(VocabularyTree vocabulary, FeatureProvider provider, LocalizerOptions options = {},
            KeypointProvider keypoints = nullptr);

  // Indexes a node from its features (returns the words, for MapStore::PutNodeWords).
  std::vector<uint32_t> AddNode(int64_t node, const FeatureSet& features);
  // Indexes a node from words stored earlier (map open: no descriptors read).
  void AddNodeWords(int64_t node, const std::vector<uint32_t>& words);
  void RemoveNode(int64_t node);
  size_t size() const { return index_.size(); }
  // Builds the index weights now (otherwise the first Localize does).
  void Prepare() { index_.Prepare(); }

  // EINVAL for a malformed FeatureSet; otherwise a result (accepted or not, with the reason).
  Result<LocalizationResult> Localize(const FeatureSet& current);

  const VocabularyTree& vocabulary() const { return vocabulary_; }
  const LocalizerOptions& options() const { return options_; }

 private:
  Result<const FeatureSet*> Fetch(int64_t node);
  struct NodeGeometry {
    std::vector<float> bearing_rad, elevation_rad;
  };
  Result<const NodeGeometry*> FetchGeometry(int64_t node);
  // Re-ranks `candidates` (tf-idf order) by word-level place verification, keeps `keep`.
  Result<std::vector<ShortlistEntry>> VerifyWords(const FeatureSet& current,
                                                  const std::vector<uint32_t>& words,
                                                  std::vector<ShortlistEntry> candidates,
                                                  size_t keep);

  VocabularyTree vocabulary_;
  FeatureProvider provider_;
  LocalizerOptions options_;
  BowIndex index_;
  KeypointProvider keypoint_provider_;
  std::unordered_map<int64_t, NodeGeometry> geometry_;
  std::list<std::pair<int64_t, FeatureSet>> lru_;
  std::unordered_map<int64_t, std::list<std::pair<int64_t, FeatureSet>>::iterator> cache_;
};

}  // namespace omninav::localization
