// omninav-map: inspect, draw, edit and move map files (thin main over storage/, nav/map and
// nav/localization).
//
//   omninav-map info MAP                      integrity, schema, counts, metadata
//   omninav-map export MAP [--dot F] [--png F] [--svg F]
//   omninav-map node MAP ID|NAME [--png F] [--json]
//   omninav-map copy MAP DEST                 consistent copy for another robot (backup API)
//   omninav-map import SRC DEST               check SRC, copy it to DEST, check the copy
//   omninav-map index MAP [--retrain]         build the localization index
//   omninav-map rename MAP ID NEW_NAME
//   omninav-map remove-node MAP ID
//   omninav-map block MAP FROM TO [--unblock]
//
// Exit codes: 0 ok, 1 failure (message on stderr), 2 usage.
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "nav/localization/map_index.h"
#include "nav/map/map_export.h"
#include "nav/map/topo_map.h"
#include "storage/map_file.h"
#include "storage/map_store.h"

namespace {

using omninav::Status;
namespace map = omninav::map;
namespace storage = omninav::storage;

int Usage() {
  std::fprintf(stderr,
               "usage: omninav-map info MAP\n"
               "       omninav-map export MAP [--dot FILE] [--png FILE] [--svg FILE]\n"
               "       omninav-map node MAP ID|NAME [--png FILE] [--json]\n"
               "       omninav-map copy MAP DEST\n"
               "       omninav-map import SRC DEST\n"
               "       omninav-map index MAP [--retrain]\n"
               "       omninav-map rename MAP ID NEW_NAME\n"
               "       omninav-map remove-node MAP ID\n"
               "       omninav-map block MAP FROM TO [--unblock]\n");
  return 2;
}

int Fail(const Status& s) {
  std::fprintf(stderr, "omninav-map: %s\n", s.message().c_str());
  return 1;
}

bool WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return static_cast<bool>(out);
}

// Option value after `flag` in args (or "").
std::string Opt(const std::vector<std::string>& a, const std::string& flag) {
  for (size_t i = 0; i + 1 < a.size(); ++i)
    if (a[i] == flag) return a[i + 1];
  return "";
}
bool Has(const std::vector<std::string>& a, const std::string& flag) {
  for (const auto& s : a)
    if (s == flag) return true;
  return false;
}

bool ParseId(const std::string& s, int64_t& out) {
  char* end = nullptr;
  out = std::strtoll(s.c_str(), &end, 10);
  return !s.empty() && end && *end == 0;
}

int Info(const std::string& path) {
  auto info = storage::InspectMapFile(path, storage::IntegrityCheck::kFull);
  if (!info) return Fail(info.status());
  auto store = storage::MapStore::Open(path, {.read_only = true});
  if (!store) return Fail(store.status());
  auto edges = store->ListEdges();
  auto meta = store->Metadata();
  if (!edges || !meta) return Fail(!edges ? edges.status() : meta.status());
  int blocked = 0;
  for (const auto& e : *edges) blocked += e.blocked ? 1 : 0;
  std::printf("%s: omninav map, schema %d, %lld bytes (%d-byte pages), integrity ok\n",
              path.c_str(), info->schema_version, static_cast<long long>(info->size_bytes),
              info->page_size);
  std::printf("  %lld nodes, %zu edges (%d blocked)\n", static_cast<long long>(info->node_count),
              edges->size(), blocked);
  auto vocab = store->GetIndexBlob(omninav::localization::kVocabularyName);
  auto missing = store->NodesMissingWords(omninav::localization::kVocabularyName);
  if (vocab && missing)
    std::printf("  localization index: %s, %zu nodes without words\n",
                vocab->has_value() ? "present" : "none", missing->size());
  for (const auto& [k, v] : *meta) std::printf("  %s = %s\n", k.c_str(), v.c_str());
  return 0;
}

