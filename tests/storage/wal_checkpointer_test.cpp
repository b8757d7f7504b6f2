// The background WAL checkpointer: checkpoints happen off the commit path, the WAL stops growing,
// and closing still leaves one self-contained file.
#include "storage/wal_checkpointer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "storage/map_store.h"
#include "tests/storage/test_util.h"

namespace omninav::storage {
namespace {

using testing::MakeNode;
using testing::TempDir;

bool WaitForCheckpoints(const MapStore& store, uint64_t n) {
  for (int i = 0; i < 2000; ++i) {
    if (store.checkpointer()->checkpoints() >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(WalCheckpointer, CheckpointsInTheBackgroundAndKeepsTheWalBounded) {
  TempDir dir;
  const std::string path = dir.file("map.db");
  // ~32 KB of blobs per node; each commit puts ~60 KB of pages into the WAL (the b-tree pages on
  // the way down are written again): 600 nodes would make a ~36 MB WAL if nothing reset it.
  constexpr int kNodes = 600;
  {
    auto store = MapStore::Open(path, {.create_if_missing = true});
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    ASSERT_NE(store->checkpointer(), nullptr);
    for (int i = 0; i < 100; ++i)
      ASSERT_TRUE(store->AddNode(MakeNode(static_cast<uint32_t>(i), 200)).ok());
    ASSERT_TRUE(WaitForCheckpoints(*store, 1)) << "no background checkpoint ran";
    // The checkpointed pages reached the database file while the map is open. The first
    // checkpoint copies the frames committed when it starts: at least the 1000-page threshold,
    // ~60 nodes' blobs (about 2 MB of distinct pages, depending on how many more commits landed
    // before the thread ran: 2.0 MB in a CI run under load). 1 MB is a fraction of that and
    // hundreds of times the empty schema's few pages, so a checkpoint that copied nothing fails.
    EXPECT_GT(std::filesystem::file_size(path), 1u << 20);
    for (int i = 100; i < kNodes; ++i)
      ASSERT_TRUE(store->AddNode(MakeNode(static_cast<uint32_t>(i), 200)).ok());
    EXPECT_TRUE(store->checkpointer()->last_error().ok());
    // Back-to-back commits outrun the thread; the backpressure keeps the WAL near 4 x 1000 pages.
    const auto wal = std::filesystem::file_size(path + "-wal");
    EXPECT_LT(wal, 20u << 20) << wal;
    EXPECT_EQ(*store->CountNodes(), kNodes);
  }
  // The writer closed last: everything is in the file and the WAL is gone.
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  auto info = InspectMapFile(path, IntegrityCheck::kFull);
  ASSERT_TRUE(info.ok()) << info.status().ToString();
  EXPECT_EQ(info->node_count, kNodes);
}

TEST(WalCheckpointer, OffForReadOnlyOpensAndWhenAskedSo) {
  TempDir dir;
  const std::string path = dir.file("map.db");
  {
    auto store = MapStore::Open(path, {.create_if_missing = true, .background_checkpoints = false});
    ASSERT_TRUE(store.ok());
    EXPECT_EQ(store->checkpointer(), nullptr);
    ASSERT_TRUE(store->AddNode(MakeNode(1, 50)).ok());
  }
  auto ro = MapStore::Open(path, {.read_only = true});
  ASSERT_TRUE(ro.ok());
  EXPECT_EQ(ro->checkpointer(), nullptr);
  EXPECT_EQ(*ro->CountNodes(), 1);
}

TEST(WalCheckpointer, AMovedStoreKeepsItsCheckpointer) {
  TempDir dir;
  auto store = MapStore::Open(dir.file("a.db"), {.create_if_missing = true});
  auto other = MapStore::Open(dir.file("b.db"), {.create_if_missing = true});
  ASSERT_TRUE(store.ok() && other.ok());
  MapStore moved = std::move(*store);
  moved = std::move(*other);  // a.db's connection and checkpointer are closed here
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.db-wal")));
  ASSERT_NE(moved.checkpointer(), nullptr);
  for (int i = 0; i < 150; ++i)
    ASSERT_TRUE(moved.AddNode(MakeNode(static_cast<uint32_t>(i), 200)).ok());
  EXPECT_TRUE(WaitForCheckpoints(moved, 1));
}

}  // namespace
}  // namespace omninav::storage
