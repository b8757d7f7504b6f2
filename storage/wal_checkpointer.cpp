#include "storage/wal_checkpointer.h"

namespace omninav::storage {

Result<std::unique_ptr<WalCheckpointer>> WalCheckpointer::Start(const std::string& path,
                                                                int threshold_pages) {
  std::unique_ptr<WalCheckpointer> c(new WalCheckpointer());
  c->path_ = path;
  c->threshold_pages_ = threshold_pages > 0 ? threshold_pages : 1000;
  // The error message is read before the half-opened connection is closed.
  auto fail = [&](int rc) {
    Status s(EIO, path + ": checkpoint connection: " +
                      (c->db_ ? sqlite3_errmsg(c->db_) : sqlite3_errstr(rc)));
    sqlite3_close_v2(c->db_);
    c->db_ = nullptr;
    return s;
  };
  const int rc = sqlite3_open_v2(path.c_str(), &c->db_, SQLITE_OPEN_READWRITE, nullptr);
  if (rc != SQLITE_OK) return fail(rc);
  // Its own closing must not checkpoint-and-delete the WAL under the writer's feet: the writer's
  // connection is the last to close and does that.
  sqlite3_wal_autocheckpoint(c->db_, 0);
  sqlite3_busy_timeout(c->db_, 100);
  // A connection learns that the file is in WAL mode on its first read; until then a checkpoint
  // on it is a no-op that reports success.
  if (const int read_rc =
          sqlite3_exec(c->db_, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr);
      read_rc != SQLITE_OK)
    return fail(read_rc);
  c->thread_ = std::thread([p = c.get()] { p->Run(); });
  return c;
}

WalCheckpointer::~WalCheckpointer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  sqlite3_close_v2(db_);
}

void WalCheckpointer::Attach(sqlite3* writer) {
  sqlite3_wal_hook(writer, &WalCheckpointer::OnCommit, this);
}

void WalCheckpointer::Detach(sqlite3* writer) {
  sqlite3_wal_hook(writer, nullptr, nullptr);
}

int WalCheckpointer::OnCommit(void* self, sqlite3* db, const char* /*schema*/, int wal_pages) {
  auto* c = static_cast<WalCheckpointer*>(self);
  if (wal_pages >= kBackpressureFactor * c->threshold_pages_) {
    // Writes faster than the thread can catch up (a bulk import): the WAL restarts only after a
    // checkpoint that caught up with it, so do one here, as SQLite's automatic checkpoint would.
    // BUSY (the thread is at it) is fine: the next commit comes back here.
    (void)sqlite3_wal_checkpoint_v2(db, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    return SQLITE_OK;
  }
  if (wal_pages >= c->threshold_pages_) {
    {
      std::lock_guard<std::mutex> lock(c->mu_);
      c->pending_ = true;
    }
    c->wake_.notify_one();
  }
  return SQLITE_OK;  // the commit itself succeeded whatever happens here
}

void WalCheckpointer::Run() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    wake_.wait(lock, [this] { return pending_ || stop_; });
    if (stop_) return;
    pending_ = false;
    lock.unlock();
    int log_frames = 0, done_frames = 0;
    const int rc = sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_PASSIVE, &log_frames,
                                             &done_frames);
    lock.lock();
    if (rc == SQLITE_OK) {
      ++checkpoints_;
    } else if (rc != SQLITE_BUSY) {
      last_error_ = Status(EIO, path_ + ": background checkpoint: " + sqlite3_errmsg(db_));
    }
  }
}

uint64_t WalCheckpointer::checkpoints() const {
  std::lock_guard<std::mutex> lock(mu_);
  return checkpoints_;
}

Status WalCheckpointer::last_error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_error_;
}

}  // namespace omninav::storage
