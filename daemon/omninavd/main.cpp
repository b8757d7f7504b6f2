// omninavd: the navigation daemon. A thin main over daemon/runtime (see daemon.h).
//
//   omninavd [--config FILE] [--socket PATH] [--db PATH] [--world FILE] [-v]
//
// Exit codes: 0 clean stop (SIGTERM/SIGINT), 1 runtime failure, 2 bad command line,
// 3 bad configuration, 4 start-up failure (socket, devices, database).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "daemon/config/config.h"
#include "daemon/runtime/daemon.h"
#include "drivers/base/log.h"

namespace {

constexpr const char* kDefaultConfig = OMNINAV_SYSCONFDIR "/omninav/omninav.toml";

void Usage(FILE* out) {
  std::fprintf(out,
               "usage: omninavd [--config FILE] [--socket PATH] [--db PATH] [--world FILE] [-v]\n"
               "  --config FILE  configuration (default %s)\n"
               "  --socket PATH  command socket (default: systemd's, else "
               "$RUNTIME_DIRECTORY/omninavd.sock)\n"
               "  --db PATH      map database (default: [daemon] db_path, else "
               "$STATE_DIRECTORY/map.db)\n"
               "  --world FILE   simulation world (overrides [sim] world)\n"
               "  -v             debug logging\n",
               kDefaultConfig);
}

}  // namespace

int main(int argc, char** argv) {
  omninav::DaemonFlags flags;
  flags.config_path = kDefaultConfig;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "omninavd: %s needs a value\n", a.c_str());
        return false;
      }
      *out = argv[++i];
      return true;
    };
    if (a == "--config") {
      if (!value(&flags.config_path)) return 2;
    } else if (a == "--socket") {
      if (!value(&flags.socket_path)) return 2;
    } else if (a == "--db") {
      if (!value(&flags.db_path)) return 2;
    } else if (a == "--world") {
      if (!value(&flags.world_path)) return 2;
    } else if (a == "-v" || a == "--verbose") {
      flags.verbose = true;
    } else if (a == "-h" || a == "--help") {
      Usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "omninavd: unknown argument '%s'\n", a.c_str());
      Usage(stderr);
      return 2;
    }
  }
  if (flags.verbose) omninav::SetLogLevel(omninav::LogLevel::kDebug);

  // The one exception boundary: start-up may throw (allocation, a module's loader); the
  // running daemon reports errors as Status values.
  try {
    auto config = omninav::LoadConfig(flags.config_path);
    if (!config) {
      OMNI_ERR("omninavd", "%s", config.status().message().c_str());
      return 3;
    }
    omninav::Daemon daemon(std::move(*config), flags);
    if (omninav::Status s = daemon.Start(); !s.ok()) {
      OMNI_ERR("omninavd", "cannot start: %s", s.ToString().c_str());
      return 4;
    }
    return daemon.Run();
  } catch (const std::exception& e) {
    OMNI_ERR("omninavd", "cannot start: %s", e.what());
    return 4;
  }
}
