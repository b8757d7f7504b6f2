// NodeCatalog: the taught graph (node ids, poses, names, scores, features; edges) as immutable
// snapshots. The storage thread publishes a new snapshot after every change; the vision thread
// (matching, localization) and the server thread (listing) take the newest one. Readers keep
// their snapshot alive as long as they use it, so a change never invalidates a view in use.
//
// Thread-safety: Publish() from the storage thread; Get() from any thread except the control
// thread (it takes a short mutex to copy a shared_ptr).
#pragma once

#include <memory>
#include <mutex>

#include "daemon/services/node_storage.h"

namespace omninav {

struct CatalogSnapshot {
  services::LoadedGraph graph;
  std::vector<services::NodeView> views;  // into graph.nodes
  uint32_t newest = sm::kNoNode;          // the node stored last by this daemon
  uint64_t version = 0;

  const services::LoadedNode* Find(uint32_t id) const {
    for (const auto& n : graph.nodes)
      if (n.id == id) return &n;
    return nullptr;
  }
};

class NodeCatalog {
 public:
  void Publish(std::shared_ptr<const CatalogSnapshot> s) {
    std::lock_guard<std::mutex> lock(mu_);
    snap_ = std::move(s);
  }
  std::shared_ptr<const CatalogSnapshot> Get() const {
    std::lock_guard<std::mutex> lock(mu_);
    return snap_;
  }

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const CatalogSnapshot> snap_ = std::make_shared<CatalogSnapshot>();
};

}  // namespace omninav
