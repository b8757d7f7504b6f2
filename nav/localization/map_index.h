// The localization index of a map file: the vocabulary (index_blobs) and every node's visual
// words (node_words), so that opening a large map reads a few MB of word ids instead of
// re-quantizing every descriptor.
//
// BuildMapIndex trains the vocabulary from the map's own descriptors (an even sample over the
// nodes) when the map has none, and writes words for every node that lacks them. LoadLocalizer
// reads both into a Localizer; nodes added since the last build (no words yet) are quantized on
// the spot (and their words saved if the store is writable).
//
// Thread-safety: uses the store on the caller's thread; see MapStore.
#pragma once

#include "drivers/base/status.h"
#include "nav/localization/localizer.h"
#include "nav/localization/vocabulary.h"
#include "storage/map_store.h"

namespace omninav::localization {

inline constexpr const char* kVocabularyName = "vocabulary/sift-tree-v1";

struct MapIndexOptions {
  VocabularyOptions vocabulary;
  size_t max_training_descriptors = 200000;
  bool retrain = false;  // train a new vocabulary even if the map has one (rewrites all words)
};

struct MapIndexReport {
  bool trained = false;
  size_t training_descriptors = 0;
  size_t words = 0;          // vocabulary size
  size_t nodes_indexed = 0;  // nodes whose words were (re)computed now
};

Result<MapIndexReport> BuildMapIndex(storage::MapStore& store, const MapIndexOptions& options = {});

// `provider` fetches a node's features at query time (e.g. from a second, read-only MapStore),
// `keypoints` its keypoints only (MapStore::GetKeypoints; nullptr: no word-level re-ranking).
// The index weights are built before it returns: the localizer is ready for its first query.
Result<Localizer> LoadLocalizer(storage::MapStore& store, FeatureProvider provider,
                                const LocalizerOptions& options = {},
                                KeypointProvider keypoints = nullptr);

}  // namespace omninav::localization
