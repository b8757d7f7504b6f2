// omninav-bench: measurements and pictures. `omninav-bench` alone lists the subcommands.
#include <cstdio>
#include <string>
#include <vector>

#include "daemon/bench/bench_command.h"

namespace omninav::bench {
std::map<std::string, CommandInfo>& Registry() {
  static std::map<std::string, CommandInfo> registry;
  return registry;
}
}  // namespace omninav::bench

int main(int argc, char** argv) {
  auto& reg = omninav::bench::Registry();
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "help") {
    std::printf("usage: omninav-bench <command> [flags]\n\ncommands:\n");
    for (const auto& [name, info] : reg)
      std::printf("  %-10s %s\n", name.c_str(), info.help.c_str());
    return argc < 2 ? 2 : 0;
  }
  auto it = reg.find(argv[1]);
  if (it == reg.end()) {
    std::fprintf(stderr,
                 "omninav-bench: unknown command '%s' (run without arguments for the list)\n",
                 argv[1]);
    return 2;
  }
  return it->second.fn(std::vector<std::string>(argv + 2, argv + argc));
}
