// `omninav-bench homing`: the paper's grid evaluation of visual homing in a simulated world (or
// a real Vardy-layout database), with its pictures.
//
//   omninav-bench homing [--world FILE] [--origin X,Y] [--grid-heading DEG] [--ref C,R]
//     [--grid CxR] [--spacing M] [--method scale|ibvs|both] [--weighting sign|log|diff]
//     [--light NAME] [--current-light NAME] [--people N] [--ref-people N] [--seed S] [--roll]
//     [--variant day|night|people|day-night|empty-people|all] [--threads N] [--json FILE]
//     [--out DIR] [--dataset DIR] [--write-dataset DIR] [--ref-sweep K] [--no-fig6]
//
// A variant sets the snapshot and current conditions: day (day/day), night (night/night),
// people (4 walkers in both), day-night (snapshot day, current night), empty-people (snapshot
// empty, current with 4 walkers); without --variant the flags say it. Per run it prints AE/AAE/
// median/RR (homing.md) and writes, under --out (default out/homing): field_<run>.png (home
// vectors over the floor plan, coloured by AE), ae_<run>.png (per-cell AE map), hist_<run>.png
// (Fig. 7: bearing histogram of the positive matches of the best- and worst-scoring cell),
// fig8_<run>.png (score per cell against AE, with the correlation), and fig6.png.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/bench/homing_fig6.h"
#include "daemon/bench/homing_grid.h"
#include "daemon/bench/homing_plots.h"
#include "daemon/bench/vision_flags.h"
#include "drivers/sim/world.h"
#include "nav/vision/angles.h"

