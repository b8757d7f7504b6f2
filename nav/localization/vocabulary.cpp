#include "nav/localization/vocabulary.h"

#include <opencv2/core.hpp>

#include <cstring>

namespace omninav::localization {

namespace {
constexpr uint32_t kMagic = 0x42564E4F;  // "ONVB"
constexpr uint32_t kFormat = 1;
constexpr int kDim = 128;

float Dist2(const float* a, const float* b) {
  float s = 0;
  for (int i = 0; i < kDim; ++i) {
    const float d = a[i] - b[i];
    s += d * d;
  }
  return s;
}
}  // namespace

Result<VocabularyTree> VocabularyTree::Train(const cv::Mat& descriptors,
                                             const VocabularyOptions& options) {
  if (descriptors.type() != CV_32F || descriptors.cols != kDim)
    return Status::Invalid("vocabulary: training descriptors must be N x 128 CV_32F");
  if (options.branching < 2 || options.depth < 1 || options.kmeans_iterations < 1)
    return Status::Invalid("vocabulary: branching >= 2, depth >= 1, kmeans_iterations >= 1");
  if (descriptors.rows < options.branching)
    return Status::Invalid("vocabulary: need at least " + std::to_string(options.branching) +
                           " training descriptors, got " + std::to_string(descriptors.rows));
  VocabularyTree v;
  v.options_ = options;
  v.nodes_.push_back({});
  v.centers_ = cv::Mat::zeros(1, kDim, CV_32F);
  std::vector<int> rows(static_cast<size_t>(descriptors.rows));
  for (int i = 0; i < descriptors.rows; ++i) rows[static_cast<size_t>(i)] = i;
  cv::RNG rng(options.seed);
  const cv::Mat sample = descriptors.isContinuous() ? descriptors : descriptors.clone();
  v.Split(sample, rows, 0, 0, rng);
  return v;
}

void VocabularyTree::Split(const cv::Mat& sample, std::vector<int>& rows, int node, int level,
                           cv::RNG& rng) {
  const int k = options_.branching;
  if (level == options_.depth || static_cast<int>(rows.size()) < k) {
    nodes_[static_cast<size_t>(node)].word = static_cast<int32_t>(num_words_++);
    return;
  }
  cv::Mat data(static_cast<int>(rows.size()), kDim, CV_32F);
  for (size_t i = 0; i < rows.size(); ++i)
    std::memcpy(data.ptr<float>(static_cast<int>(i)), sample.ptr<float>(rows[i]), kDim * 4);
  cv::Mat labels, centers;
  // cv::kmeans draws its k-means++ seeds from cv::theRNG(); seed it so training is reproducible.
  cv::theRNG().state = rng.next() | 1;
  cv::kmeans(data, k, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                              options_.kmeans_iterations, 1e-3),
             1, cv::KMEANS_PP_CENTERS, centers);
  const int first = static_cast<int>(nodes_.size());
  nodes_[static_cast<size_t>(node)].first_child = first;
  nodes_[static_cast<size_t>(node)].num_children = k;
  for (int c = 0; c < k; ++c) nodes_.push_back({});
  cv::vconcat(centers_, centers, centers_);
  std::vector<std::vector<int>> parts(static_cast<size_t>(k));
  for (size_t i = 0; i < rows.size(); ++i)
    parts[static_cast<size_t>(labels.at<int>(static_cast<int>(i)))].push_back(rows[i]);
  std::vector<int>().swap(rows);  // free before recursing
  for (int c = 0; c < k; ++c)
    Split(sample, parts[static_cast<size_t>(c)], first + c, level + 1, rng);
}

uint32_t VocabularyTree::Quantize(const float* d) const {
  int node = 0;
  for (;;) {
    const TreeNode& n = nodes_[static_cast<size_t>(node)];
    if (n.num_children == 0) return static_cast<uint32_t>(n.word);
    int best = n.first_child;
    float best_d = Dist2(d, centers_.ptr<float>(best));
    for (int c = 1; c < n.num_children; ++c) {
      const float dc = Dist2(d, centers_.ptr<float>(n.first_child + c));
      if (dc < best_d) {
        best_d = dc;
        best = n.first_child + c;
      }
    }
    node = best;
  }
}

