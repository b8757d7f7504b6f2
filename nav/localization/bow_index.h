// BowIndex: an inverted file over visual words with tf-idf weights, to shortlist the map nodes
// whose views share the most (informative) words with the current view.
//
// Each node is a vector of word frequencies weighted by idf = ln(N / n_w) (N nodes, n_w nodes
// holding word w), L2-normalised; a query scores every node that shares a word with it by the dot
// product, walking only those words' posting lists. Weights are computed when the index is
// (re)built — lazily, on the first query after nodes were added or removed — so a map that grows
// by one node pays one rebuild (a few ms for 10,000 nodes), not a rescan per query.
//
// Thread-safety: one owner thread; Query() may rebuild and is therefore non-const.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace omninav::localization {

struct ShortlistEntry {
  int64_t node = 0;
  float score = 0;  // cosine similarity of tf-idf vectors, in [0, 1]
};

class BowIndex {
 public:
  explicit BowIndex(size_t num_words = 0) : num_words_(num_words) {}
  // Replaces the node's words if it is already indexed. Word ids >= num_words are ignored.
  void Add(int64_t node, const std::vector<uint32_t>& words);
  void Remove(int64_t node);
  size_t size() const { return node_words_.size(); }
  bool Contains(int64_t node) const { return node_words_.count(node) > 0; }

  // The `k` best nodes for the query's words, best first (fewer if fewer share any word).
  std::vector<ShortlistEntry> Query(const std::vector<uint32_t>& words, size_t k);
  // Builds the weights now instead of on the next Query (a map that opens "ready" is ready).
  void Prepare() {
    if (dirty_) Rebuild();
  }
  // The node's words in feature order (as added), or nullptr.
  const std::vector<uint32_t>* NodeWords(int64_t node) const {
    auto it = node_words_.find(node);
    return it == node_words_.end() ? nullptr : &it->second;
  }

 private:
  void Rebuild();

  size_t num_words_;
  std::unordered_map<int64_t, std::vector<uint32_t>> node_words_;
  bool dirty_ = true;
  // Built state.
  std::vector<int64_t> ids_;           // dense index -> node id
  std::vector<float> idf_;             // per word
  std::vector<uint32_t> post_offset_;  // per word, into post_node_/post_weight_ (num_words + 1)
  std::vector<uint32_t> post_node_;    // dense node index
  std::vector<float> post_weight_;     // normalised tf-idf of the word in that node
  std::vector<float> scores_;          // scratch, per dense node
  std::vector<uint32_t> touched_;      // scratch
};

}  // namespace omninav::localization
