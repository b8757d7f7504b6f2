// Human and script output of the omninav CLI, and its exit codes (see daemon/cli/main.cpp).
//
// Thread-safety: pure functions.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "daemon/server/protocol.h"
#include "drivers/base/status.h"

namespace omninav::cli {

struct Exit {
  static constexpr int kOk = 0;
  static constexpr int kRefused = 1;
  static constexpr int kUsage = 2;
  static constexpr int kNoDaemon = 3;
  static constexpr int kGoalNotReached = 4;
  static constexpr int kDenied = 5;
};

// Exit code for an error reply's code string.
int ExitForErrorCode(const std::string& code);

// Prints a reply (human or JSON) and returns the exit code.
int PrintReply(const nlohmann::json& reply, bool json_output, const std::string& what);
// Prints a transport failure (no socket, timeout) and returns kNoDaemon.
int ReportTransport(const Status& s);

// The status block shown by `omninav status` (and refreshed by --watch).
std::string FormatStatus(const nlohmann::json& status);
// Arrays of objects as aligned tables (nodes, edges); anything else as indented JSON.
std::string FormatResult(const nlohmann::json& result);

inline bool DecodeBase64(std::string_view text, std::string* bytes) {
  return protocol::DecodeBase64(text, bytes);
}

}  // namespace omninav::cli
