// `omninav-bench plan [--nodes N] [--queries Q] [--blocked-fraction F] [--seed S] [--json FILE]`
//
// Dijkstra over a synthetic building-sized topological graph: a W x H grid of places (W*H ~ N,
// 1 m apart, jittered by up to 0.2 m) joined to their 4 neighbours in both directions, a fraction
// of the edges blocked. Costs (--costs): "metric" (default) = straight-line length x U(1, 1.3),
// as TopoMap makes them (driven distance plus turning); "random" = U(0.5, 1.5) regardless of
// length, which weakens the goal-directed potential (k = 0.5) and is the harder case. Each query
// goes from a random node in the leftmost tenth of the grid to one in the rightmost tenth, so most
// of the graph is settled by plain Dijkstra (close to its worst case). The planning snapshot (CSR
// and the landmark distances) is built once before timing, as in the daemon where it is rebuilt
// only when the map changes; its build time is reported. Three searches per query, all exact:
// the planner's default (landmark + straight-line potential), straight line only, plain Dijkstra;
// their costs must agree.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include <time.h>

#include <nlohmann/json.hpp>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "nav/map/topo_graph.h"

namespace omninav::bench {
namespace {

int RunPlan(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"nodes", "queries", "blocked-fraction", "seed", "json", "costs"});
  if (!args) {
    std::fprintf(stderr, "plan: %s\n", args.status().message().c_str());
    return 2;
  }
  auto nodes_arg = args->integer("nodes", 1000000);
  auto queries_arg = args->integer("queries", 21);
  auto blocked_arg = args->num("blocked-fraction", 0.01);
  auto seed_arg = args->integer("seed", 1);
  if (!nodes_arg || !queries_arg || !blocked_arg || !seed_arg || *nodes_arg < 4 ||
      *queries_arg < 1 || *blocked_arg < 0 || *blocked_arg >= 1) {
    std::fprintf(stderr, "plan: --nodes >= 4, --queries >= 1, 0 <= --blocked-fraction < 1\n");
    return 2;
  }
  const long w = std::max(2L, std::lround(std::sqrt(static_cast<double>(*nodes_arg))));
  const long h = std::max(2L, *nodes_arg / w);
  const long n = w * h;
  std::mt19937 rng(static_cast<uint32_t>(*seed_arg));
  std::uniform_real_distribution<double> random_cost(0.5, 1.5), stretch(1.0, 1.3), unit(0, 1),
      jitter(-0.2, 0.2);
  const std::string cost_model = args->str("costs", "metric");
  if (cost_model != "metric" && cost_model != "random") {
    std::fprintf(stderr, "plan: --costs metric|random\n");
    return 2;
  }

  std::vector<map::GraphNode> nodes(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i)
    nodes[static_cast<size_t>(i)] = {
        i + 1,
        "",
        {static_cast<double>(i % w) + jitter(rng), static_cast<double>(i / w) + jitter(rng), 0},
        0};
  std::vector<map::GraphEdge> edges;
  edges.reserve(static_cast<size_t>(4 * n));
  auto link = [&](long a, long b) {
    const auto& pa = nodes[static_cast<size_t>(a)].pose;
    const auto& pb = nodes[static_cast<size_t>(b)].pose;
    const double c = cost_model == "random"
                         ? random_cost(rng)
                         : std::hypot(pa.x_m - pb.x_m, pa.y_m - pb.y_m) * stretch(rng);
    edges.push_back({a + 1, b + 1, 0, 0, 0, c, unit(rng) < *blocked_arg});
    edges.push_back({b + 1, a + 1, 0, 0, 0, c, unit(rng) < *blocked_arg});
  };
  for (long y = 0; y < h; ++y)
    for (long x = 0; x < w; ++x) {
      if (x + 1 < w) link(y * w + x, y * w + x + 1);
      if (y + 1 < h) link(y * w + x, (y + 1) * w + x);
    }
  const size_t num_edges = edges.size();
  auto graph = map::TopoGraph::FromParts(std::move(nodes), std::move(edges));
  if (!graph) {
    std::fprintf(stderr, "plan: %s\n", graph.status().message().c_str());
    return 1;
  }
  using Clock = std::chrono::steady_clock;
  // Thread CPU time too: on a shared machine the wall clock also counts other processes' turns.
  auto cpu_ms = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  const auto tb = Clock::now();
  (void)graph->ShortestPath(1, 2);  // builds the CSR snapshot
  const double build_ms = std::chrono::duration<double, std::milli>(Clock::now() - tb).count();

