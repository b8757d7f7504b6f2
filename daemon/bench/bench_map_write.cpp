// `omninav-bench mapwrite --from MAP [--nodes N] [--db PATH] [--sqlite-checkpoints] [--json FILE]`
//
// What adding a place costs the robot: AddNode of real nodes (features, thumbnail, capture
// conditions, read back from an existing map such as the localize benchmark's cache) into a new
// map file, each with its two edges to the previous node as TopoMap::AddPlace writes them, one
// transaction each, committed with synchronous=FULL (the commit has reached the disk when the
// call returns). Nothing else runs in between, so the figure is the store's, not the renderer's.
// The new map is removed afterwards unless --db was given.
//
// WAL checkpoints run on the store's background thread (storage/wal_checkpointer.h); with
// --sqlite-checkpoints SQLite's automatic checkpoint runs inside the commit instead (before/after).
// Then the disk itself: as many bare write(2) + fsync(2) of the mean node size to a file in the
// same directory, the floor under any commit's latency.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <fcntl.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "storage/blob_codec.h"
#include "storage/map_store.h"

namespace omninav::bench {
namespace {

using Clock = std::chrono::steady_clock;

int Fail(const std::string& msg) {
  std::fprintf(stderr, "mapwrite: %s\n", msg.c_str());
  return 1;
}

double Pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// Appends `n` copies of the source's nodes to a new map at `path`, timing each AddNode.
Status AddNodes(storage::MapStore& src, const std::vector<storage::NodeSummary>& ids,
                const std::string& path, long n, bool background_checkpoints,
                std::vector<double>& ms, double& bytes) {
  auto dst = storage::MapStore::Open(
      path, {.create_if_missing = true, .background_checkpoints = background_checkpoints});
  if (!dst) return dst.take_status();
  int64_t prev = 0;
  for (long i = 0; i < n; ++i) {
    auto node = src.GetNode(ids[static_cast<size_t>(i) % ids.size()].id);
    if (!node) return node.take_status();
    node->name = "";
    // What the store writes: descriptors as uint8 where exact (schema v3), keypoints, thumbnail.
    bytes += static_cast<double>(
        storage::EncodeDescriptors(node->features.descriptors).bytes.size() +
        node->features.size() * storage::kKeypointStrideBytes + node->panorama_png.size());
    std::vector<storage::EdgeRecord> edges;
    if (prev) {
      edges.push_back({0, prev, storage::kNewNodeId, 0.3, 0, 0, 0.3, false});
      edges.push_back({0, storage::kNewNodeId, prev, -0.3, 0, 0, 0.3, false});
    }
    const auto t0 = Clock::now();
    auto id = dst->AddNode(*node, edges);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!id) return id.take_status();
    prev = *id;
  }
  return Status::Ok();
}

// `n` appends of `bytes` to a new file at `path`, each followed by fsync; the file is removed.
Status BareFsyncs(const std::string& path, size_t bytes, long n, std::vector<double>& ms) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return Status::FromErrno(errno, "open " + path);
  const std::vector<char> buf(bytes, 'x');
  Status s;
  for (long i = 0; i < n && s.ok(); ++i) {
    const auto t0 = Clock::now();
    if (::write(fd, buf.data(), buf.size()) != static_cast<ssize_t>(buf.size()) || ::fsync(fd) != 0)
      s = Status::FromErrno(errno, "write/fsync " + path);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  ::close(fd);
  ::unlink(path.c_str());
  return s;
}

int RunMapWrite(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"from", "nodes", "db", "json"}, {"sqlite-checkpoints"});
  if (!args) return Fail(args.status().message());
  if (!args->has("from")) {
    std::fprintf(stderr,
                 "usage: omninav-bench mapwrite --from MAP [--nodes N] [--db PATH] "
                 "[--sqlite-checkpoints] [--json FILE]\n");
    return 2;
  }
  auto nodes_n = args->integer("nodes", 1000);
  if (!nodes_n || *nodes_n < 1) return Fail("--nodes >= 1");
  auto src = storage::MapStore::Open(
      args->str("from"), {.read_only = true, .check = storage::IntegrityCheck::kDeferred});
  if (!src) return Fail(src.status().message());
  auto ids = src->ListNodes();
  if (!ids) return Fail(ids.status().message());
  if (ids->empty()) return Fail(args->str("from") + ": no nodes");
  const bool keep = args->has("db");
  const std::filesystem::path dir =
      std::filesystem::absolute(args->str("from")).parent_path();  // same disk as real maps
  const std::string path =
      keep ? args->str("db")
           : (dir / ("mapwrite-bench-" + std::to_string(::getpid()) + ".db")).string();
  std::vector<double> ms;
  double bytes = 0;
  const bool background = !args->has("sqlite-checkpoints");
  if (Status s = AddNodes(*src, *ids, path, *nodes_n, background, ms, bytes); !s.ok())
    return Fail(s.message());
  const double p50 = Pct(ms, 0.5), p99 = Pct(ms, 0.99), max_ms = Pct(ms, 1.0);
  const double mean_bytes = bytes / static_cast<double>(*nodes_n);
  std::printf(
      "mapwrite: %ld AddNode calls (%.0f KB of blobs each on average, two edges, one "
      "transaction, synchronous=FULL, %s checkpoints) into %s: p50 %.2f ms, p99 %.2f ms, max "
      "%.2f ms\n",
      *nodes_n, mean_bytes / 1024, background ? "background" : "SQLite's automatic", path.c_str(),
      p50, p99, max_ms);
  std::vector<double> disk_ms;
  if (Status s =
          BareFsyncs(path + ".fsync-probe", static_cast<size_t>(mean_bytes), *nodes_n, disk_ms);
      !s.ok())
    return Fail(s.message());
  std::printf(
      "mapwrite: the disk: %ld x write %.0f KB + fsync: p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
      *nodes_n, mean_bytes / 1024, Pct(disk_ms, 0.5), Pct(disk_ms, 0.99), Pct(disk_ms, 1.0));
  if (!keep) {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  }
  if (args->has("json")) {
    nlohmann::json j = {{"nodes", *nodes_n},
                        {"add_node_ms_p50", p50},
                        {"add_node_ms_p99", p99},
                        {"add_node_ms_max", max_ms},
                        {"background_checkpoints", background},
                        {"disk_fsync_ms_p50", Pct(disk_ms, 0.5)},
                        {"disk_fsync_ms_p99", Pct(disk_ms, 0.99)},
                        {"disk_fsync_ms_max", Pct(disk_ms, 1.0)},
                        {"blob_kb_mean", bytes / static_cast<double>(*nodes_n) / 1024}};
    std::ofstream out(args->str("json"));
    out << j.dump(2) << "\n";
    if (!out) return Fail("cannot write " + args->str("json"));
  }
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(mapwrite,
                      "AddNode incl. commit into a new map, nodes copied from --from MAP, and "
                      "the disk's bare fsync (--nodes N --sqlite-checkpoints --json FILE)",
                      RunMapWrite);
}  // namespace omninav::bench
