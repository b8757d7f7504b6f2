// `omninav-bench localize --world FILE[,FILE...] [--nodes N] [--queries Q] [--light NAME]
//  [--query-light NAME] [--db PATH] [--max-features F] [--contrast clahe|stretch]
//  [--min-node-features N] [--shortlist K] [--prefilter P] [--seed S] [--json FILE]
//  [--trace FILE] [--verbose]`
//
// Localization against a map of N nodes rendered in the simulated worlds.
//
// The map (built once and cached at --db, default build/bench-localize-<N>-<light>.db; rebuilt
// when its recorded parameters differ): node positions on a regular grid over every world's free
// floor (>= 0.3 m from walls and furniture), the spacing chosen so the worlds together hold N
// places; each node gets a random heading, the world's people at a random time, and is rendered
// by the simulator's omnidirectional renderer (default OmniCalibration) in lighting --light
// (people step aside from the robot's body: sim::SteppedAsideFrom),
// unwrapped and run through nav/vision's FeatureExtractor (SIFT, at most --max-features, on a
// half-resolution band: detection_scale 0.5; contrast normalisation --contrast, default the
// stretch: with the library's CLAHE, 500 queries at 10,000 nodes gave top-1 98.0 % and one wrong
// accept, against 99.2 % and none with the stretch, session 10). A place whose view has fewer than
// --min-node-features features (default the daemon's floor, services::kMinNodeFeatures: a robot
// refuses to store such a node) is skipped and the next grid place taken, as a robot would move on
// and add the node elsewhere. Stored with a 180 x 45 thumbnail as its panorama (the full panorama
// would add ~30 KB per node and nothing the benchmark reads). Every AddNode is timed (commit
// included, synchronous=FULL). Then the localization index is built (BuildMapIndex: vocabulary tree
// 10 x 4 trained on the map's own descriptors).
//
// Timed: (1) opening the map ready to localize: a read-only open with the integrity page walk
// deferred (IntegrityCheck::kDeferred: header, schema, blob sizes) plus loading the localizer
// (vocabulary and word ids); then, separately, the deferred quick_check walk that a daemon runs
// in the background; (2) Localize() per query, wall time and process CPU time (all threads, so an
// OpenCV worker thread would be counted; run it under `taskset -c 1` for one core). Queries are
// rendered at node positions (uniformly chosen nodes) with a new random heading (the robot arrives
// facing anywhere), the people at a different time, new sensor noise, lighting --query-light. top1:
// the best-ranked candidate is the node the query was rendered at; wrong_accepted: accepted, but
// another node. --trace writes one JSON line per query (truth, ranked candidates with positives,
// feature counts and distances) for analysis; --verbose prints the misses.
#include <time.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/services/node_storage.h"
#include "drivers/camera/omni_calibration.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "drivers/sim/world.h"
#include "nav/localization/map_index.h"
#include "nav/vision/feature_extractor.h"
#include "nav/vision/outlier_rejection.h"
#include "nav/vision/panorama.h"
#include "storage/keypoint_reader.h"
#include "storage/map_store.h"