  const long band = std::max(1L, w / 10);
  std::vector<double> ms, plain_ms, cpu, plain_cpu, line_cpu;
  double settled_sum = 0, plain_settled_sum = 0, line_settled_sum = 0;
  int unreachable = 0, disagreements = 0;
  for (long q = 0; q < *queries_arg; ++q) {
    const long y0 = static_cast<long>(rng() % static_cast<unsigned long>(h));
    const long y1 = static_cast<long>(rng() % static_cast<unsigned long>(h));
    const long x0 = static_cast<long>(rng() % static_cast<unsigned long>(band));
    const long x1 = w - 1 - static_cast<long>(rng() % static_cast<unsigned long>(band));
    const map::NodeId from = y0 * w + x0 + 1, to = y1 * w + x1 + 1;
    const double c0 = cpu_ms();
    const auto t0 = Clock::now();
    auto p = graph->ShortestPath(from, to);
    const auto t1 = Clock::now();
    const double c1 = cpu_ms();
    auto plain = graph->ShortestPath(from, to, {.goal_directed = false});
    const auto t2 = Clock::now();
    const double c2 = cpu_ms();
    auto line = graph->ShortestPath(from, to, {.goal_directed = true, .landmarks = false});
    const double c3 = cpu_ms();
    cpu.push_back(c1 - c0);
    plain_cpu.push_back(c2 - c1);
    line_cpu.push_back(c3 - c2);
    if (line.ok() != plain.ok() || (line.ok() && std::fabs(line->cost - plain->cost) > 1e-3))
      ++disagreements;
    if (line) line_settled_sum += static_cast<double>(line->settled);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    plain_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    if (p.ok() != plain.ok() || (p.ok() && std::fabs(p->cost - plain->cost) > 1e-3))
      ++disagreements;
    if (p) {
      settled_sum += static_cast<double>(p->settled);
      plain_settled_sum += static_cast<double>(plain->settled);
    } else {
      ++unreachable;
    }
  }
  auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
  };
  const double p50 = pct(ms, 0.5), p99 = pct(ms, 0.99), max_ms = pct(ms, 1.0);
  const double plain_p50 = pct(plain_ms, 0.5), plain_p99 = pct(plain_ms, 0.99);
  const double cpu_p50 = pct(cpu, 0.5), plain_cpu_p50 = pct(plain_cpu, 0.5);
  const double found = std::max(1.0, static_cast<double>(ms.size()) - unreachable);
  const double settled_mean = settled_sum / found, plain_settled_mean = plain_settled_sum / found;
  std::printf(
      "plan: %ld nodes (%ld x %ld grid), %zu edges (%.1f%% blocked), %s costs, %ld queries\n", n, w,
      h, num_edges, 100 * *blocked_arg, cost_model.c_str(), *queries_arg);
  const double line_cpu_p50 = pct(line_cpu, 0.5), line_settled_mean = line_settled_sum / found;
  std::printf(
      "  planner (Dijkstra + consistent potential: max of %zu landmark bounds and the straight "
      "line): p50 %.2f ms, p99 %.2f ms, max %.2f ms (cpu p50 %.2f ms), %.0f nodes settled on "
      "average\n",
      map::kPlanLandmarks, p50, p99, max_ms, cpu_p50, settled_mean);
  std::printf(
      "  straight-line potential only (k = %.3f):        cpu p50 %.2f ms, %.0f nodes settled on "
      "average\n",
      graph->potential_scale(), line_cpu_p50, line_settled_mean);
  std::printf(
      "  plain Dijkstra:                                  p50 %.2f ms, p99 %.2f ms, "
      "(cpu p50 %.2f ms), %.0f nodes settled on average\n",
      plain_p50, plain_p99, plain_cpu_p50, plain_settled_mean);
  std::printf(
      "  %d unreachable, %d cost disagreements with plain Dijkstra; snapshot build (CSR + "
      "landmarks) %.1f ms\n",
      unreachable, disagreements, build_ms);
  if (args->has("json")) {
    nlohmann::json j = {{"nodes", n},
                        {"edges", num_edges},
                        {"queries", *queries_arg},
                        {"ms_p50", p50},
                        {"ms_p99", p99},
                        {"ms_max", max_ms},
                        {"cpu_ms_p50", cpu_p50},
                        {"costs", cost_model},
                        {"plain_dijkstra_cpu_ms_p50", plain_cpu_p50},
                        {"settled_mean", settled_mean},
                        {"landmarks", map::kPlanLandmarks},
                        {"straight_line_only_cpu_ms_p50", line_cpu_p50},
                        {"straight_line_only_settled_mean", line_settled_mean},
                        {"potential_scale", graph->potential_scale()},
                        {"plain_dijkstra_ms_p50", plain_p50},
                        {"plain_dijkstra_ms_p99", plain_p99},
                        {"plain_dijkstra_settled_mean", plain_settled_mean},
                        {"cost_disagreements", disagreements},
                        {"unreachable", unreachable},
                        {"blocked_fraction", *blocked_arg},
                        {"snapshot_build_ms", build_ms}};
    std::ofstream out(args->str("json"));
    out << j.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "plan: cannot write %s\n", args->str("json").c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(plan, "Dijkstra over a large synthetic graph (--nodes N --json FILE)",
                      RunPlan);
}  // namespace omninav::bench
