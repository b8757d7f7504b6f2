// Bad map files: each is reported with a clear message and left byte-for-byte as it was.
#include "storage/map_file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "storage/map_store.h"
#include "storage/schema.h"
#include "tests/storage/test_util.h"

namespace omninav::storage {
namespace {

using testing::FileHash;
using testing::MakeNode;
using testing::ReadAll;
using testing::TempDir;
using testing::WriteAll;

// A healthy map with a few nodes, closed (WAL checkpointed into the file).
void MakeMap(const std::string& path, int nodes = 8) {
  auto store = MapStore::Open(path, {.create_if_missing = true});
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  for (int i = 0; i < nodes; ++i)
    ASSERT_TRUE(store->AddNode(MakeNode(static_cast<uint32_t>(i), 60)).ok());
}

// A hand edit with the sqlite3 shell that bypasses the CHECK constraints.
void HandEditPastChecks(const std::string& path, const std::string& sql) {
  auto db = SqliteDb::Open(path, SQLITE_OPEN_READWRITE);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(db->Exec("PRAGMA ignore_check_constraints = ON;" + sql).ok()) << sql;
}

// Opens `path` every way a user could (inspect, read-only, read-write, read-write with create)
// and checks each fails with a message containing `needle` while the bytes stay the same.
void ExpectRefusedUnchanged(const std::string& path, const std::string& needle) {
  const uint64_t before = FileHash(path);
  auto info = InspectMapFile(path);
  ASSERT_FALSE(info.ok());
  EXPECT_NE(info.status().message().find(needle), std::string::npos) << info.status().message();
  EXPECT_NE(info.status().message().find("not modified"), std::string::npos)
      << info.status().message();
  EXPECT_FALSE(MapStore::Open(path, {.read_only = true}).ok());
  EXPECT_FALSE(MapStore::Open(path).ok());
  auto rw = MapStore::Open(path, {.create_if_missing = true});
  ASSERT_FALSE(rw.ok());
  EXPECT_NE(rw.status().message().find(needle), std::string::npos) << rw.status().message();
  EXPECT_EQ(FileHash(path), before) << path << " was modified";
  EXPECT_FALSE(std::filesystem::exists(path + "-journal"));
}

TEST(MapFile, HealthyMapInspects) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  auto info = InspectMapFile(dir.file("m.db"), IntegrityCheck::kFull);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->schema_version, kSchemaVersion);
  EXPECT_EQ(info->node_count, 8);
  EXPECT_EQ(info->page_size, 4096);
  EXPECT_FALSE(info->has_wal);
}

TEST(MapFile, EmptyFile) {
  TempDir dir;
  WriteAll(dir.file("e.db"), {});
  ExpectRefusedUnchanged(dir.file("e.db"), "empty file");
}

TEST(MapFile, NotSqlite) {
  TempDir dir;
  std::vector<uint8_t> text(5000, 'x');
  WriteAll(dir.file("t.db"), text);
  ExpectRefusedUnchanged(dir.file("t.db"), "not an SQLite database");
}

TEST(MapFile, TruncatedMidPage) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  auto bytes = ReadAll(dir.file("m.db"));
  bytes.resize(bytes.size() / 2 + 123);
  WriteAll(dir.file("m.db"), bytes);
  ExpectRefusedUnchanged(dir.file("m.db"), "truncated");
}

TEST(MapFile, TruncatedAtPageBoundary) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  auto bytes = ReadAll(dir.file("m.db"));
  bytes.resize((bytes.size() / 4096 / 2) * 4096);
  WriteAll(dir.file("m.db"), bytes);
  ExpectRefusedUnchanged(dir.file("m.db"), "header says");
}

TEST(MapFile, TruncatedInsideHeader) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  auto bytes = ReadAll(dir.file("m.db"));
  bytes.resize(60);
  WriteAll(dir.file("m.db"), bytes);
  ExpectRefusedUnchanged(dir.file("m.db"), "truncated");
}

