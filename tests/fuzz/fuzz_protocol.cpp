// libFuzzer target: the command socket's request parser must answer every byte string with a
// Request or an Error, never crash, throw or hang, and every error must format as one JSON line.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <variant>

#include "daemon/server/protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  auto r = omninav::protocol::ParseRequest(line);
  if (auto* e = std::get_if<omninav::protocol::Error>(&r)) {
    const std::string out = omninav::protocol::FormatError(*e);
    if (out.find('\n') != std::string::npos) __builtin_trap();
  } else {
    const auto& req = std::get<omninav::protocol::Request>(r);
    const std::string out = omninav::protocol::FormatOk(req.id, {{"name", req.name}});
    if (out.find('\n') != std::string::npos) __builtin_trap();
  }
  return 0;
}
