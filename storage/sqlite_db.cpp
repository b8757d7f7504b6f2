#include "storage/sqlite_db.h"

#include <utility>

namespace omninav::storage {

namespace {
// SQLite result codes to errno-style codes for Status (the message keeps SQLite's own text).
int ErrnoFor(int rc) {
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return EBUSY;
    case SQLITE_NOMEM:
      return ENOMEM;
    case SQLITE_READONLY:
    case SQLITE_PERM:
    case SQLITE_AUTH:
      return EACCES;
    case SQLITE_CANTOPEN:
      return ENOENT;
    case SQLITE_FULL:
      return ENOSPC;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return EILSEQ;
    case SQLITE_CONSTRAINT:
    case SQLITE_MISMATCH:
    case SQLITE_RANGE:
    case SQLITE_TOOBIG:
      return EINVAL;
    default:
      return EIO;
  }
}
}  // namespace

SqliteDb::~SqliteDb() {
  Close();
}

SqliteDb::SqliteDb(SqliteDb&& o) noexcept : db_(std::exchange(o.db_, nullptr)) {}

SqliteDb& SqliteDb::operator=(SqliteDb&& o) noexcept {
  if (this != &o) {
    Close();
    db_ = std::exchange(o.db_, nullptr);
  }
  return *this;
}

void SqliteDb::Close() {
  // sqlite3_close_v2 defers the close until outstanding statements are finalized, so a forgotten
  // statement cannot leak the connection.
  if (db_) sqlite3_close_v2(db_);
  db_ = nullptr;
}

Result<SqliteDb> SqliteDb::Open(const std::string& path, int flags) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  SqliteDb db(raw);  // owns raw even on failure (sqlite3_open_v2 may allocate it)
  if (rc != SQLITE_OK) {
    std::string msg = raw ? sqlite3_errmsg(raw) : sqlite3_errstr(rc);
    return Status(ErrnoFor(rc), path + ": cannot open: " + msg);
  }
  sqlite3_extended_result_codes(raw, 1);
  // A second process (the CLI reading while the daemon writes) waits briefly instead of failing.
  sqlite3_busy_timeout(raw, 2000);
  return db;
}

Status SqliteDb::Error(int rc, std::string_view context) const {
  std::string msg(context);
  msg += ": ";
  msg += db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
  return Status(ErrnoFor(rc), std::move(msg));
}

Status SqliteDb::Exec(std::string_view sql) {
  char* err = nullptr;
  const std::string s(sql);
  const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    return Status(ErrnoFor(rc), "sqlite: " + msg + " (in: " + s.substr(0, 80) + ")");
  }
  return Status::Ok();
}

Result<SqliteStatement> SqliteDb::Prepare(std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return Error(rc, "sqlite prepare '" + std::string(sql.substr(0, 80)) + "'");
  }
  return SqliteStatement(db_, stmt);
}

Result<int64_t> SqliteDb::QueryInt(std::string_view sql) {
  auto st = Prepare(sql);
  if (!st) return st.take_status();
  auto row = st->Step();
  if (!row) return row.take_status();
  if (!*row) return Status(EIO, "sqlite: no row from '" + std::string(sql) + "'");
  return st->ColumnInt(0);
}

Result<std::string> SqliteDb::QueryText(std::string_view sql) {
  auto st = Prepare(sql);
  if (!st) return st.take_status();
  auto row = st->Step();
  if (!row) return row.take_status();
  if (!*row) return Status(EIO, "sqlite: no row from '" + std::string(sql) + "'");
  return st->ColumnText(0);
}

SqliteStatement::~SqliteStatement() {
  if (stmt_) sqlite3_finalize(stmt_);
}

SqliteStatement::SqliteStatement(SqliteStatement&& o) noexcept
    : db_(std::exchange(o.db_, nullptr)), stmt_(std::exchange(o.stmt_, nullptr)) {}

SqliteStatement& SqliteStatement::operator=(SqliteStatement&& o) noexcept {
  if (this != &o) {
    if (stmt_) sqlite3_finalize(stmt_);
    db_ = std::exchange(o.db_, nullptr);
    stmt_ = std::exchange(o.stmt_, nullptr);
  }
  return *this;
}

Status SqliteStatement::BindResult(int rc, int index) {
  if (rc == SQLITE_OK) return Status::Ok();
  return Status(ErrnoFor(rc), "sqlite bind #" + std::to_string(index) + ": " + sqlite3_errstr(rc));
}

Status SqliteStatement::BindInt(int index, int64_t v) {
  return BindResult(sqlite3_bind_int64(stmt_, index, v), index);
}
Status SqliteStatement::BindDouble(int index, double v) {
  return BindResult(sqlite3_bind_double(stmt_, index, v), index);
}
Status SqliteStatement::BindText(int index, std::string_view v) {
  return BindResult(
      sqlite3_bind_text64(stmt_, index, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8), index);
}
Status SqliteStatement::BindBlob(int index, std::span<const uint8_t> v) {
  // A zero-length blob must still be a blob (not NULL): SQLite binds NULL for a null pointer.
  static const uint8_t kEmpty = 0;
  const void* p = v.empty() ? &kEmpty : v.data();
  return BindResult(sqlite3_bind_blob64(stmt_, index, p, v.size(), SQLITE_TRANSIENT), index);
}
Status SqliteStatement::BindNull(int index) {
  return BindResult(sqlite3_bind_null(stmt_, index), index);
}

Result<bool> SqliteStatement::Step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  std::string sql = sqlite3_sql(stmt_) ? sqlite3_sql(stmt_) : "";
  return Status(ErrnoFor(rc), "sqlite step '" + sql.substr(0, 80) + "': " + sqlite3_errmsg(db_));
}

Status SqliteStatement::Run() {
  auto r = Step();
  Reset();
  if (!r) return r.take_status();
  return Status::Ok();
}

void SqliteStatement::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

std::string SqliteStatement::ColumnText(int col) const {
  const auto* p = sqlite3_column_text(stmt_, col);
  const int n = sqlite3_column_bytes(stmt_, col);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<size_t>(n)) : std::string();
}

std::span<const uint8_t> SqliteStatement::ColumnBlob(int col) const {
  const auto* p = static_cast<const uint8_t*>(sqlite3_column_blob(stmt_, col));
  const int n = sqlite3_column_bytes(stmt_, col);
  if (!p || n <= 0) return {};
  return {p, static_cast<size_t>(n)};
}

Result<SqliteTransaction> SqliteTransaction::Begin(SqliteDb& db) {
  // IMMEDIATE takes the write lock now, so a busy database fails here and not at COMMIT.
  if (Status s = db.Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
  return SqliteTransaction(&db);
}

SqliteTransaction::~SqliteTransaction() {
  if (db_) (void)db_->Exec("ROLLBACK");
}

Status SqliteTransaction::Commit() {
  if (!db_) return Status(EINVAL, "sqlite: transaction already finished");
  Status s = db_->Exec("COMMIT");
  if (s.ok()) db_ = nullptr;  // on failure the destructor rolls back
  return s;
}

}  // namespace omninav::storage
