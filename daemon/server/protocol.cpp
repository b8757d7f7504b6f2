#include "daemon/server/protocol.h"

#include <cmath>
#include <initializer_list>
#include <set>

namespace omninav::protocol {
namespace {

using nlohmann::json;

struct CommandSpec {
  const char* name;
  Command command;
  std::initializer_list<const char*> fields;  // allowed argument fields
};

const CommandSpec kCommands[] = {
    {"ping", Command::kPing, {}},
    {"status", Command::kStatus, {}},
    {"map_start", Command::kMapStart, {"from"}},
    {"node_add", Command::kNodeAdd, {"name"}},
    {"map_stop", Command::kMapStop, {}},
    {"localize", Command::kLocalize, {}},
    {"goto", Command::kGoto, {"node"}},
    {"drive", Command::kDrive, {"v_mps", "w_radps", "duration_s"}},
    {"stop", Command::kStop, {}},
    {"nodes", Command::kNodes, {}},
    {"edges", Command::kEdges, {}},
    {"node_show", Command::kNodeShow, {"node"}},
    {"map_export", Command::kMapExport, {"format"}},
};

// Dumps user-derived JSON without ever throwing (invalid UTF-8 is replaced).
std::string Dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

// Shortens user text quoted back in a message.
std::string Quote(const std::string& s) {
  return s.size() <= 40 ? "'" + s + "'" : "'" + s.substr(0, 40) + "...'";
}

Error Bad(const json& id, ErrorCode code, std::string msg) {
  return Error{id, code, std::move(msg)};
}

// A node: non-negative integer id or a non-empty name.
bool ReadNode(const json& v, NodeRef* out, std::string* why) {
  if (v.is_number_integer()) {
    const int64_t id = v.get<int64_t>();
    if (id < 0) {
      *why = "must be a node id >= 0 or a name";
      return false;
    }
    out->id = id;
    return true;
  }
  if (v.is_number_unsigned()) {
    *why = "node id out of range";
    return false;
  }
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    if (s.empty() || s.size() > kMaxNameBytes) {
      *why = "node name must have 1.." + std::to_string(kMaxNameBytes) + " bytes";
      return false;
    }
    out->name = s;
    return true;
  }
  *why = "must be a node id (integer) or a name (string)";
  return false;
}

bool ReadNumber(const json& v, double lo, double hi, double* out, std::string* why) {
  if (!v.is_number()) {
    *why = "must be a number";
    return false;
  }
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < lo || d > hi) {
    *why = "must be in [" + Dump(json(lo)) + ", " + Dump(json(hi)) + "]";
    return false;
  }
  *out = d;
  return true;
}

}  // namespace

const char* ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kBadJson:
      return "bad_json";
    case ErrorCode::kBadRequest:
      return "bad_request";
    case ErrorCode::kUnknownCommand:
      return "unknown_command";
    case ErrorCode::kBadArgument:
      return "bad_argument";
    case ErrorCode::kTooLarge:
      return "too_large";
    case ErrorCode::kBusy:
      return "busy";
    case ErrorCode::kNotAllowed:
      return "not_allowed";
    case ErrorCode::kNotFound:
      return "not_found";
    case ErrorCode::kUnavailable:
      return "unavailable";
    case ErrorCode::kFailed:
      return "failed";
    case ErrorCode::kShuttingDown:
      return "shutting_down";
    case ErrorCode::kPermissionDenied:
      return "permission_denied";
    case ErrorCode::kInternal:
      return "internal";
  }
  return "internal";
}

const char* CommandName(Command c) {
  for (const auto& spec : kCommands)
    if (spec.command == c) return spec.name;
  return "?";
}

