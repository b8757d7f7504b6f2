#include "nav/localization/localizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace omninav::localization {

namespace {
double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
// Matches whose landmark kept its elevation (a rotation leaves elevations unchanged; a
// translation changes those of nearby landmarks).
size_t CountSameElevation(const FeatureSet& current, const FeatureSet& reference,
                          const std::vector<FeatureMatch>& matches, double max_residual_rad) {
  size_t n = 0;
  for (const FeatureMatch& m : matches) {
    const double de =
        static_cast<double>(current.features[static_cast<size_t>(m.current)].elevation_rad) -
        static_cast<double>(reference.features[static_cast<size_t>(m.reference)].elevation_rad);
    if (std::abs(de) <= max_residual_rad) ++n;
  }
  return n;
}

}  // namespace

Localizer::Localizer(VocabularyTree vocabulary, FeatureProvider provider, LocalizerOptions options,
                     KeypointProvider keypoints)
    : vocabulary_(std::move(vocabulary)),
      provider_(std::move(provider)),
      options_(std::move(options)),
      index_(vocabulary_.num_words()),
      keypoint_provider_(std::move(keypoints)) {}

std::vector<uint32_t> Localizer::AddNode(int64_t node, const FeatureSet& features) {
  std::vector<uint32_t> words = vocabulary_.QuantizeAll(features.descriptors);
  index_.Add(node, words);
  geometry_.erase(node);
  if (auto it = cache_.find(node); it != cache_.end()) {
    lru_.erase(it->second);
    cache_.erase(it);
  }
  return words;
}

void Localizer::AddNodeWords(int64_t node, const std::vector<uint32_t>& words) {
  index_.Add(node, words);
}

void Localizer::RemoveNode(int64_t node) {
  index_.Remove(node);
  geometry_.erase(node);
  if (auto it = cache_.find(node); it != cache_.end()) {
    lru_.erase(it->second);
    cache_.erase(it);
  }
}

Result<const FeatureSet*> Localizer::Fetch(int64_t node) {
  if (auto it = cache_.find(node); it != cache_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    return &it->second->second;
  }
  auto fs = provider_(node);
  if (!fs) return fs.take_status();
  lru_.emplace_front(node, std::move(*fs));
  cache_[node] = lru_.begin();
  while (lru_.size() > std::max<size_t>(1, options_.feature_cache_nodes)) {
    cache_.erase(lru_.back().first);
    lru_.pop_back();
  }
  return &lru_.front().second;
}

Result<const Localizer::NodeGeometry*> Localizer::FetchGeometry(int64_t node) {
  if (auto it = geometry_.find(node); it != geometry_.end()) return &it->second;
  auto kp = keypoint_provider_(node);
  if (!kp) return kp.take_status();
  if (geometry_.size() >= std::max<size_t>(1, options_.keypoint_cache_nodes)) geometry_.clear();
  NodeGeometry& g = geometry_[node];
  g.bearing_rad.reserve(kp->size());
  g.elevation_rad.reserve(kp->size());
  for (const Feature& f : *kp) {
    g.bearing_rad.push_back(f.bearing_rad);
    g.elevation_rad.push_back(f.elevation_rad);
  }
  return &g;
}

