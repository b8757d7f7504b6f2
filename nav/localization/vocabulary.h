// VocabularyTree: a visual vocabulary of SIFT descriptors built by hierarchical k-means
// (Nister & Stewenius 2006): `branching` clusters per level, `depth` levels, so up to
// branching^depth words, and quantizing a descriptor costs only branching x depth distance
// computations instead of one per word.
//
// Serialized into the map file (MapStore::PutIndexBlob) so a map opens ready to localize without
// retraining. The blob is versioned and every size is checked on load.
//
// Thread-safety: immutable after Train()/Deserialize(); Quantize() is const and may run on any
// thread.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <span>
#include <vector>

#include "drivers/base/status.h"

namespace omninav::localization {

struct VocabularyOptions {
  int branching = 10;
  int depth = 4;
  int kmeans_iterations = 8;
  uint64_t seed = 1;
};

class VocabularyTree {
 public:
  // `descriptors`: N x 128 CV_32F training sample (a few hundred thousand is plenty).
  static Result<VocabularyTree> Train(const cv::Mat& descriptors, const VocabularyOptions& options);
  static Result<VocabularyTree> Deserialize(std::span<const uint8_t> blob);
  std::vector<uint8_t> Serialize() const;

  // Word id of one descriptor row (128 floats) / of every row.
  uint32_t Quantize(const float* descriptor) const;
  std::vector<uint32_t> QuantizeAll(const cv::Mat& descriptors) const;

  size_t num_words() const { return num_words_; }
  const VocabularyOptions& options() const { return options_; }

 private:
  struct TreeNode {
    int32_t first_child = -1;  // index into nodes_; children are contiguous
    int32_t num_children = 0;
    int32_t word = -1;  // leaf: word id
  };
  void Split(const cv::Mat& sample, std::vector<int>& rows, int node, int level, cv::RNG& rng);

  VocabularyOptions options_;
  std::vector<TreeNode> nodes_;
  cv::Mat centers_;  // nodes_.size() x 128 CV_32F (row 0, the root, unused)
  size_t num_words_ = 0;
};

}  // namespace omninav::localization
