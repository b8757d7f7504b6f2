// KeypointReader: a node's keypoints without its descriptors (about 1/16 of the node's bytes),
// for the localizer's word-level place verification of many candidates per query.
//
// One prepared statement on the store's connection, reused for every read; each read ends its
// read transaction before returning (so WAL checkpoints are never held up).
//
// Thread-safety: the thread that owns the MapStore; the store must outlive the reader.
#pragma once

#include <cstdint>
#include <vector>

#include "drivers/base/status.h"
#include "nav/vision/feature_set.h"
#include "storage/map_store.h"

namespace omninav::storage {

class KeypointReader {
 public:
  static Result<KeypointReader> Create(MapStore& store);
  // ENOENT for an unknown node; a clear error for a keypoint blob of the wrong size.
  Result<std::vector<Feature>> Read(int64_t node_id);

 private:
  explicit KeypointReader(SqliteStatement st) : st_(std::move(st)) {}
  SqliteStatement st_;
};

}  // namespace omninav::storage
