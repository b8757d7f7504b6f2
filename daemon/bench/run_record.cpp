#include "daemon/bench/run_record.h"

#include <cerrno>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace omninav::roam {
namespace {

using nlohmann::json;

// Reads one JSON object strictly: every key it is asked for must be there with the right type
// (unless optional), and keys nobody asked for are errors — a typo must not pass as a default.
class Reader {
 public:
  Reader(const json& j, std::string path, std::string* error)
      : j_(j), path_(std::move(path)), error_(error) {
    if (!j_.is_object()) Fail(path_, "not an object");
  }
  ~Reader() = default;
  bool ok() const { return error_->empty(); }

  double Number(const char* key, bool optional = false, double fallback = 0) {
    const json* v = Get(key, optional);
    if (!v) return fallback;
    if (!v->is_number() || !std::isfinite(v->get<double>())) {
      Fail(Path(key), "not a finite number");
      return fallback;
    }
    return v->get<double>();
  }
  int64_t Integer(const char* key, int64_t lo, int64_t hi, bool optional = false) {
    const json* v = Get(key, optional);
    if (!v) return 0;
    if (!v->is_number_integer() || v->get<int64_t>() < lo || v->get<int64_t>() > hi) {
      Fail(Path(key), "not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return 0;
    }
    return v->get<int64_t>();
  }
  bool Bool(const char* key, bool optional = false) {
    const json* v = Get(key, optional);
    if (!v) return false;
    if (!v->is_boolean()) {
      Fail(Path(key), "not true or false");
      return false;
    }
    return v->get<bool>();
  }
  std::string String(const char* key, bool optional = false) {
    const json* v = Get(key, optional);
    if (!v) return "";
    if (!v->is_string()) {
      Fail(Path(key), "not a string");
      return "";
    }
    return v->get<std::string>();
  }
  const json* Array(const char* key) {
    const json* v = Get(key, false);
    if (v && !v->is_array()) {
      Fail(Path(key), "not an array");
      return nullptr;
    }
    return v;
  }
  // After the last field: anything not read is an unknown key.
  void Finish() {
    if (!ok() || !j_.is_object()) return;
    for (const auto& [k, v] : j_.items())
      if (!seen_.count(k)) return Fail(Path(k.c_str()), "unknown key");
  }
  std::string Path(const char* key) const { return path_.empty() ? key : path_ + "." + key; }
  void Fail(const std::string& where, const std::string& what) {
    if (error_->empty()) *error_ = where + ": " + what;
  }

 private:
  const json* Get(const char* key, bool optional) {
    seen_.insert(key);
    if (!ok() || !j_.is_object()) return nullptr;
    auto it = j_.find(key);
    if (it == j_.end()) {
      if (!optional) Fail(Path(key), "missing");
      return nullptr;
    }
    return &*it;
  }
  const json& j_;
  std::string path_;
  std::string* error_;
  std::set<std::string> seen_;
};

// [n0, n1, ...] with exactly `size` numbers, each finite.
bool Tuple(const json& v, size_t size, size_t numbers, const std::string& path,
           std::string* error) {
  if (!v.is_array() || v.size() != size) {
    *error = path + ": not an array of " + std::to_string(size);
    return false;
  }
  for (size_t i = 0; i < numbers; ++i)
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) {
      *error = path + "[" + std::to_string(i) + "]: not a finite number";
      return false;
    }
  return true;
}

}  // namespace

const RunNode* RunRecord::node(uint32_t id) const {
  for (const RunNode& n : nodes)
    if (n.id == id) return &n;
  return nullptr;
}

