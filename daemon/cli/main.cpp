// omninav: the command-line client of omninavd.
//
//   omninav [--socket PATH] [--json] <command> [args]
//     status [--watch]                 state, substate, pose, goal, matches, score, progress
//     map start [--from NODE]          start (or extend from NODE) the map
//     node add [--name NAME]           create a node at the robot's position
//     map stop
//     localize
//     goto NODE [--wait] [--timeout S] drive to NODE (an id or a name)
//     drive --v MPS --w RADPS --for S  teleoperation; stops after S seconds or on any command
//     stop
//     nodes | edges | node show NODE
//     map export --dot FILE | --png FILE
//
// Exit codes (stable, for scripts):
//   0  done (goto --wait: the node was reached)
//   1  omninavd refused or failed the command (the error code is printed)
//   2  bad command line
//   3  cannot talk to omninavd (no socket, no reply, connection closed)
//   4  goto --wait: navigation ended without reaching the node (failed or cancelled)
//   5  permission denied by omninavd's user/group policy
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/cli/client.h"
#include "daemon/cli/format.h"

namespace {

using nlohmann::json;
using omninav::cli::Exit;

struct Options {
  std::string socket = omninav::DefaultClientSocketPath();
  bool json_output = false;
  std::vector<std::string> words;  // command words and their arguments, flags removed
  std::vector<std::pair<std::string, std::string>> flags;  // --name value (value "" for bool)
};

const char* kUsage =
    "usage: omninav [--socket PATH] [--json] <command>\n"
    "  status [--watch]                  state, pose, goal, matches, score, progress\n"
    "  map start [--from NODE]           start a map (or extend it from a known node)\n"
    "  node add [--name NAME]            create a node at the robot's position\n"
    "  map stop                          finish mapping\n"
    "  localize                          find which node the robot is at\n"
    "  goto NODE [--wait] [--timeout S]  drive to a node (id or name)\n"
    "  drive --v MPS --w RADPS --for S   teleoperate for S seconds\n"
    "  stop                              stop any motion or mission\n"
    "  nodes | edges | node show NODE    the map\n"
    "  map export --dot FILE | --png FILE\n"
    "exit codes: 0 ok, 1 refused/failed, 2 usage, 3 no daemon, 4 goal not reached, 5 denied\n";

int Usage(const std::string& why) {
  if (!why.empty()) std::fprintf(stderr, "omninav: %s\n", why.c_str());
  std::fputs(kUsage, stderr);
  return Exit::kUsage;
}

bool IsBoolFlag(const std::string& f) {
  return f == "--watch" || f == "--wait" || f == "--json";
}

const std::string* Flag(const Options& o, const std::string& name) {
  for (const auto& [k, v] : o.flags)
    if (k == name) return &v;
  return nullptr;
}

// Only the flags a command knows are accepted.
bool OnlyFlags(const Options& o, const std::vector<const char*>& allowed, std::string* bad) {
  for (const auto& [k, v] : o.flags) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) {
      *bad = k;
      return false;
    }
  }
  return true;
}

bool ParseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(*out);
}

json NodeArg(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("0123456789") == std::string::npos)
    return json(std::stoll(s));
  return json(s);
}

// Sends one command and prints its reply; returns the exit code.
int Simple(omninav::Client& c, const Options& o, const std::string& cmd, json fields) {
  auto r = c.Call(cmd, std::move(fields));
  if (!r) return omninav::cli::ReportTransport(r.status());
  return omninav::cli::PrintReply(*r, o.json_output, cmd);
}

int Status(omninav::Client& c, const Options& o) {
  const bool watch = Flag(o, "--watch") != nullptr;
  const bool tty = ::isatty(STDOUT_FILENO);
  for (;;) {
    auto r = c.Call("status");
    if (!r) return omninav::cli::ReportTransport(r.status());
    if (!(*r).value("ok", false)) return omninav::cli::PrintReply(*r, o.json_output, "status");
    if (o.json_output) {
      std::printf("%s\n", (*r)["result"].dump().c_str());
    } else {
      if (watch && tty) std::fputs("\033[H\033[2J", stdout);
      std::fputs(omninav::cli::FormatStatus((*r)["result"]).c_str(), stdout);
      if (watch && !tty) std::fputs("\n", stdout);
    }
    std::fflush(stdout);
    if (!watch) return Exit::kOk;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // a display refresh, not sync
  }
}

