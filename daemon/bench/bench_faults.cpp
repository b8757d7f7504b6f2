// `omninav-bench faults [--world FILE] [--seed S] [--only NAME] [--trace]`: runs every fault
// scenario of roam_faults.h in the simulator and prints the README's table (simulated time).
// --trace prints the mission's phase changes and the wheels around each fault to stderr.
#include <cstdio>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "daemon/bench/roam_faults.h"

namespace omninav::bench {
namespace {

std::string Seconds(double s) {
  if (s < 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, s < 1 ? "%.3f s" : "%.1f s", s);
  return b;
}

int RunFaults(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"world", "seed", "only"}, {"trace"});
  if (!args.ok()) {
    std::fprintf(stderr, "faults: %s\n", args.status().message().c_str());
    return 2;
  }
  const std::string world = args->str("world", "etc/worlds/small.json");
  auto seed = args->integer("seed", 1);
  if (!seed.ok() || *seed < 0) {
    std::fprintf(stderr, "faults: --seed takes an integer >= 0\n");
    return 2;
  }
  std::printf(
      "| fault | wheels held at zero after | wheels stopped after | recovered (goal reached) after "
      "| nodes acked / on disk | integrity | collisions | note "
      "|\n|---|---|---|---|---|---|---|---|\n");
  int bad = 0;
  for (roam::Fault f : roam::AllFaults()) {
    if (args->has("only") && args->str("only") != roam::FaultName(f)) continue;
    roam::FaultTrace trace;
    if (args->has("trace"))
      trace = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
    auto r = roam::RunFault(f, world, static_cast<uint64_t>(*seed), trace);
    if (!r.ok()) {
      std::printf("| %s | error: %s ||||||\n", roam::FaultName(f), r.status().message().c_str());
      ++bad;
      continue;
    }
    const bool lost = r->nodes_acked != r->nodes_on_disk || !r->integrity_ok;
    bad += lost || r->collisions > 0;
    std::printf("| %s | %s | %s | %s | %d / %d | %s | %d | %s |\n", r->name.c_str(),
                Seconds(r->hold_s).c_str(), Seconds(r->stop_s).c_str(),
                Seconds(r->recover_s).c_str(), r->nodes_acked, r->nodes_on_disk,
                r->integrity_ok ? "ok" : "DAMAGED", r->collisions, r->note.c_str());
    std::fflush(stdout);
  }
  return bad == 0 ? 0 : 1;
}

}  // namespace

OMNINAV_BENCH_COMMAND(faults, "fault scenarios in the simulator: time to stop, to recover, losses",
                      RunFaults);

}  // namespace omninav::bench