TEST(MapFile, CorruptPages) {
  TempDir dir;
  MakeMap(dir.file("m.db"), 30);
  auto bytes = ReadAll(dir.file("m.db"));
  ASSERT_GT(bytes.size(), 40u * 4096);
  // Scribble over the b-tree pages after the schema page (table roots, interior pages).
  for (size_t p = 1; p < 6; ++p)
    for (size_t i = 0; i < 200; ++i) bytes[p * 4096 + i * 7] = static_cast<uint8_t>(0xA5 ^ i);
  WriteAll(dir.file("m.db"), bytes);
  ExpectRefusedUnchanged(dir.file("m.db"), "");
  auto info = InspectMapFile(dir.file("m.db"));
  const std::string& msg = info.status().message();
  EXPECT_TRUE(msg.find("damaged") != std::string::npos ||
              msg.find("malformed") != std::string::npos)
      << msg;
}

TEST(MapFile, DeferredCheckOpensReadOnlyAtOnceAndTheLaterWalkFindsDamage) {
  TempDir dir;
  MakeMap(dir.file("m.db"), 30);
  // Healthy: a deferred read-only open sees the same map; read-write with a deferred check is
  // refused (writes wait for the page walk).
  {
    auto ro =
        MapStore::Open(dir.file("m.db"), {.read_only = true, .check = IntegrityCheck::kDeferred});
    ASSERT_TRUE(ro.ok()) << ro.status().ToString();
    EXPECT_EQ(*ro->CountNodes(), 30);
    auto rw = MapStore::Open(dir.file("m.db"), {.check = IntegrityCheck::kDeferred});
    ASSERT_FALSE(rw.ok());
    EXPECT_EQ(rw.status().code(), EINVAL);
  }
  // Damage inside a descriptor blob (an overflow page the header checks never read): the deferred
  // open still works, the walk it defers reports the damage, and nothing is written.
  auto bytes = ReadAll(dir.file("m.db"));
  const size_t last_page = bytes.size() / 4096 - 1;
  for (size_t i = 0; i < 4; ++i) bytes[last_page * 4096 + i] = 0xFF;  // next-overflow pointer
  WriteAll(dir.file("m.db"), bytes);
  const uint64_t before = FileHash(dir.file("m.db"));
  auto ro =
      MapStore::Open(dir.file("m.db"), {.read_only = true, .check = IntegrityCheck::kDeferred});
  ASSERT_TRUE(ro.ok()) << ro.status().ToString();
  auto walk = InspectMapFile(dir.file("m.db"), IntegrityCheck::kQuick);
  ASSERT_FALSE(walk.ok());
  EXPECT_NE(walk.status().message().find("not modified"), std::string::npos)
      << walk.status().message();
  EXPECT_EQ(FileHash(dir.file("m.db")), before);
}

TEST(MapFile, CorruptHeaderPageSize) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  auto bytes = ReadAll(dir.file("m.db"));
  bytes[16] = 0x03;  // page size 0x0300 = 768, not a power of two
  bytes[17] = 0x00;
  WriteAll(dir.file("m.db"), bytes);
  ExpectRefusedUnchanged(dir.file("m.db"), "page size");
}

