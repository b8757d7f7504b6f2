// `omninav-bench plot-run --run FILE [--world FILE] --out DIR`
//
// Draws a run record (daemon/bench/run_record.h) — written by `omninav-bench roam --out` as
// run.json, or by the main job from omninavd's status samples — as the roam pictures
// (roam_plots.h): the map with every trajectory, the phases over time, the final error per target.
// --world defaults to the record's own "world" path.
#include <cstdio>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/bench/roam_plots.h"
#include "daemon/bench/run_record.h"
#include "drivers/sim/world.h"

namespace omninav::bench {
namespace {

int RunPlotRun(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"run", "world", "out"});
  if (!args || !args->has("run") || !args->has("out")) {
    std::fprintf(stderr,
                 "plot-run: %s\nusage: omninav-bench plot-run --run FILE [--world FILE] "
                 "--out DIR\n",
                 args ? "--run and --out are required" : args.status().message().c_str());
    return 2;
  }
  auto run = roam::LoadRunRecord(args->str("run"));
  if (!run) {
    std::fprintf(stderr, "plot-run: %s\n", run.status().message().c_str());
    return 1;
  }
  auto world = sim::LoadWorld(args->str("world", run->world));
  if (!world) {
    std::fprintf(stderr, "plot-run: %s\n", world.status().message().c_str());
    return 1;
  }
  if (Status s = roam::WritePlots(*run, *world, args->str("out")); !s.ok()) {
    std::fprintf(stderr, "plot-run: %s\n", s.message().c_str());
    return 1;
  }
  return 0;
}

}  // namespace

// Registered by hand: the macro would name it "plot_run".
static Registrar plot_run_registrar(
    "plot-run", "draw a run record (run.json) as map, phases and error pictures", RunPlotRun);

}  // namespace omninav::bench