namespace omninav::bench {
namespace {

using json = nlohmann::json;

struct RunSpec {
  std::string name;
  Condition ref, cur;
};

struct Config {
  GridSpec grid;
  std::string world_path;
  std::optional<sim::World> world;
  std::vector<HomingMethod> methods;
  VisualHomingOptions options;
  std::string weighting = "sign";
  int threads = 2;
  std::string out_dir = "out/homing";
  int ref_sweep = 0;
};

const char* MethodName(HomingMethod m) {
  return m == HomingMethod::kScale ? "scale" : "ibvs";
}

double Deg(double rad) {
  return DegFromRad(rad);
}

// CPU time of the whole process (all threads), s: on a shared machine the wall time says how
// long a run took here, the CPU time what it costs.
double ProcessCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

json RunOne(const Config& cfg, const std::string& run_name, const GridViews& current,
            const FeatureSet& reference, HomingMethod method, int cols, int rows) {
  VisualHomingOptions o = cfg.options;
  o.method = method;
  auto vh = VisualHoming::Create(OmniCalibration{}, o);
  if (!vh.ok()) return {{"error", vh.status().message()}};
  GridSpec grid = cfg.grid;
  grid.cols = cols;
  grid.rows = rows;
  const FieldResult res =
      EvaluateReference(*vh, current, reference, cols, rows, grid.ref_c, grid.ref_r);
  const std::string tag = run_name + "_" + MethodName(method);
  // Fig. 8: per cell, score of its positive matches against AE.
  std::vector<double> score, ae, matches;
  int best = -1, worst = -1;
  for (size_t i = 0; i < res.cells.size(); ++i) {
    const CellResult& c = res.cells[i];
    if (!c.present || std::isnan(res.stats.ae_rad[i])) continue;
    score.push_back(c.obs.score.entropy);
    ae.push_back(Deg(res.stats.ae_rad[i]));
    matches.push_back(static_cast<double>(c.obs.positive_matches));
    if (best < 0 || c.obs.score.entropy > res.cells[static_cast<size_t>(best)].obs.score.entropy)
      best = static_cast<int>(i);
    if (worst < 0 || c.obs.score.entropy < res.cells[static_cast<size_t>(worst)].obs.score.entropy)
      worst = static_cast<int>(i);
  }
  const double pearson = Pearson(score, ae), spearman = Spearman(score, ae);
  const double pearson_matches = Pearson(matches, ae);
  double mean_matches = 0;
  for (double m : matches) mean_matches += m;
  if (!matches.empty()) mean_matches /= static_cast<double>(matches.size());
  char title[200];
  std::snprintf(title, sizeof title, "%s %s ref (%d,%d): AAE %.1f deg, median %.1f, RR %.2f",
                run_name.c_str(), MethodName(method), grid.ref_c, grid.ref_r,
                Deg(res.stats.aae_rad), Deg(res.stats.median_ae_rad), res.stats.rr);
  std::filesystem::create_directories(cfg.out_dir);
  const std::string dir = cfg.out_dir + "/";
  WritePng(dir + "field_" + tag + ".png",
           DrawField(cfg.world ? &*cfg.world : nullptr, grid, res, title));
  WritePng(dir + "ae_" + tag + ".png", DrawAeMap(grid, res, title));
  if (best >= 0) {
    cv::Mat a = DrawHistogram(
        res.cells[static_cast<size_t>(best)].obs.score,
        "best cell (" + std::to_string(best % cols) + "," + std::to_string(best / cols) + ")");
    cv::Mat b = DrawHistogram(
        res.cells[static_cast<size_t>(worst)].obs.score,
        "worst cell (" + std::to_string(worst % cols) + "," + std::to_string(worst / cols) + ")");
    cv::Mat both;
    cv::vconcat(a, b, both);
    WritePng(dir + "hist_" + tag + ".png", both);
  }
  char t8[160];
  std::snprintf(t8, sizeof t8, "Fig. 8 %s: Pearson %.2f, Spearman %.2f (n=%zu)", tag.c_str(),
                pearson, spearman, score.size());
  WritePng(
      dir + "fig8_" + tag + ".png",
      DrawScatter(score, ae, "waypoint score S of the cell's positive matches", "AE (deg)", t8));

  std::printf(
      "%-13s %-5s ref (%d,%d): cells %d (skipped %d, failed %d)  AAE %6.2f deg  median %6.2f  "
      "RR %.3f  matches/cell %.0f  corr(S,AE) %.2f  [%.2f s]\n",
      run_name.c_str(), MethodName(method), grid.ref_c, grid.ref_r, res.stats.cells,
      current.skipped, res.stats.failed, Deg(res.stats.aae_rad), Deg(res.stats.median_ae_rad),
      res.stats.rr, mean_matches, pearson, res.seconds);
  json j = {{"run", run_name},
            {"method", MethodName(method)},
            {"weighting", cfg.weighting},
            {"world", cfg.world_path},
            {"ref", {grid.ref_c, grid.ref_r}},
            {"grid", {cols, rows}},
            {"cells", res.stats.cells},
            {"skipped", current.skipped},
            {"failed", res.stats.failed},
            {"aae_deg", Deg(res.stats.aae_rad)},
            {"median_ae_deg", Deg(res.stats.median_ae_rad)},
            {"rr", res.stats.rr},
            {"mean_positive_matches", mean_matches},
            {"fig8",
             {{"pearson_score_ae", pearson},
              {"spearman_score_ae", spearman},
              {"pearson_matches_ae", pearson_matches}}},
            {"evaluate_s", res.seconds}};
  json per_cell = json::array();
  for (size_t i = 0; i < res.cells.size(); ++i) {
    const CellResult& c = res.cells[i];
    if (!c.present) continue;
    per_cell.push_back(
        {{"c", static_cast<int>(i) % cols},
         {"r", static_cast<int>(i) / cols},
         {"ae_deg",
          std::isnan(res.stats.ae_rad[i]) ? json(nullptr) : json(Deg(res.stats.ae_rad[i]))},
         {"positive", c.obs.positive_matches},
         // The home vector's norm is what POSE_STABILIZATION thresholds (homing_error).
         {"home_norm", c.obs.has_vector ? json(c.obs.home.norm()) : json(nullptr)},
         {"score", c.obs.score.entropy},
         {"reason", c.obs.reason}});
  }
  j["per_cell"] = per_cell;
  // Several references (homing.md: evaluate more than one; RR is decided near the goal).
  if (cfg.ref_sweep > 0) {
    json sweep = json::array();
    double sum_aae = 0, sum_rr = 0;
    int n = 0;
    for (int r = 1; r < rows - 1; r += cfg.ref_sweep)
      for (int c = 1; c < cols - 1; c += cfg.ref_sweep) {
        const CellView& ref = current.cells[static_cast<size_t>(r * cols + c)];
        if (!ref.present || ref.roll_rad != 0) continue;
        const FieldResult s = EvaluateReference(*vh, current, ref.features, cols, rows, c, r);
        sweep.push_back({{"ref", {c, r}},
                         {"aae_deg", Deg(s.stats.aae_rad)},
                         {"median_ae_deg", Deg(s.stats.median_ae_rad)},
                         {"rr", s.stats.rr}});
        sum_aae += Deg(s.stats.aae_rad);
        sum_rr += s.stats.rr;
        ++n;
      }
    if (n > 0) {
      std::printf("%-13s %-5s sweep over %d references: mean AAE %.2f deg, mean RR %.3f\n",
                  run_name.c_str(), MethodName(method), n, sum_aae / n, sum_rr / n);
      j["ref_sweep"] = {
          {"refs", n}, {"mean_aae_deg", sum_aae / n}, {"mean_rr", sum_rr / n}, {"each", sweep}};
    }
  }
  return j;
}

int Usage() {
  std::fprintf(stderr,
               "usage: omninav-bench homing [--world FILE] [--origin X,Y] [--grid-heading DEG] "
               "[--ref C,R] [--grid CxR] [--spacing M] [--method scale|ibvs|both] "
               "[--weighting sign|log|diff] [--light NAME] [--current-light NAME] [--people N] "
               "[--ref-people N] [--seed S] [--roll] [--variant day|night|people|day-night|"
               "empty-people|all] [--threads N] [--json FILE] [--out DIR] [--dataset DIR] "
               "[--write-dataset DIR] [--ref-sweep K] [--no-fig6]\n");
  return 2;
}

int RunHoming(const std::vector<std::string>& argv) {
  std::set<std::string> value_flags = {
      "world",     "origin", "grid-heading",  "ref",     "grid",          "spacing",  "method",
      "weighting", "light",  "current-light", "people",  "ref-people",    "seed",     "variant",
      "threads",   "json",   "out",           "dataset", "write-dataset", "ref-sweep"};
  value_flags.merge(VisionValueFlags());
  auto args = Args::Parse(argv, value_flags, {"roll", "no-fig6", "help"});
  if (!args.ok()) {
    std::fprintf(stderr, "homing: %s\n", args.status().message().c_str());
    return Usage();
  }
  if (args->has("help")) return Usage();
  const auto t_start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuS();
  Config cfg;
  auto fail = [](const Status& s) {
    std::fprintf(stderr, "homing: %s\n", s.message().c_str());
    return 2;
  };
  // Grid.
  if (args->has("grid")) {
    const std::string g = args->str("grid");
    if (std::sscanf(g.c_str(), "%dx%d", &cfg.grid.cols, &cfg.grid.rows) != 2 || cfg.grid.cols < 2 ||
        cfg.grid.rows < 2 || cfg.grid.cols > 200 || cfg.grid.rows > 200)
      return fail(Status::Invalid("--grid must be CxR, e.g. 10x17"));
  }
  auto ref = args->list("ref", 2, {2, 3});
  auto spacing = args->num("spacing", 0.30);
  auto seed = args->integer("seed", 1);
  auto threads = args->integer("threads", 2);
  auto sweep = args->integer("ref-sweep", 0);
  auto grid_heading = args->num("grid-heading", 0.0);
  for (const Status* s :
       {ref.ok() ? nullptr : &ref.status(), spacing.ok() ? nullptr : &spacing.status(),
        seed.ok() ? nullptr : &seed.status(), threads.ok() ? nullptr : &threads.status(),
        sweep.ok() ? nullptr : &sweep.status(),
        grid_heading.ok() ? nullptr : &grid_heading.status()})
    if (s) return fail(*s);
  cfg.grid.ref_c = static_cast<int>((*ref)[0]);
  cfg.grid.ref_r = static_cast<int>((*ref)[1]);
  cfg.grid.spacing_m = *spacing;
  cfg.threads = static_cast<int>(std::clamp(*threads, 1L, 16L));
  cfg.ref_sweep = static_cast<int>(std::max(0L, *sweep));
  cfg.out_dir = args->str("out", "out/homing");
  if (!(cfg.grid.spacing_m > 0)) return fail(Status::Invalid("--spacing must be > 0"));
  // Method.
  const std::string method = args->str("method", "both");
  if (method == "scale" || method == "both") cfg.methods.push_back(HomingMethod::kScale);
  if (method == "ibvs" || method == "both") cfg.methods.push_back(HomingMethod::kIbvs);
  if (cfg.methods.empty()) return fail(Status::Invalid("--method must be scale, ibvs or both"));
  cfg.weighting = args->str("weighting", "sign");
  if (cfg.weighting == "sign")
    cfg.options.scale.weighting = ScaleWeighting::kSign;
  else if (cfg.weighting == "log")
    cfg.options.scale.weighting = ScaleWeighting::kLogRatio;
  else if (cfg.weighting == "diff")
    cfg.options.scale.weighting = ScaleWeighting::kDifference;
  else
    return fail(Status::Invalid("--weighting must be sign, log or diff"));
  if (Status st = ApplyVisionFlags(*args, cfg.options); !st.ok()) return fail(st);
  std::printf("vision: %s\n", DescribeVision(cfg.options).c_str());

  json out_runs = json::array();
  const bool dataset = args->has("dataset");
  if (dataset) {
    // A real database: panoramas in Vardy's convention; the whole image is the band.
    PanoramaGeometry g = PanoramaGeometry::Vardy(720, 180, -0.40, 0.55);
    FeatureOptions fo = cfg.options.features;
    fo.band_min_elevation_rad = g.min_elevation_rad;
    fo.band_max_elevation_rad = g.max_elevation_rad;
    int cols = 0, rows = 0;
    auto views = ReadDataset(args->str("dataset"), g, fo, cols, rows);
    if (!views.ok()) return fail(views.status());
    cfg.world_path = args->str("dataset");
    cfg.options.features = fo;
    const size_t ri = static_cast<size_t>(cfg.grid.ref_r * cols + cfg.grid.ref_c);
    if (cfg.grid.ref_c >= cols || cfg.grid.ref_r >= rows || !views->cells[ri].present)
      return fail(Status::Invalid("dataset has no reference cell image"));
    std::printf("dataset %s: %dx%d cells, %d missing, features in %.2f s\n", cfg.world_path.c_str(),
                cols, rows, views->skipped, views->seconds);
    for (HomingMethod m : cfg.methods)
      out_runs.push_back(RunOne(cfg, "dataset", *views, views->cells[ri].features, m, cols, rows));
  } else {
    cfg.world_path = args->str("world", "etc/worlds/apartment.json");
    auto world = sim::LoadWorld(cfg.world_path);
    if (!world.ok()) return fail(world.status());
    cfg.world = std::move(*world);
    constexpr double kRobotRadiusM = 0.25;
    if (args->has("origin")) {
      auto origin = args->list("origin", 2, {0, 0});
      if (!origin.ok()) return fail(origin.status());
      cfg.grid.origin_x_m = (*origin)[0];
      cfg.grid.origin_y_m = (*origin)[1];
      cfg.grid.heading_rad = RadFromDeg(*grid_heading);
    } else {
      cfg.grid = AutoPlaceGrid(*cfg.world, cfg.grid, kRobotRadiusM);
    }
    const std::vector<char> present = ReachableCells(*cfg.world, cfg.grid, kRobotRadiusM);
    const int ref_idx = cfg.grid.ref_r * cfg.grid.cols + cfg.grid.ref_c;
    if (cfg.grid.ref_c < 0 || cfg.grid.ref_r < 0 || cfg.grid.ref_c >= cfg.grid.cols ||
        cfg.grid.ref_r >= cfg.grid.rows || !present[static_cast<size_t>(ref_idx)])
      return fail(Status::Invalid("the reference cell is outside the grid or inside furniture"));
    std::printf(
        "world %s: grid %dx%d at %.2f m, origin (%.2f, %.2f), heading %.0f deg, ref (%d,%d)\n",
        cfg.world_path.c_str(), cfg.grid.cols, cfg.grid.rows, cfg.grid.spacing_m,
        cfg.grid.origin_x_m, cfg.grid.origin_y_m, Deg(cfg.grid.heading_rad), cfg.grid.ref_c,
        cfg.grid.ref_r);
    // Runs.
    const uint64_t s = static_cast<uint64_t>(*seed);
    const bool roll = args->has("roll");
    auto people_n = args->integer("people", 0);
    if (!people_n.ok()) return fail(people_n.status());
    auto ref_people = args->integer("ref-people", *people_n);
    if (!ref_people.ok()) return fail(ref_people.status());
    std::vector<RunSpec> runs;
    const std::string variant = args->str("variant");
    auto cond = [&](const std::string& light, int people, bool r) {
      return Condition{light, people, s, r};
    };
    const std::map<std::string, RunSpec> known = {
        {"day", {"day", cond("day", 0, false), cond("day", 0, roll)}},
        {"night", {"night", cond("night", 0, false), cond("night", 0, roll)}},
        {"people", {"people", cond("day", 4, false), cond("day", 4, roll)}},
        {"day-night", {"day-night", cond("day", 0, false), cond("night", 0, roll)}},
        {"empty-people", {"empty-people", cond("day", 0, false), cond("day", 4, roll)}}};
    if (variant.empty()) {
      const std::string light = args->str("light", "day");
      runs.push_back({"custom", cond(light, static_cast<int>(*ref_people), false),
                      cond(args->str("current-light", light), static_cast<int>(*people_n), roll)});
    } else if (variant == "all") {
      for (const char* v : {"day", "night", "people", "day-night", "empty-people"})
        runs.push_back(known.at(v));
    } else if (auto it = known.find(variant); it != known.end()) {
      runs.push_back(it->second);
    } else {
      return fail(Status::Invalid("unknown --variant " + variant));
    }
    // Rendered conditions are cached: a condition renders the whole grid once.
    std::map<std::string, GridViews> cache;
    const bool write_dataset = args->has("write-dataset");
    auto views_for = [&](const Condition& c) -> Result<const GridViews*> {
      const std::string key = c.Key() + (c.roll ? "/roll" : "");
      if (auto it = cache.find(key); it != cache.end()) return &it->second;
      auto v = RenderGrid(*cfg.world, OmniCalibration{}, cfg.grid, present, c, cfg.options,
                          cfg.threads, write_dataset ? kKeepAllPanoramas : ref_idx);
      if (!v.ok()) return v.take_status();
      std::printf("rendered %s: %zu cells, features in %.2f s (%d threads)\n", key.c_str(),
                  v->cells.size() - static_cast<size_t>(v->skipped), v->seconds, cfg.threads);
      return &cache.emplace(key, std::move(*v)).first->second;
    };
    for (const RunSpec& run : runs) {
      const auto t0 = std::chrono::steady_clock::now();
      const double cpu0 = ProcessCpuS();
      auto cur = views_for(run.cur);
      if (!cur.ok()) return fail(cur.status());
      Condition ref_cond = run.ref;
      ref_cond.roll = false;
      auto refv = views_for(ref_cond);
      if (!refv.ok()) return fail(refv.status());
      const FeatureSet& reference = (*refv)->cells[static_cast<size_t>(ref_idx)].features;
      if (write_dataset) {
        if (Status st = WriteDataset(args->str("write-dataset"), **cur, cfg.grid.cols); !st.ok())
          return fail(st);
        std::printf("wrote the %s views in Vardy layout to %s\n", run.name.c_str(),
                    args->str("write-dataset").c_str());
      }
      for (HomingMethod m : cfg.methods) {
        json j = RunOne(cfg, run.name, **cur, reference, m, cfg.grid.cols, cfg.grid.rows);
        j["light"] = run.ref.light;
        j["current_light"] = run.cur.light;
        j["ref_people"] = run.ref.people;
        j["people"] = run.cur.people;
        j["roll"] = run.cur.roll;
        j["seed"] = s;
        j["origin"] = {cfg.grid.origin_x_m, cfg.grid.origin_y_m};
        j["grid_heading_deg"] = Deg(cfg.grid.heading_rad);
        out_runs.push_back(j);
      }
      std::printf("%-13s total %.2f s wall, %.2f s CPU (render + features + evaluation)\n",
                  run.name.c_str(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  ProcessCpuS() - cpu0);
    }
  }

  json out;
  out["vision"] = DescribeVision(cfg.options);
  if (!out_runs.empty()) {
    // The top level repeats the first run's better method (lower AAE).
    json best = out_runs[0];
    for (const json& r : out_runs)
      if (r.value("run", "") == best.value("run", "") &&
          r.value("aae_deg", 1e9) < best.value("aae_deg", 1e9))
        best = r;
    for (const char* k : {"method", "world", "ref", "cells", "aae_deg", "median_ae_deg", "rr"})
      if (best.contains(k)) out[k] = best[k];
  }
  out["runs"] = out_runs;
  if (!args->has("no-fig6")) {
    const auto runs6 = RunFig6(cfg.options.scale, DriveLawOptions{}, 6);
    json f6 = json::array();
    for (const Fig6Run& r : runs6) {
      std::printf(
          "fig6 %-10s reached %d  path %.2f m (straight %.2f)  time %.1f s  "
          "mean|dw/dt| %.3f rad/s2  turned %.2f rad  final error %.3f m\n",
          r.name.c_str(), r.reached, r.path_length_m, r.straight_m, r.time_s, r.mean_abs_domega,
          r.total_turn_rad, r.final_error_m);
      f6.push_back({{"features", r.name},
                    {"reached", r.reached},
                    {"path_length_m", r.path_length_m},
                    {"straight_m", r.straight_m},
                    {"time_s", r.time_s},
                    {"mean_abs_domega_radps2", r.mean_abs_domega},
                    {"total_turn_rad", r.total_turn_rad},
                    {"final_error_m", r.final_error_m}});
    }
    std::filesystem::create_directories(cfg.out_dir);
    WritePng(cfg.out_dir + "/fig6.png", DrawFig6(runs6));
    out["fig6"] = f6;
  }
  out["total_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out["total_cpu_s"] = ProcessCpuS() - cpu_start;
  if (args->has("json")) {
    std::ofstream f(args->str("json"));
    f << out.dump(1) << "\n";
    if (!f) return fail(Status::Invalid("cannot write " + args->str("json")));
  }
  std::printf("pictures in %s/, total %.1f s wall, %.1f s CPU\n", cfg.out_dir.c_str(),
              out["total_s"].get<double>(), out["total_cpu_s"].get<double>());
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(homing, "grid evaluation of visual homing (AE, AAE, RR; Figs. 6-8)",
                      RunHoming);
}  // namespace omninav::bench
