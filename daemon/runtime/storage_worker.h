// StorageWorker: omninavd's storage thread. Owns the map file (storage/MapStore at --db), stores
// nodes for the state machine (kStoreNode, the view handed over by the vision thread) and answers
// kNodeStored, writes waypoint scores, plans routes (kPlanRoute -> Dijkstra over the taught graph
// -> kRoute) and publishes the graph to the NodeCatalog after every change.
//
// Thread-safety: Open() and LoadCatalog() on the main thread before Run(); Run() on the storage
// thread; RequestStop() from any thread.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "daemon/runtime/node_catalog.h"
#include "daemon/runtime/perception.h"
#include "storage/map_store.h"

namespace omninav {

class StorageWorker {
 public:
  StorageWorker(Perception& p, NodeCatalog& catalog) : p_(p), catalog_(catalog) {}
  // Opens (creating if missing) the map and publishes the stored graph. Errors are fatal at
  // start-up (a damaged or foreign file is reported and left untouched by MapStore).
  Status Open(const std::string& db_path);
  void Run();
  void RequestStop() {
    stop_.store(true, std::memory_order_release);
    p_.storage_wake.Notify();
  }
  int store_failures() const { return failures_.load(); }

 private:
  void Plan(const sm::Effect& e);
  void Handle(StorageJob& job);
  void Republish(uint32_t newest);

  Perception& p_;
  NodeCatalog& catalog_;
  std::optional<storage::MapStore> store_;
  std::shared_ptr<const CatalogSnapshot> snap_;
  std::atomic<bool> stop_{false};
  std::atomic<int> failures_{0};
};

}  // namespace omninav
