// libFuzzer target: the world file parser (drivers/sim/world.h ParseWorld). Any text must give
// a World or a Status with a message naming the offending JSON path; never a crash, a hang or
// an exception.
#include <cstddef>
#include <cstdint>
#include <string>

#include "drivers/sim/world.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 64 * 1024) return 0;  // worlds are small; bigger inputs only slow the search
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Texture paths resolve against /nonexistent: image textures fail cleanly, procedural ones load.
  auto w = omninav::sim::ParseWorld(text, "/nonexistent/fuzz.json");
  if (!w.ok() && w.status().message().empty()) __builtin_trap();
  return 0;
}
