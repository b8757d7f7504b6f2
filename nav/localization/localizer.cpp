#include "nav/localization/localizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace omninav::localization {

namespace {
double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
std::string Num(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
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

Localizer::Localizer(VocabularyTree vocabulary, FeatureProvider provider, LocalizerOptions options)
    : vocabulary_(std::move(vocabulary)),
      provider_(std::move(provider)),
      options_(std::move(options)),
      index_(vocabulary_.num_words()) {}

std::vector<uint32_t> Localizer::AddNode(int64_t node, const FeatureSet& features) {
  std::vector<uint32_t> words = vocabulary_.QuantizeAll(features.descriptors);
  index_.Add(node, words);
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
  const std::vector<ShortlistEntry> shortlist = index_.Query(words, options_.shortlist_size);
  r.shortlist_ms = MsSince(t0);
  if (shortlist.empty()) {
    r.reason = "no stored node shares a visual word with the current view";
    return r;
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
    c.ratio = MatchingRatio(positives, reference.size());
    c.rotation_rad = rej.rotation_rad;
    r.candidates.push_back(c);
  }
  std::stable_sort(r.candidates.begin(), r.candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.ratio > b.ratio; });
  const Candidate& best = r.candidates[0];
  const double r_second = r.candidates.size() > 1 ? r.candidates[1].ratio : 0.0;
  r.second_over_best = best.ratio > 0 ? r_second / best.ratio : 0.0;
  if (best.positive_matches < options_.min_positive_matches) {
    r.reason = "too few positive matches at the best node (" +
               std::to_string(best.positive_matches) + " < " +
               std::to_string(options_.min_positive_matches) + ")";
  } else if (r.second_over_best > options_.accept_ratio) {
    r.reason = "ambiguous: r_second / r_best = " + Num(r.second_over_best, 3) + " > " +
               Num(options_.accept_ratio, 2);
  } else {
    r.accepted = true;
    r.node = best.node;
    r.rotation_rad = best.rotation_rad;
    r.reason = "accepted: r_second / r_best = " + Num(r.second_over_best, 3) +
               " <= " + Num(options_.accept_ratio, 2);
  }
  return r;
}

}  // namespace omninav::localization