namespace omninav::bench {
namespace {

using Clock = std::chrono::steady_clock;

double CpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
double Pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// The robot's body, as the roam's simulated robot (RobotOptions::robot_radius_m).
constexpr double kRobotRadiusM = 0.25;

struct Place {
  size_t world = 0;
  sim::Pose2D pose;
};

// Grid positions over every world's free floor, spacing chosen so that there are >= n, in a
// random order (which n of them are stored: spread evenly); a few spare places follow the first
// n, for places whose view is too poor to store.
std::vector<Place> PlanPlaces(const std::vector<sim::World>& worlds, size_t n, std::mt19937& rng) {
  auto grid = [&](double s) {
    std::vector<Place> out;
    for (size_t w = 0; w < worlds.size(); ++w) {
      const sim::Vec2 lo = worlds[w].min_corner(), hi = worlds[w].max_corner();
      for (double y = lo.y + s / 2; y < hi.y; y += s)
        for (double x = lo.x + s / 2; x < hi.x; x += s)
          if (worlds[w].Clearance({x, y}) >= 0.3) out.push_back({w, {x, y, 0}});
    }
    return out;
  };
  double lo = 0.05, hi = 5.0;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    (grid(mid).size() >= n + n / 20 ? lo : hi) = mid;
  }
  std::vector<Place> places = grid(lo);
  std::shuffle(places.begin(), places.end(), rng);
  std::uniform_real_distribution<double> heading(-M_PI, M_PI);
  for (Place& p : places) p.pose.heading_rad = heading(rng);
  // Build order: the first n by world and row (neighbours' node ids are close), then the spares.
  auto by_row = [](const Place& a, const Place& b) {
    return a.world != b.world
               ? a.world < b.world
               : (a.pose.y_m != b.pose.y_m ? a.pose.y_m < b.pose.y_m : a.pose.x_m < b.pose.x_m);
  };
  const auto first_n = places.begin() + static_cast<std::ptrdiff_t>(std::min(places.size(), n));
  std::sort(places.begin(), first_n, by_row);
  return places;
}

class ViewMaker {
 public:
  ViewMaker(const std::vector<sim::World>& worlds, int max_features,
            FeatureOptions::Contrast contrast)
      : worlds_(worlds) {
    for (const sim::World& w : worlds) {
      renderers_.emplace_back(w, calib_);
      people_.emplace_back(w);
    }
    auto unwrap = Unwrapper::Create(calib_);
    unwrapper_ = std::make_unique<Unwrapper>(std::move(*unwrap));
    FeatureOptions fo;
    fo.max_features = max_features;
    fo.detection_scale = 0.5;
    fo.contrast = contrast;
    extractor_ = std::make_unique<FeatureExtractor>(std::move(*FeatureExtractor::Create(fo)));
  }
  Status Make(const Place& p, const std::string& light, double people_time_s, uint64_t noise,
              FeatureSet& out, cv::Mat& panorama) {
    sim::SceneState scene;
    scene.light = light;
    // Nobody stands inside the robot (as in the roam): a walker crossing the node's place would
    // otherwise put the camera inside a person, a view of clothing no real robot takes.
    scene.people =
        sim::SteppedAsideFrom(people_[p.world].At(people_time_s), {p.pose.x_m, p.pose.y_m},
                              kRobotRadiusM, worlds_[p.world].people.radius_m);
    scene.noise_seed = noise;
    if (Status s = renderers_[p.world].Render(p.pose, scene, raw_); !s.ok()) return s;
    if (Status s = unwrapper_->Unwrap(raw_, panorama); !s.ok()) return s;
    auto fs = extractor_->Extract(panorama, unwrapper_->geometry());
    if (!fs) return fs.take_status();
    out = std::move(*fs);
    return Status::Ok();
  }

