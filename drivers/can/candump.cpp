#include "drivers/can/candump.h"

#include <cinttypes>
#include <cstdio>

namespace omninav::can {
namespace {

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::string FormatCandumpLine(const CanFrameEvent& ev, std::string_view interface) {
  char buf[96];
  const int64_t ns = ev.timestamp.count();
  const int64_t sec = ns / 1'000'000'000;
  const int64_t usec = (ns % 1'000'000'000) / 1000;
  int n = std::snprintf(buf, sizeof(buf), "(%" PRId64 ".%06" PRId64 ") %.*s ", sec, usec,
                        static_cast<int>(interface.size()), interface.data());
  const uint32_t id = ev.frame.can_id;
  if (id & (CAN_ERR_FLAG | CAN_EFF_FLAG))
    n += std::snprintf(
        buf + n, sizeof(buf) - static_cast<size_t>(n), "%08X#",
        (id & CAN_ERR_FLAG) ? (id & (CAN_ERR_FLAG | CAN_EFF_MASK)) : (id & CAN_EFF_MASK));
  else
    n += std::snprintf(buf + n, sizeof(buf) - static_cast<size_t>(n), "%03X#", id & CAN_SFF_MASK);
  if (id & CAN_RTR_FLAG) {
    n += std::snprintf(buf + n, sizeof(buf) - static_cast<size_t>(n), "R");
  } else {
    for (uint8_t i = 0; i < ev.frame.len && i < CAN_MAX_DLEN; ++i)
      n += std::snprintf(buf + n, sizeof(buf) - static_cast<size_t>(n), "%02X", ev.frame.data[i]);
  }
  return std::string(buf, static_cast<size_t>(n));
}

Result<CandumpRecord> ParseCandumpLine(std::string_view line) {
  auto bad = [&](const char* why) {
    return Status::Invalid(std::string("candump line '") + std::string(line) + "': " + why);
  };
  CandumpRecord r;
  if (line.size() < 4 || line.front() != '(') return bad("expected '(seconds.micros)'");
  const size_t close = line.find(')');
  if (close == std::string_view::npos) return bad("no ')'");
  {
    const std::string_view ts = line.substr(1, close - 1);
    const size_t dot = ts.find('.');
    if (dot == std::string_view::npos) return bad("timestamp without '.'");
    int64_t sec = 0, frac = 0, scale = 1'000'000'000;
    for (char c : ts.substr(0, dot)) {
      if (c < '0' || c > '9') return bad("timestamp not a number");
      sec = sec * 10 + (c - '0');
    }
    for (char c : ts.substr(dot + 1)) {
      if (c < '0' || c > '9') return bad("timestamp not a number");
      if (scale > 1) {
        scale /= 10;
        frac += (c - '0') * scale;
      }
    }
    r.event.timestamp = Timestamp{sec * 1'000'000'000 + frac};
  }
  std::string_view rest = line.substr(close + 1);
  while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  const size_t space = rest.find(' ');
  if (space == std::string_view::npos || space == 0) return bad("no interface");
  r.interface = std::string(rest.substr(0, space));
  rest = rest.substr(space + 1);
  while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\r' || rest.back() == '\n'))
    rest.remove_suffix(1);
  const size_t hash = rest.find('#');
  if (hash == std::string_view::npos) return bad("no '#'");
  const std::string_view id_text = rest.substr(0, hash);
  if (id_text.empty() || id_text.size() > 8 || (id_text.size() != 3 && id_text.size() != 8))
    return bad("identifier must have 3 or 8 hex digits");
  uint32_t id = 0;
  for (char c : id_text) {
    const int d = HexDigit(c);
    if (d < 0) return bad("identifier not hex");
    id = id << 4 | static_cast<uint32_t>(d);
  }
  if (id_text.size() == 8 && !(id & CAN_ERR_FLAG)) id |= CAN_EFF_FLAG;
  r.event.frame.can_id = id;
  std::string_view data = rest.substr(hash + 1);
  if (!data.empty() && data.front() == '#') return bad("CAN FD frames are not supported");
  if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    r.event.frame.can_id |= CAN_RTR_FLAG;
    return r;
  }
  if (data.size() % 2 || data.size() / 2 > CAN_MAX_DLEN) return bad("payload not 0..8 hex bytes");
  for (size_t i = 0; i < data.size(); i += 2) {
    const int hi = HexDigit(data[i]), lo = HexDigit(data[i + 1]);
    if (hi < 0 || lo < 0) return bad("payload not hex");
    r.event.frame.data[i / 2] = static_cast<uint8_t>(hi << 4 | lo);
  }
  r.event.frame.len = static_cast<uint8_t>(data.size() / 2);
  return r;
}

}  // namespace omninav::can