std::variant<Request, Error> ParseRequest(std::string_view line) {
  json j = json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Bad(nullptr, ErrorCode::kBadJson, "request is not valid JSON");
  if (!j.is_object()) return Bad(nullptr, ErrorCode::kBadRequest, "request must be a JSON object");

  json id = nullptr;
  if (auto it = j.find("id"); it != j.end()) {
    if (!it->is_primitive())
      return Bad(nullptr, ErrorCode::kBadRequest, "\"id\" must be a number, string, bool or null");
    id = *it;
  }
  auto cmd_it = j.find("cmd");
  if (cmd_it == j.end() || !cmd_it->is_string())
    return Bad(id, ErrorCode::kBadRequest, "request needs a string field \"cmd\"");
  const auto& cmd = cmd_it->get_ref<const std::string&>();

  const CommandSpec* spec = nullptr;
  for (const auto& s : kCommands)
    if (cmd == s.name) spec = &s;
  if (!spec) return Bad(id, ErrorCode::kUnknownCommand, "unknown command " + Quote(cmd));

  for (const auto& [key, value] : j.items()) {
    (void)value;
    if (key == "id" || key == "cmd") continue;
    bool known = false;
    for (const char* f : spec->fields) known = known || key == f;
    if (!known)
      return Bad(id, ErrorCode::kBadArgument,
                 std::string(spec->name) + ": unknown field " + Quote(key));
  }

  Request r;
  r.id = id;
  r.command = spec->command;
  std::string why;
  auto field = [&](const char* name) -> const json* {
    auto it = j.find(name);
    return it == j.end() ? nullptr : &*it;
  };
  auto arg_error = [&](const char* name, const std::string& what) {
    return Bad(id, ErrorCode::kBadArgument, std::string(spec->name) + ": " + name + " " + what);
  };

  switch (spec->command) {
    case Command::kMapStart:
      if (const json* f = field("from"); f && !f->is_null() && !ReadNode(*f, &r.node, &why))
        return arg_error("from", why);
      break;
    case Command::kNodeAdd:
      if (const json* f = field("name"); f && !f->is_null()) {
        if (!f->is_string()) return arg_error("name", "must be a string");
        r.name = f->get<std::string>();
        if (r.name.size() > kMaxNameBytes)
          return arg_error("name", "must have at most " + std::to_string(kMaxNameBytes) + " bytes");
        if (!r.name.empty() && r.name.find_first_not_of("0123456789") == std::string::npos)
          return arg_error("name", "must not be all digits (it would read as a node id)");
      }
      break;
    case Command::kGoto:
    case Command::kNodeShow: {
      const json* f = field("node");
      if (!f) return arg_error("node", "is required");
      if (!ReadNode(*f, &r.node, &why)) return arg_error("node", why);
      break;
    }
    case Command::kDrive: {
      const json* v = field("v_mps");
      const json* w = field("w_radps");
      const json* d = field("duration_s");
      if (!v || !w || !d)
        return Bad(id, ErrorCode::kBadArgument,
                   "drive: v_mps, w_radps and duration_s are required");
      if (!ReadNumber(*v, -kMaxAbsSpeedMps, kMaxAbsSpeedMps, &r.v_mps, &why))
        return arg_error("v_mps", why);
      if (!ReadNumber(*w, -kMaxAbsTurnRadps, kMaxAbsTurnRadps, &r.w_radps, &why))
        return arg_error("w_radps", why);
      if (!ReadNumber(*d, 0.0, kMaxDriveSeconds, &r.duration_s, &why))
        return arg_error("duration_s", why);
      break;
    }
    case Command::kMapExport: {
      const json* f = field("format");
      if (!f || !f->is_string()) return arg_error("format", "must be \"dot\" or \"png\"");
      const auto& s = f->get_ref<const std::string&>();
      if (s == "dot") {
        r.format = Request::Format::kDot;
      } else if (s == "png") {
        r.format = Request::Format::kPng;
      } else {
        return arg_error("format", "must be \"dot\" or \"png\"");
      }
      break;
    }
    default:
      break;
  }
  return r;
}

std::string FormatOk(const json& id, const json& result) {
  json j = {{"id", id}, {"ok", true}, {"result", result}};
  return Dump(j);
}

std::string FormatError(const json& id, ErrorCode code, std::string_view message) {
  json j = {{"id", id},
            {"ok", false},
            {"error", {{"code", ErrorCodeName(code)}, {"message", std::string(message)}}}};
  return Dump(j);
}

namespace {
constexpr char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
}  // namespace

std::string EncodeBase64(std::string_view in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint32_t{static_cast<uint8_t>(in[i])} << 16) |
                       (uint32_t{static_cast<uint8_t>(in[i + 1])} << 8) |
                       static_cast<uint8_t>(in[i + 2]);
    for (int k = 3; k >= 0; --k) out.push_back(kB64[(v >> (6 * k)) & 63]);
  }
  if (i < in.size()) {
    uint32_t v = uint32_t{static_cast<uint8_t>(in[i])} << 16;
    if (i + 1 < in.size()) v |= uint32_t{static_cast<uint8_t>(in[i + 1])} << 8;
    out.push_back(kB64[(v >> 18) & 63]);
    out.push_back(kB64[(v >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kB64[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

bool DecodeBase64(std::string_view in, std::string* out) {
  out->clear();
  if (in.size() % 4 != 0) return false;
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  for (size_t i = 0; i < in.size(); i += 4) {
    const bool last = i + 4 == in.size();
    const int pad = last ? (in[i + 3] == '=') + (in[i + 2] == '=') : 0;
    if (pad == 1 && in[i + 2] == '=') return false;
    uint32_t v = 0;
    for (size_t k = 0; k < 4; ++k) {
      const int d = (k >= 4u - static_cast<size_t>(pad)) ? 0 : val(in[i + k]);
      if (d < 0) return false;
      v = (v << 6) | static_cast<uint32_t>(d);
    }
    out->push_back(static_cast<char>((v >> 16) & 0xFF));
    if (pad < 2) out->push_back(static_cast<char>((v >> 8) & 0xFF));
    if (pad < 1) out->push_back(static_cast<char>(v & 0xFF));
  }
  return true;
}

std::string FormatRequest(const json& id, Command cmd, json fields) {
  json j = fields.is_object() ? std::move(fields) : json::object();
  if (!id.is_null()) j["id"] = id;
  j["cmd"] = CommandName(cmd);
  return Dump(j);
}

}  // namespace omninav::protocol
