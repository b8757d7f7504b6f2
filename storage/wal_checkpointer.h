// WalCheckpointer: copies a map's write-ahead log back into the database file on its own thread,
// so that work is not part of the commit that happens to cross SQLite's checkpoint threshold.
//
// Why: with SQLite's automatic checkpoint, the commit that fills the WAL past 1000 pages (~4 MB,
// every ~100 nodes of 36 KB) also writes those pages into the database file and fsyncs it before
// COMMIT returns — an AddNode that already was durable then waits for a second, larger write.
// That is most of AddNode's tail beyond the disk's own fsync latency. Here the writer's
// connection has no automatic checkpoint; its WAL hook (called by SQLite after each commit with
// the WAL's size) wakes this thread once the WAL holds `threshold_pages`, and the thread runs a
// PASSIVE checkpoint on its own connection: it copies what no reader still needs, never blocks
// the writer or readers, and is crash-safe like any SQLite checkpoint (a kill -9 in the middle
// leaves the WAL to be replayed on the next open). The last connection to close still
// checkpoints everything and removes the WAL, as before.
//
// The WAL restarts from its beginning only after a checkpoint that caught up with every frame, so
// when commits come faster than the thread copies (a bulk import) the commit that finds the WAL
// at kBackpressureFactor x the threshold checkpoints synchronously, as SQLite would have: the WAL
// stays bounded. A robot adding a node every few seconds never gets there.
//
// A failed checkpoint (disk full) leaves the WAL longer, not the map damaged; the next wake-up
// tries again, and last_error() says what happened.
//
// Thread-safety: Attach/the WAL hook run on the writer's thread (the MapStore owner); the
// checkpoint runs on the internal thread with its own connection; last_error() from any thread.
#pragma once

#include <sqlite3.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "drivers/base/status.h"

namespace omninav::storage {

class WalCheckpointer {
 public:
  // Opens its own connection to `path` and starts the thread; then Attach() the writer.
  static constexpr int kBackpressureFactor = 4;

  static Result<std::unique_ptr<WalCheckpointer>> Start(const std::string& path,
                                                        int threshold_pages = 1000);
  ~WalCheckpointer();  // stops and joins the thread (a running checkpoint finishes first)
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

  // Replaces `writer`'s automatic checkpoint with a wake-up of this thread. The WalCheckpointer
  // must outlive the hook: Detach() (or close `writer`) before destroying it.
  void Attach(sqlite3* writer);
  static void Detach(sqlite3* writer);

  // Completed background checkpoints (tests, benchmarks).
  uint64_t checkpoints() const;
  Status last_error() const;

 private:
  WalCheckpointer() = default;
  static int OnCommit(void* self, sqlite3* db, const char* schema, int wal_pages);
  void Run();

  std::string path_;
  int threshold_pages_ = 1000;
  sqlite3* db_ = nullptr;  // the thread's own connection
  mutable std::mutex mu_;
  std::condition_variable wake_;
  bool pending_ = false, stop_ = false;
  uint64_t checkpoints_ = 0;
  Status last_error_;
  std::thread thread_;
};

}  // namespace omninav::storage