Result<RunRecord> ParseRunRecord(const std::string& text, const std::string& source) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status(EINVAL, source + ": not valid JSON");
  std::string error;
  RunRecord r;
  Reader top(j, "", &error);
  r.world = top.String("world");
  r.sim_seconds = top.Number("sim_seconds");
  constexpr int64_t kMaxId = 0xffffffffLL;
  if (const json* a = top.Array("nodes"))
    for (size_t i = 0; i < a->size() && error.empty(); ++i) {
      Reader n((*a)[i], "nodes[" + std::to_string(i) + "]", &error);
      RunNode node;
      node.id = static_cast<uint32_t>(n.Integer("id", 0, kMaxId));
      node.name = n.String("name");
      node.x_m = n.Number("x_m");
      node.y_m = n.Number("y_m");
      node.poor = n.Bool("poor");
      n.Finish();
      r.nodes.push_back(node);
    }
  if (const json* a = top.Array("edges"))
    for (size_t i = 0; i < a->size() && error.empty(); ++i) {
      const std::string path = "edges[" + std::to_string(i) + "]";
      const json& e = (*a)[i];
      if (!e.is_array() || e.size() != 2 || !e[0].is_number_unsigned() ||
          !e[1].is_number_unsigned() || e[0].get<uint64_t>() > kMaxId ||
          e[1].get<uint64_t>() > kMaxId) {
        error = path + ": not [from_id, to_id]";
        break;
      }
      r.edges.emplace_back(e[0].get<uint32_t>(), e[1].get<uint32_t>());
    }
  if (const json* a = top.Array("trajectory"))
    for (size_t i = 0; i < a->size() && error.empty(); ++i) {
      const std::string path = "trajectory[" + std::to_string(i) + "]";
      const json& p = (*a)[i];
      if (!Tuple(p, 4, 3, path, &error)) break;
      if (!p[3].is_number_integer() || p[3].get<int64_t>() < -1 || p[3].get<int64_t>() > 1000000) {
        error = path + "[3]: not a target index (-1 while teaching)";
        break;
      }
      r.trajectory.push_back(
          {p[0].get<double>(), p[1].get<double>(), p[2].get<double>(), p[3].get<int>()});
    }
  if (const json* a = top.Array("phases"))
    for (size_t i = 0; i < a->size() && error.empty(); ++i) {
      const std::string path = "phases[" + std::to_string(i) + "]";
      const json& p = (*a)[i];
      if (!Tuple(p, 2, 1, path, &error)) break;
      if (!p[1].is_string()) {
        error = path + "[1]: not a phase name";
        break;
      }
      r.phases.push_back({p[0].get<double>(), p[1].get<std::string>()});
    }
  if (const json* a = top.Array("targets"))
    for (size_t i = 0; i < a->size() && error.empty(); ++i) {
      Reader t((*a)[i], "targets[" + std::to_string(i) + "]", &error);
      RunTarget target;
      target.index = static_cast<int>(t.Integer("index", 0, 1000000));
      target.node = static_cast<uint32_t>(t.Integer("node", 0, kMaxId));
      target.reached = t.Bool("reached");
      target.error_cm = t.Number("error_cm");
      target.heading_deg = t.Number("heading_deg", true);
      target.start_s = t.Number("start_s");
      target.end_s = t.Number("end_s");
      target.light = t.String("light", true);
      target.outcome = t.String("outcome", true);
      target.relocalizations = static_cast<int>(t.Integer("relocalizations", 0, 1000000, true));
      t.Finish();
      r.targets.push_back(target);
    }
  top.Finish();
  if (!error.empty()) return Status(EINVAL, source + ": " + error);
  for (size_t i = 0; i < r.trajectory.size(); ++i)
    if (r.trajectory[i].target >= static_cast<int>(r.targets.size()))
      return Status(EINVAL, source + ": trajectory[" + std::to_string(i) +
                                "][3]: no such target (" + std::to_string(r.targets.size()) +
                                " targets)");
  return r;
}

Result<RunRecord> LoadRunRecord(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status(ENOENT, path + ": cannot open the run record");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseRunRecord(ss.str(), path);
}

std::string FormatRunRecord(const RunRecord& r) {
  json j;
  j["world"] = r.world;
  j["sim_seconds"] = r.sim_seconds;
  j["nodes"] = json::array();
  for (const RunNode& n : r.nodes)
    j["nodes"].push_back(
        {{"id", n.id}, {"name", n.name}, {"x_m", n.x_m}, {"y_m", n.y_m}, {"poor", n.poor}});
  j["edges"] = json::array();
  for (const auto& [a, b] : r.edges) j["edges"].push_back({a, b});
  j["trajectory"] = json::array();
  for (const RunPoint& p : r.trajectory) j["trajectory"].push_back({p.t_s, p.x_m, p.y_m, p.target});
  j["phases"] = json::array();
  for (const RunPhase& p : r.phases) j["phases"].push_back({p.t_s, p.phase});
  j["targets"] = json::array();
  for (const RunTarget& t : r.targets)
    j["targets"].push_back({{"index", t.index},
                            {"node", t.node},
                            {"reached", t.reached},
                            {"error_cm", t.error_cm},
                            {"heading_deg", t.heading_deg},
                            {"start_s", t.start_s},
                            {"end_s", t.end_s},
                            {"light", t.light},
                            {"outcome", t.outcome},
                            {"relocalizations", t.relocalizations}});
  return j.dump(1);
}

}  // namespace omninav::roam
