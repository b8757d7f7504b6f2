// omninav-bench subcommands register themselves here; main.cpp dispatches on argv[1].
//
// Each subcommand lives in its own file in daemon/bench (bench_<name>.cpp) and calls
// OMNINAV_BENCH_COMMAND(name, "one-line help", function) at namespace scope. The sources are
// compiled straight into the executable, so static registration cannot be dropped by the linker.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace omninav::bench {

// Arguments after the subcommand name; returns the process exit code.
using CommandFn = std::function<int(const std::vector<std::string>& args)>;

struct CommandInfo {
  std::string help;
  CommandFn fn;
};

std::map<std::string, CommandInfo>& Registry();

struct Registrar {
  Registrar(const char* name, const char* help, CommandFn fn) {
    Registry()[name] = {help, std::move(fn)};
  }
};

}  // namespace omninav::bench

#define OMNINAV_BENCH_COMMAND(name, help, fn) \
  static ::omninav::bench::Registrar omninav_bench_registrar_##name(#name, help, fn)