Result<std::vector<ShortlistEntry>> Localizer::VerifyWords(const FeatureSet& current,
                                                           const std::vector<uint32_t>& words,
                                                           std::vector<ShortlistEntry> candidates,
                                                           size_t keep) {
  // The query's features sorted by word, to find a node feature's partners by binary search.
  std::vector<std::pair<uint32_t, uint32_t>> by_word;  // (word, query feature)
  by_word.reserve(words.size());
  for (uint32_t i = 0; i < words.size(); ++i) by_word.push_back({words[i], i});
  std::sort(by_word.begin(), by_word.end());
  const double window = options_.rejection.max_bearing_residual_rad;
  const double max_de = options_.max_elevation_residual_rad;
  struct Scored {
    ShortlistEntry entry;
    double score;
    size_t order;
  };
  std::vector<Scored> scored;
  std::vector<double> diffs;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const std::vector<uint32_t>* node_words = index_.NodeWords(candidates[c].node);
    auto geo = FetchGeometry(candidates[c].node);
    if (!geo)
      return Status(geo.status().code(), "localize: node " + std::to_string(candidates[c].node) +
                                             ": " + geo.status().message());
    const NodeGeometry& g = **geo;
    double score = 0;
    if (node_words && node_words->size() == g.bearing_rad.size() && !node_words->empty()) {
      diffs.clear();
      for (size_t j = 0; j < node_words->size(); ++j) {
        auto it = std::lower_bound(by_word.begin(), by_word.end(),
                                   std::pair<uint32_t, uint32_t>{(*node_words)[j], 0});
        for (; it != by_word.end() && it->first == (*node_words)[j]; ++it) {
          const Feature& q = current.features[it->second];
          if (std::abs(static_cast<double>(q.elevation_rad) -
                       static_cast<double>(g.elevation_rad[j])) > max_de)
            continue;
          diffs.push_back(
              WrapPi(static_cast<double>(q.bearing_rad) - static_cast<double>(g.bearing_rad[j])));
        }
      }
      // Largest set of pairs within one rotation window (on the circle: sorted, doubled).
      std::sort(diffs.begin(), diffs.end());
      const size_t n = diffs.size();
      size_t best = 0;
      for (size_t a = 0, b = 0; a < n; ++a) {
        if (b < a) b = a;
        while (b + 1 < a + n) {
          const size_t nb = b + 1;
          const double d = nb < n ? diffs[nb] : diffs[nb - n] + kTwoPi;
          if (d - diffs[a] > 2 * window) break;
          b = nb;
        }
        best = std::max(best, b - a + 1);
      }
      score = static_cast<double>(best) / static_cast<double>(node_words->size());
    }
    scored.push_back({candidates[c], score, c});
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const Scored& a, const Scored& b) { return a.score > b.score; });
  std::vector<ShortlistEntry> out;
  for (size_t i = 0; i < scored.size() && i < keep; ++i) out.push_back(scored[i].entry);
  return out;
}

Result<LocalizationResult> Localizer::Localize(const FeatureSet& current) {
  if (current.descriptors.rows != static_cast<int>(current.features.size()) ||
      (!current.empty() &&
       (current.descriptors.cols != 128 || current.descriptors.type() != CV_32F)))
    return Status::Invalid("localize: current FeatureSet must have N x 128 CV_32F descriptors");
  LocalizationResult r;
  if (index_.size() == 0) {
    r.reason = "the map has no indexed nodes";
    return r;
  }
  if (current.empty()) {
    r.reason = "no features in the current view";
    return r;
  }
  auto t0 = std::chrono::steady_clock::now();
  const std::vector<uint32_t> words = vocabulary_.QuantizeAll(current.descriptors);
  r.quantize_ms = MsSince(t0);
  t0 = std::chrono::steady_clock::now();
  const bool verify_words = keypoint_provider_ != nullptr;
  std::vector<ShortlistEntry> shortlist =
      index_.Query(words, verify_words ? std::max(options_.prefilter_size, options_.shortlist_size)
                                       : options_.shortlist_size);
  r.shortlist_ms = MsSince(t0);
  if (shortlist.empty()) {
    r.reason = "no stored node shares a visual word with the current view";
    return r;
  }
  if (verify_words) {
    t0 = std::chrono::steady_clock::now();
    auto verified = VerifyWords(current, words, std::move(shortlist), options_.shortlist_size);
    if (!verified) return verified.take_status();
    shortlist = std::move(*verified);
    r.verify_words_ms = MsSince(t0);
  }
  for (const ShortlistEntry& s : shortlist) {
    t0 = std::chrono::steady_clock::now();
    auto ref = Fetch(s.node);
    r.fetch_ms += MsSince(t0);
    if (!ref)
      return Status(ref.status().code(),
                    "localize: node " + std::to_string(s.node) + ": " + ref.status().message());
    t0 = std::chrono::steady_clock::now();
    const FeatureSet& reference = **ref;
    auto matches = MatchFeatures(current, reference, options_.match);
    if (!matches) return matches.take_status();
    const RejectionResult rej = RejectOutliers(current, reference, *matches, options_.rejection);
    const size_t positives =
        CountSameElevation(current, reference, rej.inliers, options_.max_elevation_residual_rad);
    r.match_ms += MsSince(t0);
    Candidate c;
    c.node = s.node;
    c.bow_score = s.score;
    c.positive_matches = static_cast<int>(positives);
    c.node_features = static_cast<int>(reference.size());
    c.ratio = MatchingRatio(positives, reference.size());
    c.rotation_rad = rej.rotation_rad;
    r.candidates.push_back(c);
  }
  std::stable_sort(r.candidates.begin(), r.candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.ratio > b.ratio; });
  const Acceptance a = Decide(r.candidates, options_.acceptance);
  r.second_over_best = a.second_over_best;
  r.second_over_best_bound = a.second_over_best_bound;
  r.reason = a.reason;
  if (a.accepted) {
    r.accepted = true;
    r.node = r.candidates[0].node;
    r.rotation_rad = r.candidates[0].rotation_rad;
  }
  return r;
}

}  // namespace omninav::localization
