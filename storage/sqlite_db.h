// SqliteDb and SqliteStatement: RAII owners of a sqlite3* connection and a prepared statement.
//
// Every SQLite call on the map path goes through these so that handles are finalized/closed
// exactly once and every error becomes a Status carrying SQLite's own message and the SQL being
// run. Nothing here throws.
//
// Thread-safety: a connection and its statements belong to one thread (the storage thread in the
// daemon). SQLite is built thread-safe on Debian, but we never share a connection.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "drivers/base/status.h"

namespace omninav::storage {

class SqliteStatement;

class SqliteDb {
 public:
  SqliteDb() = default;
  ~SqliteDb();
  SqliteDb(SqliteDb&& o) noexcept;
  SqliteDb& operator=(SqliteDb&& o) noexcept;
  SqliteDb(const SqliteDb&) = delete;
  SqliteDb& operator=(const SqliteDb&) = delete;

  // `flags` are SQLITE_OPEN_* (SQLITE_OPEN_URI and _NOFOLLOW are not added implicitly).
  static Result<SqliteDb> Open(const std::string& path, int flags);

  bool valid() const { return db_ != nullptr; }
  sqlite3* get() const { return db_; }
  void Close();

  // Runs one or more statements without results.
  Status Exec(std::string_view sql);
  Result<SqliteStatement> Prepare(std::string_view sql);
  // First column of the first row as an integer / text (for PRAGMA queries).
  Result<int64_t> QueryInt(std::string_view sql);
  Result<std::string> QueryText(std::string_view sql);

  int64_t last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
  int changes() const { return sqlite3_changes(db_); }
  // SQLite's message for the last error, with `context` in front.
  Status Error(int rc, std::string_view context) const;

 private:
  explicit SqliteDb(sqlite3* db) : db_(db) {}
  sqlite3* db_ = nullptr;
};

class SqliteStatement {
 public:
  SqliteStatement() = default;
  ~SqliteStatement();
  SqliteStatement(SqliteStatement&& o) noexcept;
  SqliteStatement& operator=(SqliteStatement&& o) noexcept;
  SqliteStatement(const SqliteStatement&) = delete;
  SqliteStatement& operator=(const SqliteStatement&) = delete;

  bool valid() const { return stmt_ != nullptr; }

  // Parameters are 1-based like SQLite's. Binds copy the data (SQLITE_TRANSIENT) unless noted.
  Status BindInt(int index, int64_t v);
  Status BindDouble(int index, double v);
  Status BindText(int index, std::string_view v);
  Status BindBlob(int index, std::span<const uint8_t> v);
  Status BindNull(int index);

  // Step: true when a row is available, false when done; an error otherwise.
  Result<bool> Step();
  // Runs a statement that returns no rows (INSERT/UPDATE/DELETE) and resets it.
  Status Run();
  void Reset();

  int64_t ColumnInt(int col) const { return sqlite3_column_int64(stmt_, col); }
  double ColumnDouble(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string ColumnText(int col) const;
  // View valid until the next Step/Reset.
  std::span<const uint8_t> ColumnBlob(int col) const;
  bool ColumnIsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

 private:
  friend class SqliteDb;
  SqliteStatement(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Status BindResult(int rc, int index);
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back in the destructor unless Commit() succeeded.
class SqliteTransaction {
 public:
  static Result<SqliteTransaction> Begin(SqliteDb& db);
  ~SqliteTransaction();
  SqliteTransaction(SqliteTransaction&& o) noexcept : db_(std::exchange(o.db_, nullptr)) {}
  SqliteTransaction& operator=(SqliteTransaction&&) = delete;
  SqliteTransaction(const SqliteTransaction&) = delete;
  SqliteTransaction& operator=(const SqliteTransaction&) = delete;
  // Durable when it returns OK (synchronous=FULL): only then may the caller report success.
  Status Commit();

 private:
  explicit SqliteTransaction(SqliteDb* db) : db_(db) {}
  SqliteDb* db_ = nullptr;
};

}  // namespace omninav::storage
