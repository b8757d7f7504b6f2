#include "nav/localization/map_index.h"

#include <opencv2/core.hpp>

#include <algorithm>

namespace omninav::localization {

Result<MapIndexReport> BuildMapIndex(storage::MapStore& store, const MapIndexOptions& options) {
  MapIndexReport report;
  auto blob = store.GetIndexBlob(kVocabularyName);
  if (!blob) return blob.take_status();
  std::optional<VocabularyTree> vocab;
  if (blob->has_value() && !options.retrain) {
    auto v = VocabularyTree::Deserialize(**blob);
    if (!v) return Status(v.status().code(), store.path() + ": " + v.status().message());
    vocab = std::move(*v);
  } else {
    auto nodes = store.ListNodes();
    if (!nodes) return nodes.take_status();
    int64_t total = 0;
    for (const auto& n : *nodes) total += n.feature_count;
    if (total < options.vocabulary.branching)
      return Status(ENODATA, store.path() + ": too few features in the map (" +
                                 std::to_string(total) + ") to train a vocabulary");
    // Every `step`-th descriptor over the whole map: even coverage of all places.
    const double step = std::max(
        1.0, static_cast<double>(total) / static_cast<double>(options.max_training_descriptors));
    cv::Mat sample;
    double next = 0;
    int64_t seen = 0;
    std::vector<cv::Mat> rows;
    for (const auto& n : *nodes) {
      if (n.feature_count == 0) continue;
      auto fs = store.GetFeatures(n.id);
      if (!fs) return fs.take_status();
      for (int i = 0; i < fs->descriptors.rows; ++i, ++seen) {
        if (static_cast<double>(seen) < next) continue;
        rows.push_back(fs->descriptors.row(i).clone());
        next += step;
      }
    }
    cv::vconcat(rows, sample);
    auto v = VocabularyTree::Train(sample, options.vocabulary);
    if (!v) return v.take_status();
    if (Status s = store.PutIndexBlob(kVocabularyName, v->Serialize()); !s.ok()) return s;
    report.trained = true;
    report.training_descriptors = static_cast<size_t>(sample.rows);
    vocab = std::move(*v);
  }
  report.words = vocab->num_words();
  std::vector<int64_t> todo;
  if (report.trained) {
    auto nodes = store.ListNodes();
    if (!nodes) return nodes.take_status();
    for (const auto& n : *nodes) todo.push_back(n.id);
  } else {
    auto missing = store.NodesMissingWords(kVocabularyName);
    if (!missing) return missing.take_status();
    todo = std::move(*missing);
  }
  std::vector<std::pair<int64_t, std::vector<uint32_t>>> batch;
  for (int64_t id : todo) {
    auto fs = store.GetFeatures(id);
    if (!fs) return fs.take_status();
    batch.emplace_back(id, vocab->QuantizeAll(fs->descriptors));
    if (batch.size() == 500) {
      if (Status s = store.PutNodeWordsBatch(kVocabularyName, batch); !s.ok()) return s;
      batch.clear();
    }
  }
  if (!batch.empty()) {
    if (Status s = store.PutNodeWordsBatch(kVocabularyName, batch); !s.ok()) return s;
  }
  report.nodes_indexed = todo.size();
  return report;
}

Result<Localizer> LoadLocalizer(storage::MapStore& store, FeatureProvider provider,
                                const LocalizerOptions& options, KeypointProvider keypoints) {
  auto blob = store.GetIndexBlob(kVocabularyName);
  if (!blob) return blob.take_status();
  if (!blob->has_value())
    return Status(ENODATA, store.path() +
                               ": the map has no localization index yet (build it: "
                               "BuildMapIndex / omninav-map index)");
  auto vocab = VocabularyTree::Deserialize(**blob);
  if (!vocab) return Status(vocab.status().code(), store.path() + ": " + vocab.status().message());
  auto words = store.LoadNodeWords(kVocabularyName);
  if (!words) return words.take_status();
  auto missing = store.NodesMissingWords(kVocabularyName);
  if (!missing) return missing.take_status();
  Localizer loc(std::move(*vocab), std::move(provider), options, std::move(keypoints));
  for (const auto& [id, w] : *words) loc.AddNodeWords(id, w);
  std::vector<std::pair<int64_t, std::vector<uint32_t>>> fresh;
  for (int64_t id : *missing) {
    auto fs = store.GetFeatures(id);
    if (!fs) return fs.take_status();
    fresh.emplace_back(id, loc.AddNode(id, *fs));
  }
  if (!fresh.empty() && !store.read_only()) {
    if (Status s = store.PutNodeWordsBatch(kVocabularyName, fresh); !s.ok()) return s;
  }
  loc.Prepare();
  return loc;
}

}  // namespace omninav::localization
