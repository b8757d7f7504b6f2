// Map files on disk: checking one without touching it, creating one atomically, copying one.
//
// The rule is that a file which is not a healthy omninav map is reported and left exactly as it
// was. So a file is first inspected through its raw header (plain read(2)) and then through a
// read-only SQLite connection (which can neither roll back a hot journal nor checkpoint a WAL into
// the file); only a file that passes is opened read-write by MapStore. A new map is built under a
// temporary name in the same directory and linked into place with link(2), which fails instead
// of replacing anything that appeared at the path meanwhile.
//
// Thread-safety: free functions; any thread, but not concurrently on the same path.
#pragma once

#include <cstdint>
#include <string>

#include "drivers/base/status.h"
#include "storage/sqlite_db.h"

namespace omninav::storage {

struct MapFileInfo {
  int64_t size_bytes = 0;
  int page_size = 0;
  int64_t page_count = 0;   // from the header (the WAL may hold later pages)
  int schema_version = 0;   // PRAGMA user_version
  int64_t node_count = -1;  // -1 when the schema is too old/new to count
  bool has_wal = false;     // a -wal file exists next to it (e.g. after a crash)
};

enum class IntegrityCheck {
  kQuick,  // PRAGMA quick_check: b-tree structure, page accounting, CHECK/NOT NULL constraints
  kFull,   // PRAGMA integrity_check: also every index against its table (slower)
  // Everything except the page walk: header, size, application_id, schema version and shape, the
  // blob-size rules. For read-only opens that must be ready at once (a 10,000-node map is ~1 GB
  // and quick_check reads every page of it, seconds on a robot's flash); the caller runs the walk
  // later, e.g. InspectMapFile(path, kQuick) on another thread. A read-only connection cannot
  // make a damaged file worse, and SQLite reports any damaged page it does read (SQLITE_CORRUPT).
  // MapStore refuses it for read-write opens.
  kDeferred,
};

// Everything short of writing: the file exists and is a regular file, has an SQLite header, is not
// truncated, passes quick_check/integrity_check, carries omninav's application_id and a schema
// version this build can read (older is fine: MapStore migrates it). Error messages say what is
// wrong and that the file was not modified.
Result<MapFileInfo> InspectMapFile(const std::string& path,
                                   IntegrityCheck check = IntegrityCheck::kQuick);

// Creates a new, empty map at `path` (current schema, WAL, metadata `map_uuid`, `created_unix_ms`,
// `created_by`). EEXIST if anything exists at `path` — never replaces a file.
Status CreateMapFile(const std::string& path);

// Copies an open database into a new file `dest_path` with SQLite's online backup API (a
// consistent snapshot even while the source is being written), then fsyncs and links it into
// place. EEXIST if `dest_path` exists.
Status BackupToNewFile(SqliteDb& src, const std::string& dest_path);

// Imports a map file from another robot: inspects `src_path` (integrity, application_id,
// version), copies it to `dest_path` (which must not exist) and inspects the copy.
Status ImportMapFile(const std::string& src_path, const std::string& dest_path);

}  // namespace omninav::storage
