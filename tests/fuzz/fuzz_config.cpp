// libFuzzer target: the TOML config loader must turn any text into a Config or an error message,
// never crash or let an exception escape.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "daemon/config/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto c = omninav::ParseConfig(text, "fuzz.toml", "/nonexistent");
  if (!c.ok() && c.status().message().empty()) __builtin_trap();
  return 0;
}
