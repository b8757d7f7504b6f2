#include "nav/localization/bow_index.h"

#include <algorithm>
#include <cmath>

namespace omninav::localization {

void BowIndex::Add(int64_t node, const std::vector<uint32_t>& words) {
  node_words_[node] = words;
  dirty_ = true;
}

void BowIndex::Remove(int64_t node) {
  if (node_words_.erase(node)) dirty_ = true;
}

void BowIndex::Rebuild() {
  const size_t n = node_words_.size();
  ids_.clear();
  ids_.reserve(n);
  for (const auto& [id, w] : node_words_) ids_.push_back(id);
  std::sort(ids_.begin(), ids_.end());  // deterministic order, whatever the hash map does
  // Per node: (word, count) pairs.
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> counts(n);
  std::vector<uint32_t> df(num_words_, 0);
  std::vector<uint32_t> sorted;
  for (size_t i = 0; i < n; ++i) {
    sorted = node_words_.at(ids_[i]);
    sorted.erase(std::remove_if(sorted.begin(), sorted.end(),
                                [this](uint32_t w) { return w >= num_words_; }),
                 sorted.end());
    std::sort(sorted.begin(), sorted.end());
    for (size_t j = 0; j < sorted.size();) {
      size_t e = j;
      while (e < sorted.size() && sorted[e] == sorted[j]) ++e;
      counts[i].push_back({sorted[j], static_cast<uint32_t>(e - j)});
      ++df[sorted[j]];
      j = e;
    }
  }
  idf_.assign(num_words_, 0.f);
  for (size_t w = 0; w < num_words_; ++w)
    if (df[w] > 0) idf_[w] = std::log(static_cast<float>(n) / static_cast<float>(df[w]));
  post_offset_.assign(num_words_ + 1, 0);
  for (size_t w = 0; w < num_words_; ++w) post_offset_[w + 1] = post_offset_[w] + df[w];
  post_node_.resize(post_offset_.back());
  post_weight_.resize(post_offset_.back());
  std::vector<uint32_t> fill(post_offset_.begin(), post_offset_.end() - 1);
  for (size_t i = 0; i < n; ++i) {
    float norm2 = 0;
    for (auto [w, c] : counts[i])
      norm2 += (static_cast<float>(c) * idf_[w]) * (static_cast<float>(c) * idf_[w]);
    const float inv = norm2 > 0 ? 1.0f / std::sqrt(norm2) : 0.f;
    for (auto [w, c] : counts[i]) {
      const uint32_t s = fill[w]++;
      post_node_[s] = static_cast<uint32_t>(i);
      post_weight_[s] = static_cast<float>(c) * idf_[w] * inv;
    }
  }
  scores_.assign(n, 0.f);
  dirty_ = false;
}

std::vector<ShortlistEntry> BowIndex::Query(const std::vector<uint32_t>& words, size_t k) {
  if (dirty_) Rebuild();
  std::vector<ShortlistEntry> out;
  if (ids_.empty() || k == 0) return out;
  std::vector<uint32_t> q = words;
  q.erase(std::remove_if(q.begin(), q.end(), [this](uint32_t w) { return w >= num_words_; }),
          q.end());
  std::sort(q.begin(), q.end());
  std::vector<std::pair<uint32_t, float>> qw;
  float norm2 = 0;
  for (size_t j = 0; j < q.size();) {
    size_t e = j;
    while (e < q.size() && q[e] == q[j]) ++e;
    const float v = static_cast<float>(e - j) * idf_[q[j]];
    if (v > 0) {
      qw.push_back({q[j], v});
      norm2 += v * v;
    }
    j = e;
  }
  if (norm2 <= 0) return out;
  const float inv = 1.0f / std::sqrt(norm2);
  touched_.clear();
  for (auto [w, v] : qw) {
    const float qv = v * inv;
    for (uint32_t s = post_offset_[w]; s < post_offset_[w + 1]; ++s) {
      const uint32_t i = post_node_[s];
      if (scores_[i] == 0.f) touched_.push_back(i);
      scores_[i] += qv * post_weight_[s];
    }
  }
  const size_t take = std::min(k, touched_.size());
  std::partial_sort(touched_.begin(), touched_.begin() + static_cast<std::ptrdiff_t>(take),
                    touched_.end(), [this](uint32_t a, uint32_t b) {
                      return scores_[a] != scores_[b] ? scores_[a] > scores_[b] : ids_[a] < ids_[b];
                    });
  for (size_t j = 0; j < take; ++j) out.push_back({ids_[touched_[j]], scores_[touched_[j]]});
  for (uint32_t i : touched_) scores_[i] = 0.f;
  return out;
}

}  // namespace omninav::localization