int Goto(omninav::Client& c, const Options& o) {
  if (o.words.size() != 2) return Usage("goto needs exactly one NODE");
  const bool wait = Flag(o, "--wait") != nullptr;
  double timeout_s = 3600;
  if (const std::string* t = Flag(o, "--timeout"); t && !ParseDouble(*t, &timeout_s))
    return Usage("--timeout needs seconds");
  auto r = c.Call("goto", {{"node", NodeArg(o.words[1])}});
  if (!r) return omninav::cli::ReportTransport(r.status());
  if (!wait || !(*r).value("ok", false)) return omninav::cli::PrintReply(*r, o.json_output, "goto");
  const uint64_t seq = (*r)["result"].value("goal_seq", uint64_t{0});
  if (!o.json_output) std::printf("%s\n", (*r)["result"].value("message", "").c_str());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::string last_phase;
  while (std::chrono::steady_clock::now() < deadline) {
    auto s = c.Call("status");
    if (!s) return omninav::cli::ReportTransport(s.status());
    if (!(*s).value("ok", false)) return omninav::cli::PrintReply(*s, o.json_output, "status");
    const json& st = (*s)["result"];
    const json& goal = st["goal"];
    const std::string phase = st.value("state", "") + "/" + st.value("substate", "");
    if (!o.json_output && phase != last_phase) {
      std::printf("  %s\n", phase.c_str());
      std::fflush(stdout);
      last_phase = phase;
    }
    if (goal.value("seq", uint64_t{0}) >= seq && goal.value("outcome", "") != "active") {
      const std::string outcome = goal.value("outcome", "");
      if (o.json_output)
        std::printf("%s\n", st.dump().c_str());
      else
        std::printf("goal %s: %s\n", goal["node"].dump().c_str(), outcome.c_str());
      return outcome == "reached" ? Exit::kOk : Exit::kGoalNotReached;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // polling the daemon
  }
  std::fprintf(stderr, "omninav: goto --wait timed out after %.0f s\n", timeout_s);
  return Exit::kGoalNotReached;
}

int Drive(omninav::Client& c, const Options& o) {
  double v, w, t;
  const std::string* fv = Flag(o, "--v");
  const std::string* fw = Flag(o, "--w");
  const std::string* ft = Flag(o, "--for");
  if (!fv || !fw || !ft) return Usage("drive needs --v MPS --w RADPS --for SECONDS");
  if (!ParseDouble(*fv, &v) || !ParseDouble(*fw, &w) || !ParseDouble(*ft, &t))
    return Usage("drive: --v, --w and --for take numbers");
  return Simple(c, o, "drive", {{"v_mps", v}, {"w_radps", w}, {"duration_s", t}});
}

int Export(omninav::Client& c, const Options& o) {
  const std::string* dot = Flag(o, "--dot");
  const std::string* png = Flag(o, "--png");
  if ((dot == nullptr) == (png == nullptr))
    return Usage("map export needs --dot FILE or --png FILE");
  auto r = c.Call("map_export", {{"format", dot ? "dot" : "png"}});
  if (!r) return omninav::cli::ReportTransport(r.status());
  if (!(*r).value("ok", false)) return omninav::cli::PrintReply(*r, o.json_output, "map export");
  const json& res = (*r)["result"];
  std::string bytes;
  if (dot) {
    bytes = res.value("dot", "");
  } else if (!omninav::cli::DecodeBase64(res.value("png_base64", ""), &bytes)) {
    std::fprintf(stderr, "omninav: omninavd sent a malformed PNG\n");
    return Exit::kNoDaemon;
  }
  const std::string& path = dot ? *dot : *png;
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "omninav: cannot write %s: %s\n", path.c_str(), std::strerror(errno));
    return Exit::kRefused;
  }
  if (o.json_output)
    std::printf("%s\n", json({{"path", path}, {"bytes", bytes.size()}}).dump().c_str());
  else
    std::printf("wrote %s (%zu bytes)\n", path.c_str(), bytes.size());
  return Exit::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h" || a == "--help" || a == "help") {
      std::fputs(kUsage, stdout);
      return Exit::kOk;
    }
    if (a.rfind("--", 0) == 0 && a.size() > 2) {
      std::string value;
      if (auto eq = a.find('='); eq != std::string::npos) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
      } else if (!IsBoolFlag(a)) {
        if (i + 1 >= argc) return Usage(a + " needs a value");
        value = argv[++i];
      }
      if (a == "--socket")
        o.socket = value;
      else if (a == "--json")
        o.json_output = true;
      else
        o.flags.emplace_back(a, value);
      continue;
    }
    o.words.push_back(a);
  }
  if (o.words.empty()) return Usage("");
  const std::string& w0 = o.words[0];
  const std::string w1 = o.words.size() > 1 ? o.words[1] : "";
  std::string bad;

  // Validate the command line fully before connecting.
  enum class Cmd {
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
    kExport
  } cmd;
  size_t words = 1;
  std::vector<const char*> flags;
  if (w0 == "status") {
    cmd = Cmd::kStatus;
    flags = {"--watch"};
  } else if (w0 == "map" && w1 == "start") {
    cmd = Cmd::kMapStart;
    words = 2;
    flags = {"--from"};
  } else if (w0 == "map" && w1 == "stop") {
    cmd = Cmd::kMapStop;
    words = 2;
  } else if (w0 == "map" && w1 == "export") {
    cmd = Cmd::kExport;
    words = 2;
    flags = {"--dot", "--png"};
  } else if (w0 == "node" && w1 == "add") {
    cmd = Cmd::kNodeAdd;
    words = 2;
    flags = {"--name"};
  } else if (w0 == "node" && w1 == "show") {
    cmd = Cmd::kNodeShow;
    words = 3;
  } else if (w0 == "localize")
    cmd = Cmd::kLocalize;
  else if (w0 == "goto") {
    cmd = Cmd::kGoto;
    words = 2;
    flags = {"--wait", "--timeout"};
  } else if (w0 == "drive") {
    cmd = Cmd::kDrive;
    flags = {"--v", "--w", "--for"};
  } else if (w0 == "stop")
    cmd = Cmd::kStop;
  else if (w0 == "nodes")
    cmd = Cmd::kNodes;
  else if (w0 == "edges")
    cmd = Cmd::kEdges;
  else
    return Usage("unknown command '" + w0 + (w1.empty() ? "" : " " + w1) + "'");
  if (o.words.size() != words) return Usage("wrong number of arguments for '" + w0 + "'");
  if (!OnlyFlags(o, flags, &bad)) return Usage("'" + w0 + "' does not take " + bad);

  auto client = omninav::Client::Connect(o.socket);
  if (!client) return omninav::cli::ReportTransport(client.status());
  omninav::Client& c = *client;

  switch (cmd) {
    case Cmd::kStatus:
      return Status(c, o);
    case Cmd::kMapStart: {
      json f = json::object();
      if (const std::string* from = Flag(o, "--from")) f["from"] = NodeArg(*from);
      return Simple(c, o, "map_start", f);
    }
    case Cmd::kMapStop:
      return Simple(c, o, "map_stop", json::object());
    case Cmd::kNodeAdd: {
      json f = json::object();
      if (const std::string* name = Flag(o, "--name")) f["name"] = *name;
      return Simple(c, o, "node_add", f);
    }
    case Cmd::kNodeShow:
      return Simple(c, o, "node_show", {{"node", NodeArg(o.words[2])}});
    case Cmd::kLocalize:
      return Simple(c, o, "localize", json::object());
    case Cmd::kGoto:
      return Goto(c, o);
    case Cmd::kDrive:
      return Drive(c, o);
    case Cmd::kStop:
      return Simple(c, o, "stop", json::object());
    case Cmd::kNodes:
      return Simple(c, o, "nodes", json::object());
    case Cmd::kEdges:
      return Simple(c, o, "edges", json::object());
    case Cmd::kExport:
      return Export(c, o);
  }
  return Exit::kUsage;
}