int Export(const std::string& path, const std::vector<std::string>& a) {
  auto m = map::TopoMap::Open(path, {.read_only = true});
  if (!m) return Fail(m.status());
  const std::string dot = Opt(a, "--dot"), png = Opt(a, "--png"), svg = Opt(a, "--svg");
  if (dot.empty() && png.empty() && svg.empty()) return Usage();
  if (!dot.empty()) {
    if (!WriteText(dot, map::ExportDot(m->graph())))
      return Fail(Status(EIO, "cannot write " + dot));
    std::printf("wrote %s\n", dot.c_str());
  }
  if (!png.empty()) {
    if (!cv::imwrite(png, map::DrawFloorPlan(m->graph())))
      return Fail(Status(EIO, "cannot write " + png));
    std::printf("wrote %s\n", png.c_str());
  }
  if (!svg.empty()) {
    if (!WriteText(svg, map::ExportSvg(m->graph())))
      return Fail(Status(EIO, "cannot write " + svg));
    std::printf("wrote %s\n", svg.c_str());
  }
  return 0;
}

int Node(const std::string& path, const std::string& which, const std::vector<std::string>& a) {
  auto m = map::TopoMap::Open(path, {.read_only = true});
  if (!m) return Fail(m.status());
  int64_t id = 0;
  if (!ParseId(which, id)) {
    auto found = m->store().FindNodeByName(which);
    if (!found) return Fail(found.status());
    if (!found->has_value()) return Fail(Status(ENOENT, "no node named '" + which + "'"));
    id = **found;
  }
  auto rep = map::MakeNodeReport(m->store(), m->graph(), id);
  if (!rep) return Fail(rep.status());
  std::printf("%s\n", Has(a, "--json") ? rep->json.c_str() : rep->text.c_str());
  const std::string png = Opt(a, "--png");
  if (!png.empty()) {
    if (!cv::imwrite(png, rep->image)) return Fail(Status(EIO, "cannot write " + png));
    std::printf("wrote %s\n", png.c_str());
  }
  return 0;
}

int Run(const std::vector<std::string>& a) {
  if (a.size() < 2) return Usage();
  const std::string& cmd = a[0];
  const std::string& path = a[1];
  if (cmd == "info") return Info(path);
  if (cmd == "export") return Export(path, a);
  if (cmd == "node" && a.size() >= 3) return Node(path, a[2], a);
  if (cmd == "copy" && a.size() == 3) {
    auto store = storage::MapStore::Open(path, {.read_only = true});
    if (!store) return Fail(store.status());
    if (Status s = store->ExportTo(a[2]); !s.ok()) return Fail(s);
    std::printf("copied %s -> %s\n", path.c_str(), a[2].c_str());
    return 0;
  }
  if (cmd == "import" && a.size() == 3) {
    if (Status s = storage::ImportMapFile(path, a[2]); !s.ok()) return Fail(s);
    std::printf("imported %s -> %s (checked)\n", path.c_str(), a[2].c_str());
    return 0;
  }
  if (cmd == "index") {
    auto store = storage::MapStore::Open(path);
    if (!store) return Fail(store.status());
    omninav::localization::MapIndexOptions o;
    o.retrain = Has(a, "--retrain");
    auto rep = omninav::localization::BuildMapIndex(*store, o);
    if (!rep) return Fail(rep.status());
    std::printf(
        "index: %s vocabulary of %zu words%s, %zu nodes indexed\n",
        rep->trained ? "trained a" : "kept the", rep->words,
        rep->trained
            ? (" from " + std::to_string(rep->training_descriptors) + " descriptors").c_str()
            : "",
        rep->nodes_indexed);
    return 0;
  }
  int64_t x = 0, y = 0;
  if (cmd == "rename" && a.size() == 4 && ParseId(a[2], x)) {
    auto m = map::TopoMap::Open(path, {});
    if (!m) return Fail(m.status());
    if (Status s = m->RenameNode(x, a[3]); !s.ok()) return Fail(s);
    return 0;
  }
  if (cmd == "remove-node" && a.size() == 3 && ParseId(a[2], x)) {
    auto m = map::TopoMap::Open(path, {});
    if (!m) return Fail(m.status());
    if (Status s = m->RemoveNode(x); !s.ok()) return Fail(s);
    return 0;
  }
  if (cmd == "block" && a.size() >= 4 && ParseId(a[2], x) && ParseId(a[3], y)) {
    auto m = map::TopoMap::Open(path, {});
    if (!m) return Fail(m.status());
    if (Status s = m->SetEdgeBlocked(x, y, !Has(a, "--unblock")); !s.ok()) return Fail(s);
    return 0;
  }
  return Usage();
}

}  // namespace

int main(int argc, char** argv) {
  return Run(std::vector<std::string>(argv + 1, argv + argc));
}
