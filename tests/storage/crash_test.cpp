// kill -9 at random moments while nodes are being added: every node whose save was acknowledged
// is still there and the database is intact.
//
// A forked child opens the map and adds nodes in a loop; after each AddNode returns OK it writes
// the id to a pipe (one 8-byte write, atomic). The parent reads a random number of
// acknowledgements, then spins a random few hundred microseconds (so the kill lands anywhere in
// the next insert: binding, writing WAL frames, fsync, the commit, or the background WAL
// checkpoint, which odd rounds run every 8 pages) and sends SIGKILL. 50 rounds,
// each reopening the map the previous kill left behind (WAL recovery on open).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <set>

#include "drivers/base/unique_fd.h"
#include "storage/map_store.h"
#include "tests/storage/test_util.h"

namespace omninav::storage {
namespace {

using testing::MakeNode;
using testing::TempDir;

[[noreturn]] void ChildLoop(const std::string& path, int ack_fd, uint32_t seed) {
  // Every other round checkpoints after every few commits, so kills also land in the middle of
  // the background checkpointer copying the WAL into the file.
  auto store =
      MapStore::Open(path, {.create_if_missing = true, .checkpoint_pages = seed % 2 ? 8 : 1000});
  if (!store.ok()) {
    // Say why, so a failed round is diagnosable from the test log.
    std::fprintf(stderr, "crash test child: %s\n", store.status().ToString().c_str());
    const int64_t err = -1;
    (void)!::write(ack_fd, &err, sizeof err);
    ::_exit(3);
  }
  for (uint32_t i = 0;; ++i) {
    const storage::NodeRecord node = MakeNode(seed * 1000 + i, 40 + static_cast<int>(i % 80));
    auto id = store->AddNode(node);
    if (!id.ok()) ::_exit(4);
    const int64_t v = *id;
    if (::write(ack_fd, &v, sizeof v) != sizeof v) ::_exit(5);
  }
}

TEST(MapStoreCrash, KillNineFiftyTimesLosesNoAcknowledgedNode) {
  TempDir dir;
  const std::string path = dir.file("crash.db");
  std::mt19937 rng(20261213);
  std::set<int64_t> acknowledged;
  int kills_mid_write = 0;
  for (int round = 0; round < 50; ++round) {
    int fds[2];
    ASSERT_EQ(::pipe2(fds, O_CLOEXEC), 0);
    UniqueFd rd(fds[0]), wr(fds[1]);
    const uint32_t seed = static_cast<uint32_t>(round + 1);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      rd.reset();
      ChildLoop(path, wr.get(), seed);
    }
    wr.reset();
    const int want = std::uniform_int_distribution<int>(0, 12)(rng);
    for (int k = 0; k < want; ++k) {
      int64_t id = 0;
      ASSERT_EQ(::read(rd.get(), &id, sizeof id), static_cast<ssize_t>(sizeof id))
          << "round " << round;
      ASSERT_GT(id, 0) << "child could not open the map in round " << round;
      acknowledged.insert(id);
    }
    // Random point inside the next AddNode: busy-wait, not a sleep (nothing is synchronised by it).
    const auto spin = std::chrono::microseconds(std::uniform_int_distribution<int>(0, 4000)(rng));
    const auto until = std::chrono::steady_clock::now() + spin;
    while (std::chrono::steady_clock::now() < until) {
    }
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exited on its own with " << WEXITSTATUS(status);
    // Acks already in the pipe were acknowledged before the kill: they count too.
    int64_t id = 0;
    while (::read(rd.get(), &id, sizeof id) == static_cast<ssize_t>(sizeof id)) {
      acknowledged.insert(id);
      ++kills_mid_write;
    }
  }
  auto store = MapStore::Open(path, {.check = IntegrityCheck::kFull});
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  ASSERT_TRUE(store->CheckIntegrity().ok()) << store->CheckIntegrity().ToString();
  auto nodes = store->ListNodes();
  ASSERT_TRUE(nodes.ok());
  std::set<int64_t> present;
  for (const auto& n : *nodes) present.insert(n.id);
  for (int64_t id : acknowledged)
    EXPECT_TRUE(present.count(id)) << "acknowledged node " << id << " lost";
  // Every stored node is whole (blobs decode with their sizes).
  for (const auto& n : *nodes) ASSERT_TRUE(store->GetNode(n.id).ok()) << n.id;
  std::printf("crash test: %zu acknowledged, %zu present, %d acks drained after kill\n",
              acknowledged.size(), present.size(), kills_mid_write);
  EXPECT_GT(acknowledged.size(), 100u);
}

}  // namespace
}  // namespace omninav::storage
