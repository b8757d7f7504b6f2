// The map file's schema: an ordered list of migrations, PRAGMA user_version = the number applied.
//
// A new file gets every migration in order; an older file is migrated forward on a read-write
// open (after a backup copy next to it); a newer file is refused. Migrations are append-only:
// once released, a migration's SQL never changes, so every map ever written can be brought
// forward by replaying the tail of this list.
//
// PRAGMA application_id marks the file as an omninav map, so another program's SQLite database
// is recognised as foreign instead of being "migrated".
//
// Thread-safety: constants and pure functions.
#pragma once

#include <cstdint>
#include <string_view>

#include "drivers/base/status.h"
#include "storage/sqlite_db.h"

namespace omninav::storage {

inline constexpr int32_t kApplicationId = 0x4F4E4156;  // "ONAV"
inline constexpr int kSchemaVersion = 3;

// Applies migrations (from_version, to_version] inside one transaction and sets user_version.
// Runs with foreign_keys off (restored after; checked with foreign_key_check before the commit),
// so call it outside a transaction. A failed migration leaves the file as it was.
Status Migrate(SqliteDb& db, int from_version, int to_version);

// Checks that the tables and columns this build reads exist (a file claiming the current version
// whose tables were altered by hand is reported, not half-read).
Status CheckSchemaShape(SqliteDb& db);

}  // namespace omninav::storage