 private:
  const std::vector<sim::World>& worlds_;
  OmniCalibration calib_;
  std::vector<sim::OmniRenderer> renderers_;
  std::vector<sim::PeopleSim> people_;
  std::unique_ptr<Unwrapper> unwrapper_;
  std::unique_ptr<FeatureExtractor> extractor_;
  cv::Mat raw_;
};

// --residuals: how precisely a true match repeats between a view and the view taken at the
// same place (the precision the same-place windows can rely on), against the node nearest to it.
// Matches are verified with a wide window (5 deg, scale 2^0.5); per match |bearing - consensus
// rotation| and |elevation change|, in degrees.
struct Residuals {
  std::vector<double> bearing_deg, elevation_deg;
  void Add(const FeatureSet& cur, const FeatureSet& ref) {
    auto m = MatchFeatures(cur, ref);
    if (!m) return;
    const RejectionResult rej = RejectOutliers(
        cur, ref, *m,
        {.max_bearing_residual_rad = RadFromDeg(5.0), .max_abs_log2_scale_ratio = 0.5});
    for (const FeatureMatch& x : rej.inliers) {
      const Feature& a = cur.features[static_cast<size_t>(x.current)];
      const Feature& b = ref.features[static_cast<size_t>(x.reference)];
      bearing_deg.push_back(
          std::abs(WrapPi(static_cast<double>(a.bearing_rad) - static_cast<double>(b.bearing_rad) +
                          rej.rotation_rad)) *
          180 / M_PI);
      elevation_deg.push_back(
          std::abs(static_cast<double>(a.elevation_rad) - static_cast<double>(b.elevation_rad)) *
          180 / M_PI);
    }
  }
};

int Fail(const std::string& msg) {
  std::fprintf(stderr, "localize: %s\n", msg.c_str());
  return 1;
}

int RunLocalize(const std::vector<std::string>& argv) {
  auto args =
      Args::Parse(argv,
                  {"world", "nodes", "queries", "light", "query-light", "db", "max-features",
                   "contrast", "min-node-features", "shortlist", "prefilter", "seed", "json",
                   "trace", "bearing-window-deg", "elevation-window-deg"},
                  {"verbose", "residuals"});
  if (!args) return Fail(args.status().message());
  if (!args->has("world")) {
    std::fprintf(stderr,
                 "usage: omninav-bench localize --world FILE[,FILE...] [--nodes N] [--queries Q] "
                 "[--light NAME] [--query-light NAME] [--db PATH] [--max-features F] "
                 "[--contrast clahe|stretch] [--min-node-features N] [--shortlist K] [--prefilter "
                 "P] [--seed S] [--json FILE] [--trace FILE] "
                 "[--verbose]\n");
    return 2;
  }
  auto nodes_n = args->integer("nodes", 10000);
  auto queries_n = args->integer("queries", 200);
  auto max_features = args->integer("max-features", 250);
  auto shortlist = args->integer("shortlist", 8);
  auto prefilter = args->integer("prefilter", 64);
  auto seed = args->integer("seed", 1);
  auto min_node_features =
      args->integer("min-node-features", static_cast<long>(services::kMinNodeFeatures));
  for (auto* r :
       {&nodes_n, &queries_n, &max_features, &shortlist, &prefilter, &seed, &min_node_features})
    if (!r->ok()) return Fail(r->status().message());
  if (*nodes_n < 2 || *queries_n < 1 || *max_features < 10 || *shortlist < 1 ||
      *min_node_features < 0)
    return Fail(
        "--nodes >= 2, --queries >= 1, --max-features >= 10, --shortlist >= 1, "
        "--min-node-features >= 0");
  const std::string contrast_name = args->str("contrast", "stretch");
  if (contrast_name != "clahe" && contrast_name != "stretch")
    return Fail("--contrast must be clahe or stretch, not '" + contrast_name + "'");
  const FeatureOptions::Contrast contrast = contrast_name == "clahe"
                                                ? FeatureOptions::Contrast::kClahe
                                                : FeatureOptions::Contrast::kStretch;
  const std::string light = args->str("light", "day");
  const std::string query_light = args->str("query-light", light);

  std::vector<std::string> world_files;
  {
    std::stringstream ss(args->str("world"));
    std::string item;
    while (std::getline(ss, item, ',')) world_files.push_back(item);
  }
  std::vector<sim::World> worlds;
  std::string world_names;
  for (const std::string& f : world_files) {
    auto w = sim::LoadWorld(f);
    if (!w) return Fail(w.status().message());
    if (!w->lights.count(light) || !w->lights.count(query_light))
      return Fail(f + ": has no light '" + (w->lights.count(light) ? query_light : light) + "'");
    world_names += (world_names.empty() ? "" : ",") + w->name;
    worlds.push_back(std::move(*w));
  }
  const char* build_dir = std::getenv("OMNINAV_BUILD_DIR");
  const std::string db_path =
      args->str("db", std::string(build_dir ? build_dir : ".") + "/bench-localize-" +
                          std::to_string(*nodes_n) + "-" + light + ".db");
  // What the cached map was made from; a mismatch rebuilds it.
  const std::string recipe =
      "worlds=" + world_names + ";nodes=" + std::to_string(*nodes_n) + ";light=" + light +
      ";max_features=" + std::to_string(*max_features) + ";seed=" + std::to_string(*seed) +
      ";detection_scale=0.5;contrast=" + contrast_name +
      ";min_node_features=" + std::to_string(*min_node_features) + ";people_step_aside;v3";

  std::mt19937 rng(static_cast<uint32_t>(*seed));
  const std::vector<Place> places = PlanPlaces(worlds, static_cast<size_t>(*nodes_n), rng);
  if (places.size() < static_cast<size_t>(*nodes_n))
    return Fail("the worlds' free floor holds only " + std::to_string(places.size()) + " places");
  ViewMaker views(worlds, static_cast<int>(*max_features), contrast);

  bool cached = false;
  std::vector<double> add_ms;
  double build_index_ms = 0;
  if (std::filesystem::exists(db_path)) {
    auto store = storage::MapStore::Open(db_path, {.read_only = true});
    if (!store && store.status().code() == ENOTSUP) {
      // An older schema (or a newer one, which the read-write open refuses too): migrate it,
      // after the store's backup copy, instead of deleting a map that took half an hour.
      std::printf("localize: %s: %s; migrating\n", db_path.c_str(),
                  store.status().message().c_str());
      const auto t_mig = Clock::now();
      if (auto rw = storage::MapStore::Open(db_path); !rw) return Fail(rw.status().message());
      std::printf("localize: migrated in %.1f s\n", MsSince(t_mig) / 1e3);
      store = storage::MapStore::Open(db_path, {.read_only = true});
    }
    if (store) {
      auto meta = store->Metadata();
      cached = meta && meta->count("bench_recipe") && meta->at("bench_recipe") == recipe &&
               meta->count("bench_complete");
    }
    if (!cached) {
      std::printf("localize: %s was made differently (or is incomplete); rebuilding\n",
                  db_path.c_str());
      std::filesystem::remove(db_path);
    }
  }
  if (!cached) {
    auto store = storage::MapStore::Open(db_path, {.create_if_missing = true});
    if (!store) return Fail(store.status().message());
    if (Status s = store->SetMetadata("bench_recipe", recipe); !s.ok()) return Fail(s.message());
    std::uniform_real_distribution<double> t_people(0, 600);
    const auto t_build = Clock::now();
    size_t stored = 0, skipped = 0;
    for (size_t i = 0; i < places.size() && stored < static_cast<size_t>(*nodes_n); ++i) {
      FeatureSet fs;
      cv::Mat pano;
      if (Status s = views.Make(places[i], light, t_people(rng), 1000003ull * i + 7, fs, pano);
          !s.ok())
        return Fail(s.message());
      if (fs.size() < static_cast<size_t>(*min_node_features)) {
        ++skipped;
        continue;
      }
      ++stored;
      storage::NodeRecord node;
      node.name = worlds[places[i].world].name + "-" + std::to_string(i);
      node.pose = {places[i].pose.x_m, places[i].pose.y_m, places[i].pose.heading_rad};
      node.features = std::move(fs);
      cv::Mat thumb;
      cv::resize(pano, thumb, cv::Size(180, 45), 0, 0, cv::INTER_AREA);
      cv::imencode(".png", thumb, node.panorama_png);
      node.capture.lighting = light;
      node.capture.mean_intensity = cv::mean(pano)[0];
      node.capture.extra_json = "{\"world\":\"" + worlds[places[i].world].name + "\"}";
      const auto t0 = Clock::now();
      auto id = store->AddNode(node);
      add_ms.push_back(MsSince(t0));
      if (!id) return Fail(id.status().message());
      if (stored % 500 == 0)
        std::printf("  %zu/%lld nodes (%.0f s)\n", stored, static_cast<long long>(*nodes_n),
                    MsSince(t_build) / 1e3);
      std::fflush(stdout);
    }
    if (stored < static_cast<size_t>(*nodes_n))
      return Fail("only " + std::to_string(stored) + " of the " + std::to_string(places.size()) +
                  " places have a view with >= " + std::to_string(*min_node_features) +
                  " features");
    std::printf("localize: %zu places skipped: their view has < %lld features (not stored)\n",
                skipped, static_cast<long long>(*min_node_features));
    if (Status s = store->SetMetadata("bench_skipped_places", std::to_string(skipped)); !s.ok())
      return Fail(s.message());
    const auto t_idx = Clock::now();
    auto rep = localization::BuildMapIndex(*store);
    if (!rep) return Fail(rep.status().message());
    build_index_ms = MsSince(t_idx);
    std::printf(
        "localize: built %s: %zu nodes in %.0f s; index: %zu words from %zu descriptors "
        "in %.1f s\n",
        db_path.c_str(), stored, MsSince(t_build) / 1e3, rep->words, rep->training_descriptors,
        build_index_ms / 1e3);
    std::printf("  AddNode incl. commit: p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", Pct(add_ms, 0.5),
                Pct(add_ms, 0.99), Pct(add_ms, 1.0));
    if (Status s = store->SetMetadata("bench_add_node_ms_p50", std::to_string(Pct(add_ms, 0.5)));
        !s.ok())
      return Fail(s.message());
    (void)store->SetMetadata("bench_add_node_ms_p99", std::to_string(Pct(add_ms, 0.99)));
    if (Status s = store->SetMetadata("bench_complete", "1"); !s.ok()) return Fail(s.message());
  }

  // (1) Open ready to localize (drop nothing from the page cache: a robot that just booted
  // would read cold; this is the warm figure, stated so).
  const auto t_open = Clock::now();
  const double cpu_open = CpuMs();  // wall time on a loaded machine includes waiting for a core
  auto store = storage::MapStore::Open(
      db_path, {.read_only = true, .check = storage::IntegrityCheck::kDeferred});
  if (!store) return Fail(store.status().message());
  const double inspect_open_ms = MsSince(t_open);
  const auto t_load = Clock::now();
  localization::LocalizerOptions lo;
  lo.shortlist_size = static_cast<size_t>(*shortlist);
  lo.prefilter_size = static_cast<size_t>(*prefilter);
  // Same-place verification windows (localizer.h), for studying their effect.
  if (args->has("bearing-window-deg"))
    lo.rejection.max_bearing_residual_rad = RadFromDeg(std::stod(args->str("bearing-window-deg")));
  if (args->has("elevation-window-deg"))
    lo.max_elevation_residual_rad = RadFromDeg(std::stod(args->str("elevation-window-deg")));
  auto keypoints = storage::KeypointReader::Create(*store);
  if (!keypoints) return Fail(keypoints.status().message());
  localization::KeypointProvider keypoint_provider = nullptr;
  if (*prefilter > 0) keypoint_provider = [&](int64_t id) { return keypoints->Read(id); };
  auto loc = localization::LoadLocalizer(
      *store, [&](int64_t id) { return store->GetFeatures(id); }, lo, keypoint_provider);
  if (!loc) return Fail(loc.status().message());
  const double load_ms = MsSince(t_load);
  const double open_ms = MsSince(t_open);
  const double open_cpu_ms = CpuMs() - cpu_open;
  // The deferred page walk, as the daemon runs it on its storage thread meanwhile.
  const auto t_walk = Clock::now();
  if (auto walk = storage::InspectMapFile(db_path, storage::IntegrityCheck::kQuick); !walk)
    return Fail(walk.status().message());
  const double quick_check_ms = MsSince(t_walk);
  auto summaries = store->ListNodes();
  if (!summaries) return Fail(summaries.status().message());
  auto meta = store->Metadata();
  std::printf(
      "localize: %s: %zu nodes, %lld bytes; ready to localize in %.0f ms, process cpu %.0f ms "
      "(inspect + open %.0f ms, load index %.0f ms); deferred quick_check walk %.0f ms\n",
      db_path.c_str(), summaries->size(), static_cast<long long>(store->opened_info().size_bytes),
      open_ms, open_cpu_ms, inspect_open_ms, load_ms, quick_check_ms);

  // (2) Queries. Their own generator: the same queries whether the map was built now or cached
  // (the build draws from `rng`), so runs before and after a change are comparable.
  std::mt19937 query_rng(static_cast<uint32_t>(*seed) * 2654435761u + 1u);
  std::ofstream trace;
  if (args->has("trace")) {
    trace.open(args->str("trace"));
    if (!trace) return Fail("cannot write " + args->str("trace"));
  }
  // Which place each stored node was rendered at: its name ends in the place's index (the
  // cached map's too; skipped places left gaps).
  std::vector<size_t> place_of(summaries->size());
  for (size_t j = 0; j < summaries->size(); ++j) {
    const std::string& name = (*summaries)[j].name;
    const size_t dash = name.rfind('-');
    char* end = nullptr;
    const unsigned long i =
        dash == std::string::npos ? 0 : std::strtoul(name.c_str() + dash + 1, &end, 10);
    if (dash == std::string::npos || end == nullptr || *end != '\0' || i >= places.size())
      return Fail(db_path + ": node '" + name + "' is not one of this benchmark's places");
    place_of[j] = i;
  }
  std::uniform_int_distribution<size_t> pick(0, summaries->size() - 1);
  std::uniform_real_distribution<double> heading(-M_PI, M_PI), t_people(600, 1200);
  std::unordered_map<int64_t, size_t> at;  // node id -> index in *summaries
  for (size_t i = 0; i < summaries->size(); ++i) at[(*summaries)[i].id] = i;
  std::vector<double> ms, cpu, match_ms, fetch_ms;
  Residuals at_node, at_neighbour;
  std::vector<double> neighbour_m;
  int top1 = 0, accepted = 0, wrong_accepted = 0, in_shortlist = 0;
  double features_sum = 0;
  for (long q = 0; q < *queries_n; ++q) {
    const size_t k = pick(query_rng);
    Place p = places[place_of[k]];
    p.pose.heading_rad = heading(query_rng);
    FeatureSet fs;
    cv::Mat pano;
    if (Status s = views.Make(p, query_light, t_people(query_rng),
                              77777ull * static_cast<uint64_t>(q) + 5, fs, pano);
        !s.ok())
      return Fail(s.message());
    features_sum += static_cast<double>(fs.size());
    const int64_t truth = (*summaries)[k].id;
    const double c0 = CpuMs();
    const auto t0 = Clock::now();
    auto r = loc->Localize(fs);
    ms.push_back(MsSince(t0));
    cpu.push_back(CpuMs() - c0);
    if (!r) return Fail(r.status().message());
    match_ms.push_back(r->match_ms);
    fetch_ms.push_back(r->fetch_ms);
    if (!r->candidates.empty() && r->candidates[0].node == truth) ++top1;
    const storage::NodeSummary& truth_node = (*summaries)[k];
    auto node_of = [&](int64_t id) -> const storage::NodeSummary& {
      return (*summaries)[at.at(id)];
    };
    auto metres = [&](const storage::NodeSummary& n) {
      return std::hypot(n.pose.x_m - p.pose.x_m, n.pose.y_m - p.pose.y_m);
    };
    if (args->has("verbose") && (r->candidates.empty() || r->candidates[0].node != truth)) {
      std::printf("  miss: query at node %lld (%zu features; the node has %lld): %s\n",
                  static_cast<long long>(truth), fs.size(),
                  static_cast<long long>(truth_node.feature_count), r->reason.c_str());
      for (const auto& c : r->candidates) {
        const storage::NodeSummary& n = node_of(c.node);
        std::printf("    node %lld%s: r %.3f, %d positives of %lld, bow %.3f, %.2f m away\n",
                    static_cast<long long>(c.node), c.node == truth ? " (truth)" : "", c.ratio,
                    c.positive_matches, static_cast<long long>(n.feature_count),
                    static_cast<double>(c.bow_score), metres(n));
      }
    }
    if (trace.is_open()) {
      nlohmann::json cands = nlohmann::json::array();
      for (const auto& c : r->candidates) {
        const storage::NodeSummary& n = node_of(c.node);
        cands.push_back({{"node", c.node},
                         {"ratio", c.ratio},
                         {"positives", c.positive_matches},
                         {"node_features", n.feature_count},
                         {"bow", c.bow_score},
                         {"metres", metres(n)}});
      }
      trace << nlohmann::json{{"query", q},
                              {"truth", truth},
                              {"truth_features", truth_node.feature_count},
                              {"features", fs.size()},
                              {"accepted", r->accepted},
                              {"node", r->node},
                              {"second_over_best", r->second_over_best},
                              {"second_over_best_bound", r->second_over_best_bound},
                              {"reason", r->reason},
                              {"candidates", cands}}
                   .dump()
            << "\n";
    }
    if (args->has("residuals")) {
      size_t nearest = k;
      double nearest_m = 1e9;
      for (size_t j = 0; j < place_of.size(); ++j) {
        const Place& o = places[place_of[j]];
        const double d = std::hypot(o.pose.x_m - p.pose.x_m, o.pose.y_m - p.pose.y_m);
        if (j != k && o.world == p.world && d < nearest_m) nearest_m = d, nearest = j;
      }
      auto own = store->GetFeatures(truth);
      auto next = store->GetFeatures((*summaries)[nearest].id);
      if (own) at_node.Add(fs, *own);
      if (next) at_neighbour.Add(fs, *next);
      neighbour_m.push_back(nearest_m);
    }
    for (const auto& c : r->candidates)
      if (c.node == truth) ++in_shortlist;
    if (r->accepted) {
      ++accepted;
      if (r->node != truth) {
        ++wrong_accepted;
        std::printf("  WRONG: query at node %lld accepted node %lld, %.2f m away (%s)\n",
                    static_cast<long long>(truth), static_cast<long long>(r->node),
                    metres(node_of(r->node)), r->reason.c_str());
      }
    }
  }
  const double nq = static_cast<double>(*queries_n);
  std::printf(
      "localize: %zu nodes (%s, mapped in '%s'), %ld queries in '%s' at node positions, "
      "%.0f features per query\n",
      summaries->size(), world_names.c_str(), light.c_str(), *queries_n, query_light.c_str(),
      features_sum / nq);
  std::printf(
      "  Localize: p50 %.2f ms, p99 %.2f ms (process cpu p50 %.2f, p99 %.2f); exact "
      "matching p50 %.2f ms, feature fetch p50 %.2f ms\n",
      Pct(ms, 0.5), Pct(ms, 0.99), Pct(cpu, 0.5), Pct(cpu, 0.99), Pct(match_ms, 0.5),
      Pct(fetch_ms, 0.5));
  std::printf("  top1 %.1f%%, true node in shortlist %.1f%%, accepted %.1f%%, wrong accepted %d\n",
              100.0 * top1 / nq, 100.0 * in_shortlist / nq, 100.0 * accepted / nq, wrong_accepted);
  if (args->has("residuals")) {
    for (auto [name, res] : {std::pair{"true node", &at_node}, {"nearest node", &at_neighbour}})
      std::printf(
          "  residuals at the %s (%zu matches within 5 deg): bearing p50 %.2f p90 %.2f p95 %.2f "
          "deg, elevation p50 %.2f p90 %.2f p95 %.2f deg\n",
          name, res->bearing_deg.size(), Pct(res->bearing_deg, 0.5), Pct(res->bearing_deg, 0.9),
          Pct(res->bearing_deg, 0.95), Pct(res->elevation_deg, 0.5), Pct(res->elevation_deg, 0.9),
          Pct(res->elevation_deg, 0.95));
    std::printf("  nearest node p50 %.2f m away\n", Pct(neighbour_m, 0.5));
  }
  if (args->has("json")) {
    nlohmann::json j = {{"nodes", summaries->size()},
                        {"queries", *queries_n},
                        {"worlds", world_names},
                        {"light", light},
                        {"query_light", query_light},
                        {"p50_ms", Pct(ms, 0.5)},
                        {"p99_ms", Pct(ms, 0.99)},
                        {"cpu_p50_ms", Pct(cpu, 0.5)},
                        {"cpu_p99_ms", Pct(cpu, 0.99)},
                        {"top1", top1 / nq},
                        {"in_shortlist", in_shortlist / nq},
                        {"accepted", accepted / nq},
                        {"wrong_accepted", wrong_accepted},
                        {"contrast", contrast_name},
                        {"min_node_features", *min_node_features},
                        {"shortlist", *shortlist},
                        {"prefilter", *prefilter},
                        {"features_per_query", features_sum / nq},
                        {"open_ready_ms", open_ms},
                        {"open_ready_cpu_ms", open_cpu_ms},
                        {"open_inspect_ms", inspect_open_ms},
                        {"deferred_quick_check_ms", quick_check_ms},
                        {"load_index_ms", load_ms},
                        {"map_bytes", store->opened_info().size_bytes},
                        {"db", db_path},
                        {"cached_map", cached}};
    if (meta && meta->count("bench_skipped_places"))
      j["skipped_places"] = std::stol(meta->at("bench_skipped_places"));
    if (meta && meta->count("bench_add_node_ms_p99")) {
      j["add_node_ms_p50"] = std::stod(meta->at("bench_add_node_ms_p50"));
      j["add_node_ms_p99"] = std::stod(meta->at("bench_add_node_ms_p99"));
    }
    std::ofstream out(args->str("json"));
    out << j.dump(2) << "\n";
    if (!out) return Fail("cannot write " + args->str("json"));
  }
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(localize,
                      "localization against N rendered nodes (--world F --nodes N --queries Q "
                      "--light L --query-light L --json FILE)",
                      RunLocalize);
}  // namespace omninav::bench
