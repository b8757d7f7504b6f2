#include "daemon/cli/format.h"

#include <cstdio>
#include <vector>

namespace omninav::cli {
namespace {
using nlohmann::json;

std::string Scalar(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.3f", v.get<double>());
    return buf;
  }
  return v.dump();
}
}  // namespace

int ExitForErrorCode(const std::string& code) {
  if (code == "permission_denied") return Exit::kDenied;
  if (code == "shutting_down") return Exit::kNoDaemon;
  return Exit::kRefused;
}

int PrintReply(const json& reply, bool json_output, const std::string& what) {
  if (json_output) std::printf("%s\n", reply.dump().c_str());
  if (reply.value("ok", false)) {
    if (!json_output)
      std::fputs(FormatResult(reply.value("result", json::object())).c_str(), stdout);
    return Exit::kOk;
  }
  const json err = reply.value("error", json::object());
  const std::string code = err.value("code", "internal");
  if (!json_output)
    std::fprintf(stderr, "omninav: %s: %s (%s)\n", what.c_str(), err.value("message", "").c_str(),
                 code.c_str());
  return ExitForErrorCode(code);
}

int ReportTransport(const Status& s) {
  std::fprintf(stderr, "omninav: cannot talk to omninavd: %s\n", s.ToString().c_str());
  if (s.code() == ENOENT || s.code() == ECONNREFUSED)
    std::fprintf(stderr, "omninav: is omninavd running? (--socket PATH or $OMNINAV_SOCKET)\n");
  return Exit::kNoDaemon;
}

std::string FormatStatus(const json& s) {
  char buf[512];
  std::string out;
  const std::string sub = s.value("substate", "");
  std::snprintf(buf, sizeof(buf), "state     %s%s%s\n", s.value("state", "?").c_str(),
                sub.empty() ? "" : " / ", sub.c_str());
  out += buf;
  const json pose = s.value("pose", json::object());
  if (pose.value("valid", false)) {
    std::snprintf(buf, sizeof(buf), "pose      x %.3f m  y %.3f m  heading %.1f deg\n",
                  pose.value("x_m", 0.0), pose.value("y_m", 0.0),
                  pose.value("theta_rad", 0.0) * 57.29577951308232);
  } else {
    std::snprintf(buf, sizeof(buf), "pose      unknown (no odometry yet)\n");
  }
  out += buf;
  const json vel = s.value("velocity", json::object());
  std::snprintf(buf, sizeof(buf), "command   v %.2f m/s  w %.2f rad/s\n", vel.value("v_mps", 0.0),
                vel.value("w_radps", 0.0));
  out += buf;
  const json goal = s.value("goal", json::object());
  if (goal.value("node", -1) >= 0) {
    std::snprintf(buf, sizeof(buf), "goal      node %lld (%s), %d edges left, progress %.0f%%\n",
                  static_cast<long long>(goal.value("node", -1)), goal.value("outcome", "").c_str(),
                  s.value("route_edges_left", 0), 100.0 * s.value("progress", 0.0));
    out += buf;
  }
  if (s.value("node", -1) >= 0) {
    std::snprintf(buf, sizeof(buf), "node      %lld\n",
                  static_cast<long long>(s.value("node", -1)));
    out += buf;
  }
  const int matches = s.value("matches", -1);
  const double score = s.value("score", -1.0);
  if (matches >= 0 || score >= 0) {
    std::string m = matches >= 0 ? std::to_string(matches) : "-";
    std::snprintf(buf, sizeof(buf), "vision    matches %s  score %s\n", m.c_str(),
                  score >= 0 ? Scalar(json(score)).c_str() : "-");
    out += buf;
  }
  if (!s.value("reason", "").empty()) out += "reason    " + s.value("reason", "") + "\n";
  if (s.contains("truth")) {
    const json& t = s["truth"];
    std::snprintf(buf, sizeof(buf),
                  "truth     x %.3f m  y %.3f m  heading %.1f deg  collisions %d\n",
                  t.value("x_m", 0.0), t.value("y_m", 0.0),
                  t.value("theta_rad", 0.0) * 57.29577951308232, t.value("collisions", 0));
    out += buf;
  }
  const json ctl = s.value("control", json::object());
  std::snprintf(buf, sizeof(buf),
                "daemon    %s, t %.1f s, control %.0f Hz (realtime %s, %llu overruns)\n",
                s.value("mode", "?").c_str(), s.value("time_s", 0.0), ctl.value("rate_hz", 0.0),
                ctl.value("realtime", "?").c_str(),
                static_cast<unsigned long long>(ctl.value("overruns", uint64_t{0})));
  out += buf;
  return out;
}

std::string FormatResult(const json& result) {
  if (!result.is_object()) return result.dump(2) + "\n";
  std::string out;
  for (const auto& [key, value] : result.items()) {
    if (value.is_array() && !value.empty() && value[0].is_object()) {
      // A table: columns from the first row's keys.
      std::vector<std::string> cols;
      for (const auto& [k, v] : value[0].items())
        if (!v.is_structured()) cols.push_back(k);
      std::vector<size_t> width(cols.size());
      for (size_t c = 0; c < cols.size(); ++c) width[c] = cols[c].size();
      for (const auto& row : value)
        for (size_t c = 0; c < cols.size(); ++c)
          width[c] = std::max(width[c], Scalar(row.value(cols[c], json())).size());
      auto line = [&](auto cell) {
        std::string l;
        for (size_t c = 0; c < cols.size(); ++c) {
          std::string t = cell(c);
          l += t + std::string(width[c] - t.size() + 2, ' ');
        }
        while (!l.empty() && l.back() == ' ') l.pop_back();
        return l + "\n";
      };
      out += line([&](size_t c) { return cols[c]; });
      for (const auto& row : value)
        out += line([&](size_t c) { return Scalar(row.value(cols[c], json())); });
    } else if (value.is_structured()) {
      out += key + ": " + value.dump(2) + "\n";
    } else {
      out += key == "message" ? Scalar(value) + "\n" : key + ": " + Scalar(value) + "\n";
    }
  }
  return out;
}

}  // namespace omninav::cli