TEST(MapFile, ForeignSqliteDatabase) {
  TempDir dir;
  {
    auto db = SqliteDb::Open(dir.file("f.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    ASSERT_TRUE(db.ok());
    ASSERT_TRUE(db->Exec("CREATE TABLE users(id INTEGER PRIMARY KEY, email TEXT);"
                         "INSERT INTO users(email) VALUES ('a@b.c');"
                         "PRAGMA user_version = 2")
                    .ok());
  }
  ExpectRefusedUnchanged(dir.file("f.db"), "not an omninav map");
  EXPECT_NE(InspectMapFile(dir.file("f.db")).status().message().find("tables users"),
            std::string::npos);
}

TEST(MapFile, EmptySqliteDatabaseIsNotAMap) {
  TempDir dir;
  {
    auto db = SqliteDb::Open(dir.file("f.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    ASSERT_TRUE(db->Exec("PRAGMA user_version = 1").ok());  // forces the header to be written
  }
  ExpectRefusedUnchanged(dir.file("f.db"), "no tables");
}

TEST(MapFile, NewerSchemaRefused) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  {
    auto db = SqliteDb::Open(dir.file("m.db"), SQLITE_OPEN_READWRITE);
    ASSERT_TRUE(db->Exec("PRAGMA user_version = 9").ok());
  }
  ExpectRefusedUnchanged(dir.file("m.db"), "schema version 9 is newer than this omninav supports");
  EXPECT_EQ(InspectMapFile(dir.file("m.db")).status().code(), ENOTSUP);
}

TEST(MapFile, VersionZeroWithOurIdRefused) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  {
    auto db = SqliteDb::Open(dir.file("m.db"), SQLITE_OPEN_READWRITE);
    ASSERT_TRUE(db->Exec("PRAGMA user_version = 0").ok());
  }
  ExpectRefusedUnchanged(dir.file("m.db"), "never completed");
}

TEST(MapFile, CurrentVersionWithWrongTablesRefused) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  {
    auto db = SqliteDb::Open(dir.file("m.db"), SQLITE_OPEN_READWRITE);
    ASSERT_TRUE(db->Exec("DROP TABLE node_words").ok());
  }
  ExpectRefusedUnchanged(dir.file("m.db"), "table 'node_words' is missing");
}

TEST(MapFile, WrongSizeBlobsSmuggledPastTheChecksAreFound) {
  TempDir dir;
  MakeMap(dir.file("m.db"), 3);
  // 60 features, descriptors cut short.
  HandEditPastChecks(dir.file("m.db"),
                     "UPDATE nodes SET descriptors = substr(descriptors, 1, 1000) WHERE id = 2");
  ExpectRefusedUnchanged(dir.file("m.db"), "node 2: blob sizes disagree");
  EXPECT_NE(InspectMapFile(dir.file("m.db"))
                .status()
                .message()
                .find("descriptors 1000 bytes for 60 x 128"),
            std::string::npos);
  EXPECT_FALSE(InspectMapFile(dir.file("m.db"), IntegrityCheck::kFull).ok());
}

TEST(MapFile, DescriptorValueWidthThatDisagreesWithTheBlobIsFound) {
  TempDir dir;
  MakeMap(dir.file("m.db"), 3);
  // Node 1's uint8 descriptors relabelled float32: read as floats they would be 4x too short.
  HandEditPastChecks(dir.file("m.db"), "UPDATE nodes SET descriptor_value_bytes = 4 WHERE id = 1");
  ExpectRefusedUnchanged(dir.file("m.db"), "node 1: blob sizes disagree");
  HandEditPastChecks(dir.file("m.db"),
                     "UPDATE nodes SET descriptor_value_bytes = 1 WHERE id = 1;"
                     "UPDATE nodes SET descriptor_value_bytes = 2, descriptors = zeroblob(15360) "
                     "WHERE id = 3");
  ExpectRefusedUnchanged(dir.file("m.db"), "node 3: blob sizes disagree");
  EXPECT_NE(InspectMapFile(dir.file("m.db"))
                .status()
                .message()
                .find("descriptors 15360 bytes for 60 x 128 x 2 bytes"),
            std::string::npos)
      << InspectMapFile(dir.file("m.db")).status().message();
}

TEST(MapFile, NotARegularFile) {
  TempDir dir;
  std::filesystem::create_directory(dir.file("d.db"));
  auto info = InspectMapFile(dir.file("d.db"));
  ASSERT_FALSE(info.ok());
  EXPECT_NE(info.status().message().find("not a regular file"), std::string::npos);
  EXPECT_FALSE(MapStore::Open(dir.file("d.db"), {.create_if_missing = true}).ok());
}

TEST(MapFile, CreateNeverReplacesAndRefusesStaleWal) {
  TempDir dir;
  MakeMap(dir.file("m.db"));
  EXPECT_EQ(CreateMapFile(dir.file("m.db")).code(), EEXIST);
  WriteAll(dir.file("n.db-wal"), {1, 2, 3});
  EXPECT_EQ(CreateMapFile(dir.file("n.db")).code(), EEXIST);
  EXPECT_FALSE(std::filesystem::exists(dir.file("n.db")));
  // No temporary files are left behind by a successful creation either.
  ASSERT_TRUE(CreateMapFile(dir.file("k.db")).ok());
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 3);  // m.db, n.db-wal, k.db
}

TEST(MapFile, ImportRefusesBadSourceAndKeepsIt) {
  TempDir dir;
  std::vector<uint8_t> text(8192, 'q');
  WriteAll(dir.file("bad.omap"), text);
  const uint64_t before = FileHash(dir.file("bad.omap"));
  EXPECT_FALSE(ImportMapFile(dir.file("bad.omap"), dir.file("dest.db")).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.file("dest.db")));
  EXPECT_EQ(FileHash(dir.file("bad.omap")), before);
}

}  // namespace
}  // namespace omninav::storage
