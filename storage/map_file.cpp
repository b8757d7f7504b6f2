#include "storage/map_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "drivers/base/unique_fd.h"
#include "storage/schema.h"

namespace omninav::storage {

namespace {

constexpr char kSqliteMagic[16] = "SQLite format 3";  // 15 chars + NUL = the 16-byte magic

uint32_t Be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

Status Unchanged(const std::string& path, int code, const std::string& what) {
  return Status(code, path + ": " + what + " (the file was not modified)");
}

bool Exists(const std::string& path) {
  struct stat st;
  return ::lstat(path.c_str(), &st) == 0;
}

std::string DirOf(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

Status FsyncPath(const std::string& path, int flags) {
  UniqueFd fd(::open(path.c_str(), flags | O_CLOEXEC));
  if (!fd) return Status::FromErrno(errno, "open " + path + " for fsync");
  if (::fsync(fd.get()) != 0) return Status::FromErrno(errno, "fsync " + path);
  return Status::Ok();
}

// Makes `tmp` durable, then gives it the name `dest` without ever replacing an existing `dest`.
Status LinkIntoPlace(const std::string& tmp, const std::string& dest) {
  if (Status s = FsyncPath(tmp, O_RDONLY); !s.ok()) return s;
  if (::link(tmp.c_str(), dest.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return Status::FromErrno(err, "link " + tmp + " -> " + dest);
  }
  ::unlink(tmp.c_str());
  return FsyncPath(DirOf(dest), O_RDONLY | O_DIRECTORY);
}

void RemoveTemp(const std::string& tmp) {
  ::unlink(tmp.c_str());
  ::unlink((tmp + "-wal").c_str());
  ::unlink((tmp + "-shm").c_str());
  ::unlink((tmp + "-journal").c_str());
}

std::string RandomHex(size_t bytes) {
  std::string out;
  UniqueFd fd(::open("/dev/urandom", O_RDONLY | O_CLOEXEC));
  std::vector<uint8_t> buf(bytes);
  if (!fd || ::read(fd.get(), buf.data(), bytes) != static_cast<ssize_t>(bytes)) {
    // Fall back to the clock: a map id only has to be unlikely to collide between robots.
    const auto t = std::chrono::system_clock::now().time_since_epoch().count();
    for (size_t i = 0; i < bytes; ++i) buf[i] = static_cast<uint8_t>(t >> ((i % 8) * 8)) ^ i;
  }
  static const char* kHex = "0123456789abcdef";
  for (uint8_t b : buf) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

std::string TempName(const std::string& dest, const char* tag) {
  return dest + "." + tag + "-" + std::to_string(::getpid());
}

}  // namespace

Result<MapFileInfo> InspectMapFile(const std::string& path, IntegrityCheck check) {
  MapFileInfo info;
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd) return Status::FromErrno(errno, path + ": cannot open map file");
  struct stat st;
  if (::fstat(fd.get(), &st) != 0) return Status::FromErrno(errno, path + ": fstat");
  if (!S_ISREG(st.st_mode)) return Unchanged(path, EINVAL, "not a regular file");
  info.size_bytes = st.st_size;
  info.has_wal = Exists(path + "-wal");
  if (st.st_size == 0)
    return Unchanged(path, EILSEQ, "empty file, not an omninav map (refusing to write over it)");

  uint8_t h[100];
  const ssize_t n = ::pread(fd.get(), h, sizeof h, 0);
  if (n < 0) return Status::FromErrno(errno, path + ": read header");
  if (n < 16 || std::memcmp(h, kSqliteMagic, 16) != 0)
    return Unchanged(path, EILSEQ, "not an SQLite database (no 'SQLite format 3' header)");
  if (n < static_cast<ssize_t>(sizeof h))
    return Unchanged(
        path, EILSEQ,
        "truncated: " + std::to_string(st.st_size) + " bytes, shorter than the header");
  const uint32_t raw_page = (uint32_t{h[16]} << 8) | h[17];
  info.page_size = raw_page == 1 ? 65536 : static_cast<int>(raw_page);
  if (info.page_size < 512 || (info.page_size & (info.page_size - 1)) != 0)
    return Unchanged(path, EILSEQ, "corrupt header: page size " + std::to_string(raw_page));
  if (st.st_size % info.page_size != 0)
    return Unchanged(path, EILSEQ,
                     "truncated or damaged: " + std::to_string(st.st_size) +
                         " bytes is not a whole number of " + std::to_string(info.page_size) +
                         "-byte pages");
  // The in-header page count is trustworthy only when it was written with the current change
  // counter (SQLite file format, "in-header database size").
  const uint32_t change_counter = Be32(h + 24), valid_for = Be32(h + 92);
  info.page_count = Be32(h + 28);
  // A crash in the middle of a checkpoint leaves the new header written but the file not yet
  // grown; the pages are still in the WAL and SQLite completes them on recovery. So the check
  // holds only when there is no WAL to replay (found by the kill -9 crash test).
  struct stat wal_st {};
  const bool wal_pending = ::stat((path + "-wal").c_str(), &wal_st) == 0 && wal_st.st_size > 0;
  if (!wal_pending && info.page_count > 0 && change_counter == valid_for &&
      st.st_size < info.page_count * info.page_size)
    return Unchanged(path, EILSEQ,
                     "truncated: " + std::to_string(st.st_size) + " bytes but the header says " +
                         std::to_string(info.page_count) + " pages of " +
                         std::to_string(info.page_size) + " bytes");
  fd.reset();

  // Read-only: SQLite can then neither roll back a hot journal nor checkpoint into the file.
  auto db = SqliteDb::Open(path, SQLITE_OPEN_READONLY);
  if (!db) return Unchanged(path, db.status().code(), db.status().message());
  auto app_id = db->QueryInt("PRAGMA application_id");
  auto version = db->QueryInt("PRAGMA user_version");
  if (!app_id) return Unchanged(path, app_id.status().code(), app_id.status().message());
  if (!version) return Unchanged(path, version.status().code(), version.status().message());
  info.schema_version = static_cast<int>(*version);

  if (*app_id != kApplicationId) {
    std::string tables;
    if (auto st2 = db->Prepare("SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name "
                               "LIMIT 8")) {
      for (;;) {
        auto row = st2->Step();
        if (!row || !*row) break;
        tables += (tables.empty() ? "" : ", ") + st2->ColumnText(0);
      }
    }
    char id[16];
    std::snprintf(id, sizeof id, "0x%08x", static_cast<uint32_t>(*app_id));
    return Unchanged(path, EILSEQ,
                     std::string("not an omninav map: an SQLite database with application_id ") +
                         id + " and " + (tables.empty() ? "no tables" : "tables " + tables));
  }
  if (info.schema_version > kSchemaVersion)
    return Unchanged(path, ENOTSUP,
                     "map schema version " + std::to_string(info.schema_version) +
                         " is newer than this omninav supports (" + std::to_string(kSchemaVersion) +
                         "); upgrade omninav to open it");
  if (info.schema_version < 1)
    return Unchanged(path, EILSEQ,
                     "omninav map with schema version " + std::to_string(info.schema_version) +
                         ": its creation never completed");

  std::string problems;
  auto ic = db->Prepare(check == IntegrityCheck::kFull ? "PRAGMA integrity_check(20)"
                                                       : "PRAGMA quick_check(20)");
  if (!ic) return Unchanged(path, ic.status().code(), "integrity check: " + ic.status().message());
  while (check != IntegrityCheck::kDeferred) {
    auto row = ic->Step();
    if (!row)
      return Unchanged(path, row.status().code(), "integrity check: " + row.status().message());
    if (!*row) break;
    const std::string line = ic->ColumnText(0);
    if (line == "ok") continue;
    problems += (problems.empty() ? "" : "; ") + line;
  }
  if (!problems.empty())
    return Unchanged(path, EILSEQ, "damaged (integrity check): " + problems.substr(0, 400));
  if (info.schema_version == kSchemaVersion) {
    if (Status s = CheckSchemaShape(*db); !s.ok())
      return Unchanged(
          path, s.code(),
          "schema does not match version " + std::to_string(kSchemaVersion) + ": " + s.message());
    // quick_check does not evaluate CHECK constraints, so the blob-size rules are checked here
    // (length() reads only record headers, not the blobs themselves).
    auto bad = db->Prepare(
        "SELECT id, feature_count, keypoint_stride_bytes, length(keypoints), descriptor_rows, "
        "descriptor_cols, length(descriptors), histogram_bins, length(histogram), "
        "descriptor_value_bytes FROM nodes "
        "WHERE keypoint_stride_bytes <> 32 OR descriptor_cols <> 128 OR "
        "length(keypoints) <> feature_count * keypoint_stride_bytes OR "
        "descriptor_rows <> feature_count OR descriptor_value_bytes NOT IN (1, 4) OR "
        "length(descriptors) <> descriptor_rows * descriptor_cols * descriptor_value_bytes OR "
        "length(histogram) <> histogram_bins * 4 LIMIT 1");
    if (!bad) return Unchanged(path, bad.status().code(), bad.status().message());
    auto row = bad->Step();
    if (!row) return Unchanged(path, row.status().code(), row.status().message());
    if (*row) {
      auto c = [&](int i) { return std::to_string(bad->ColumnInt(i)); };
      return Unchanged(path, EILSEQ,
                       "node " + c(0) +
                           ": blob sizes disagree with the sizes stored beside them (" + c(1) +
                           " features, keypoints " + c(3) + " bytes at stride " + c(2) +
                           ", descriptors " + c(6) + " bytes for " + c(4) + " x " + c(5) + " x " +
                           c(9) + " bytes, histogram " + c(8) + " bytes for " + c(7) + " bins)");
    }
    auto bad_words =
        db->QueryInt("SELECT count(*) FROM node_words WHERE length(words) <> word_count * 4");
    if (!bad_words) return Unchanged(path, bad_words.status().code(), bad_words.status().message());
    if (*bad_words > 0)
      return Unchanged(path, EILSEQ,
                       std::to_string(*bad_words) + " node_words rows have the wrong blob size");
    auto count = db->QueryInt("SELECT count(*) FROM nodes");
    if (!count) return Unchanged(path, count.status().code(), count.status().message());
    info.node_count = *count;
  }
  return info;
}

Status CreateMapFile(const std::string& path) {
  if (Exists(path))
    return Status(EEXIST, path + ": exists; a new map is never created over an existing file");
  if (Exists(path + "-wal"))
    return Status(EEXIST, path +
                              "-wal: a stale write-ahead log is lying next to where the new map "
                              "would go; move it away first");
  const std::string tmp = TempName(path, "creating");
  RemoveTemp(tmp);  // a leftover of this very pid's earlier, interrupted attempt
  {
    auto db = SqliteDb::Open(tmp, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    if (!db) return db.take_status();
    auto fail = [&](Status s) {
      db->Close();
      RemoveTemp(tmp);
      return Status(s.code(), path + ": creating map: " + s.message());
    };
    if (Status s = db->Exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = FULL"); !s.ok())
      return fail(s);
    if (Status s = Migrate(*db, 0, kSchemaVersion); !s.ok()) return fail(s);
    const int64_t now_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
    auto ins = db->Prepare("INSERT INTO meta(key, value) VALUES (?1, ?2)");
    if (!ins) return fail(ins.take_status());
    const std::pair<std::string, std::string> meta[] = {
        {"map_uuid", RandomHex(16)},
        {"created_unix_ms", std::to_string(now_ms)},
        {"created_by", "omninav schema " + std::to_string(kSchemaVersion)},
    };
    for (const auto& [k, v] : meta) {
      if (Status s = ins->BindText(1, k); !s.ok()) return fail(s);
      if (Status s = ins->BindText(2, v); !s.ok()) return fail(s);
      if (Status s = ins->Run(); !s.ok()) return fail(s);
    }
    ins = SqliteStatement();
    db->Close();  // last connection: checkpoints the WAL into the file and removes it
  }
  if (Exists(tmp + "-wal")) {
    RemoveTemp(tmp);
    return Status(EIO, path + ": creating map: the WAL was not checkpointed on close");
  }
  if (Status s = LinkIntoPlace(tmp, path); !s.ok()) {
    RemoveTemp(tmp);
    return s;
  }
  return Status::Ok();
}

Status BackupToNewFile(SqliteDb& src, const std::string& dest_path) {
  if (Exists(dest_path)) return Status(EEXIST, dest_path + ": exists; not overwriting it");
  const std::string tmp = TempName(dest_path, "partial");
  RemoveTemp(tmp);
  {
    auto dest = SqliteDb::Open(tmp, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    if (!dest) return dest.take_status();
    sqlite3_backup* b = sqlite3_backup_init(dest->get(), "main", src.get(), "main");
    if (!b) {
      Status s = dest->Error(sqlite3_errcode(dest->get()), dest_path + ": backup");
      dest->Close();
      RemoveTemp(tmp);
      return s;
    }
    const int step_rc = sqlite3_backup_step(b, -1);
    const int finish_rc = sqlite3_backup_finish(b);
    if (step_rc != SQLITE_DONE || finish_rc != SQLITE_OK) {
      Status s = dest->Error(step_rc != SQLITE_DONE ? step_rc : finish_rc, dest_path + ": backup");
      dest->Close();
      RemoveTemp(tmp);
      return s;
    }
    // The copy is a map like any other: WAL, so the robot that receives it writes it safely.
    if (Status s = dest->Exec("PRAGMA journal_mode = WAL"); !s.ok()) {
      dest->Close();
      RemoveTemp(tmp);
      return s;
    }
    dest->Close();
  }
  if (Status s = LinkIntoPlace(tmp, dest_path); !s.ok()) {
    RemoveTemp(tmp);
    return s;
  }
  return Status::Ok();
}

Status ImportMapFile(const std::string& src_path, const std::string& dest_path) {
  auto info = InspectMapFile(src_path, IntegrityCheck::kFull);
  if (!info) return info.take_status();
  auto src = SqliteDb::Open(src_path, SQLITE_OPEN_READONLY);
  if (!src) return src.take_status();
  if (Status s = BackupToNewFile(*src, dest_path); !s.ok()) return s;
  auto copy = InspectMapFile(dest_path, IntegrityCheck::kFull);
  if (!copy)
    return Status(copy.status().code(),
                  "imported copy failed its check: " + copy.status().message());
  return Status::Ok();
}

}  // namespace omninav::storage
