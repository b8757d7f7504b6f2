// The omninavd wire protocol: one JSON object per line, over a Unix stream socket.
//
//   request:  {"id": 7, "cmd": "goto", "node": 3}
//   reply:    {"id": 7, "ok": true, "result": {...}}
//             {"id": 7, "ok": false, "error": {"code": "not_found", "message": "no node 3"}}
//
// "id" is optional and echoed verbatim (any JSON scalar); requests on one connection are answered
// in order. Arguments are flat fields next to "cmd"; unknown fields are errors (a typo must not be
// silently ignored when it moves a robot). Error codes are stable strings (ErrorCodeName) that
// scripts may match; messages are for humans and may change.
//
// Commands and their fields:
//   status                                  -> state, substate, pose, ... (see daemon/runtime)
//   map_start   [from: node]                -> start or extend the map (from a known node)
//   node_add    [name: string]              -> create a node at the robot's position
//   map_stop
//   localize
//   goto        node: node                  -> plan and drive to a node
//   drive       v_mps, w_radps, duration_s  -> teleoperation; stops after duration_s or any command
//   stop
//   nodes | edges
//   node_show   node: node
//   map_export  format: "dot" | "png"       -> result.dot (text) or result.png_base64
//   ping                                    -> {"pong": true}
// A "node" is an integer id or a name string.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <variant>

namespace omninav::protocol {

enum class ErrorCode {
  kBadJson,           // the line is not JSON
  kBadRequest,        // JSON, but not an object with a string "cmd"
  kUnknownCommand,    // "cmd" names no command
  kBadArgument,       // missing, unknown, mistyped or out-of-range field
  kTooLarge,          // the line exceeded the size limit (it was discarded)
  kBusy,              // the control thread's queue is full; retry
  kNotAllowed,        // not possible in the current state (e.g. goto while mapping)
  kNotFound,          // no such node
  kUnavailable,       // the daemon lacks the module or hardware for this
  kFailed,            // accepted but did not succeed (e.g. localization ambiguous)
  kShuttingDown,      // the daemon is stopping
  kPermissionDenied,  // peer not allowed by the uid/gid policy (the connection is closed)
  kInternal,
};
const char* ErrorCodeName(ErrorCode code);

enum class Command {
  kPing,
  kStatus,
  kMapStart,
  kNodeAdd,
  kMapStop,
  kLocalize,
  kGoto,
  kDrive,
  kStop,
  kNodes,
  kEdges,
  kNodeShow,
  kMapExport,
};
const char* CommandName(Command c);

// A node named by id (id >= 0) or by name (id < 0, name non-empty).
struct NodeRef {
  int64_t id = -1;
  std::string name;
  bool valid() const { return id >= 0 || !name.empty(); }
};

struct Request {
  nlohmann::json id;  // null when absent
  Command command = Command::kPing;
  NodeRef node;                                   // map_start (from, optional), goto, node_show
  std::string name;                               // node_add (optional)
  double v_mps = 0, w_radps = 0, duration_s = 0;  // drive
  enum class Format { kDot, kPng } format = Format::kDot;  // map_export
};

struct Error {
  nlohmann::json id;
  ErrorCode code = ErrorCode::kInternal;
  std::string message;
};

// Bounds enforced by the parser (the daemon applies the configured, tighter speed limits).
inline constexpr double kMaxAbsSpeedMps = 5.0;
inline constexpr double kMaxAbsTurnRadps = 10.0;
inline constexpr double kMaxDriveSeconds = 600.0;
inline constexpr size_t kMaxNameBytes = 63;

// Parses one line (without its newline). Never throws.
std::variant<Request, Error> ParseRequest(std::string_view line);

std::string FormatOk(const nlohmann::json& id, const nlohmann::json& result);
std::string FormatError(const nlohmann::json& id, ErrorCode code, std::string_view message);
inline std::string FormatError(const Error& e) {
  return FormatError(e.id, e.code, e.message);
}

// map_export's PNG travels as base64 inside the JSON reply.
std::string EncodeBase64(std::string_view bytes);
bool DecodeBase64(std::string_view text, std::string* bytes);  // false on malformed input

// Builds a request line (used by the CLI and tests).
std::string FormatRequest(const nlohmann::json& id, Command cmd, nlohmann::json fields = {});

}  // namespace omninav::protocol
