#include "daemon/bench/args.h"

#include <cerrno>
#include <cstdlib>
#include <sstream>

namespace omninav::bench {

Result<Args> Args::Parse(const std::vector<std::string>& argv,
                         const std::set<std::string>& value_flags,
                         const std::set<std::string>& bool_flags) {
  Args a;
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s.rfind("--", 0) != 0) {
      a.positional_.push_back(s);
      continue;
    }
    std::string key = s.substr(2), value;
    bool inline_value = false;
    if (auto eq = key.find('='); eq != std::string::npos) {
      value = key.substr(eq + 1);
      key = key.substr(0, eq);
      inline_value = true;
    }
    if (bool_flags.count(key)) {
      if (inline_value) return Status::Invalid("--" + key + " takes no value");
      a.values_[key] = "1";
    } else if (value_flags.count(key)) {
      if (!inline_value) {
        if (i + 1 >= argv.size()) return Status::Invalid("--" + key + " needs a value");
        value = argv[++i];
      }
      a.values_[key] = value;
    } else {
      return Status::Invalid("unknown flag --" + key);
    }
  }
  return a;
}

std::string Args::str(const std::string& flag, const std::string& fallback) const {
  auto it = values_.find(flag);
  return it == values_.end() ? fallback : it->second;
}

Result<double> Args::num(const std::string& flag, double fallback) const {
  auto it = values_.find(flag);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(it->second.c_str(), &end);
  if (errno || end == it->second.c_str() || *end)
    return Status::Invalid("--" + flag + ": not a number: " + it->second);
  return v;
}

Result<long> Args::integer(const std::string& flag, long fallback) const {
  auto it = values_.find(flag);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (errno || end == it->second.c_str() || *end)
    return Status::Invalid("--" + flag + ": not an integer: " + it->second);
  return v;
}

Result<std::vector<double>> Args::list(const std::string& flag, size_t n,
                                       std::vector<double> fallback) const {
  auto it = values_.find(flag);
  if (it == values_.end()) return fallback;
  std::vector<double> out;
  std::stringstream ss(it->second);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(item.c_str(), &end);
    if (errno || end == item.c_str() || *end)
      return Status::Invalid("--" + flag + ": not a number: " + item);
    out.push_back(v);
  }
  if (out.size() != n)
    return Status::Invalid("--" + flag + ": expected " + std::to_string(n) +
                           " comma-separated numbers, got '" + it->second + "'");
  return out;
}

}  // namespace omninav::bench