std::vector<uint32_t> VocabularyTree::QuantizeAll(const cv::Mat& descriptors) const {
  std::vector<uint32_t> out(static_cast<size_t>(descriptors.rows));
  for (int i = 0; i < descriptors.rows; ++i)
    out[static_cast<size_t>(i)] = Quantize(descriptors.ptr<float>(i));
  return out;
}

std::vector<uint8_t> VocabularyTree::Serialize() const {
  // magic, format, branching, depth, iterations, seed(2 words), num_nodes, num_words, then per
  // node (first_child, num_children, word) and the centers.
  std::vector<uint32_t> head = {kMagic,
                                kFormat,
                                static_cast<uint32_t>(options_.branching),
                                static_cast<uint32_t>(options_.depth),
                                static_cast<uint32_t>(options_.kmeans_iterations),
                                static_cast<uint32_t>(options_.seed),
                                static_cast<uint32_t>(options_.seed >> 32),
                                static_cast<uint32_t>(nodes_.size()),
                                static_cast<uint32_t>(num_words_)};
  std::vector<uint8_t> out(head.size() * 4 + nodes_.size() * 12 + nodes_.size() * kDim * 4);
  uint8_t* p = out.data();
  std::memcpy(p, head.data(), head.size() * 4);
  p += head.size() * 4;
  for (const TreeNode& n : nodes_) {
    const int32_t v[3] = {n.first_child, n.num_children, n.word};
    std::memcpy(p, v, 12);
    p += 12;
  }
  std::memcpy(p, centers_.data, nodes_.size() * kDim * 4);
  return out;
}

Result<VocabularyTree> VocabularyTree::Deserialize(std::span<const uint8_t> blob) {
  constexpr size_t kHead = 9 * 4;
  if (blob.size() < kHead) return Status(EILSEQ, "vocabulary blob: too short");
  uint32_t head[9];
  std::memcpy(head, blob.data(), kHead);
  if (head[0] != kMagic) return Status(EILSEQ, "vocabulary blob: bad magic");
  if (head[1] != kFormat)
    return Status(ENOTSUP, "vocabulary blob: format " + std::to_string(head[1]) + " unsupported");
  const size_t n = head[7];
  if (n == 0 || blob.size() != kHead + n * 12 + n * kDim * 4)
    return Status(EILSEQ, "vocabulary blob: " + std::to_string(blob.size()) +
                              " bytes does not match " + std::to_string(n) + " tree nodes");
  VocabularyTree v;
  v.options_.branching = static_cast<int>(head[2]);
  v.options_.depth = static_cast<int>(head[3]);
  v.options_.kmeans_iterations = static_cast<int>(head[4]);
  v.options_.seed = head[5] | (uint64_t{head[6]} << 32);
  v.num_words_ = head[8];
  v.nodes_.resize(n);
  const uint8_t* p = blob.data() + kHead;
  size_t leaves = 0;
  for (size_t i = 0; i < n; ++i) {
    int32_t f[3];
    std::memcpy(f, p, 12);
    p += 12;
    v.nodes_[i] = {f[0], f[1], f[2]};
    const bool leaf = f[1] == 0;
    if (leaf ? (f[2] < 0 || static_cast<size_t>(f[2]) >= v.num_words_)
             : (f[0] <= static_cast<int32_t>(i) || f[1] < 0 ||
                static_cast<size_t>(f[0]) + static_cast<size_t>(f[1]) > n))
      return Status(EILSEQ, "vocabulary blob: tree node " + std::to_string(i) + " is malformed");
    leaves += leaf ? 1 : 0;
  }
  if (leaves != v.num_words_) return Status(EILSEQ, "vocabulary blob: word count mismatch");
  v.centers_.create(static_cast<int>(n), kDim, CV_32F);
  std::memcpy(v.centers_.data, p, n * kDim * 4);
  return v;
}

}  // namespace omninav::localization
