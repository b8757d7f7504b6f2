// Helpers shared by the simulator tests: paths of shipped worlds, writing temporary world files.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace omninav::sim::testing {

inline std::string SourceDir() {
  const char* s = std::getenv("OMNINAV_SOURCE_DIR");
  return s ? s : OMNINAV_TEST_SOURCE_DIR;
}
inline std::string WorldPath(const std::string& name) {
  return SourceDir() + "/etc/worlds/" + name;
}

// Writes `text` to a fresh file named `name` in a per-test temporary directory; returns its path.
inline std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("omninav_sim_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

}  // namespace omninav::sim::testing
