// `omninav-bench micro [--benchmark_filter=...]`: every Google Benchmark registered with
// BENCHMARK() in the daemon/bench/micro_*.cpp files (renderer, vision stages, CAN encode, ...).
#include <benchmark/benchmark.h>

#include "daemon/bench/bench_command.h"

namespace omninav::bench {
namespace {

int RunMicro(const std::vector<std::string>& args) {
  std::vector<std::string> storage = {"omninav-bench micro"};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  int argc = static_cast<int>(argv.size());
  benchmark::Initialize(&argc, argv.data());
  if (benchmark::ReportUnrecognizedArguments(argc, argv.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace
OMNINAV_BENCH_COMMAND(micro, "Google Benchmark micro-benchmarks (--benchmark_filter=REGEX)",
                      RunMicro);
}  // namespace omninav::bench
