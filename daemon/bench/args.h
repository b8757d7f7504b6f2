// Flag parsing for omninav-bench subcommands: `--key value`, `--key=value` and bare `--flag`.
// Unknown flags and malformed values are errors with a message; nothing is silently ignored.
//
// Thread-safety: plain value.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "drivers/base/status.h"

namespace omninav::bench {

class Args {
 public:
  // `value_flags` take a value, `bool_flags` do not. Positional arguments are kept in order.
  static Result<Args> Parse(const std::vector<std::string>& argv,
                            const std::set<std::string>& value_flags,
                            const std::set<std::string>& bool_flags = {});

  bool has(const std::string& flag) const { return values_.count(flag) > 0; }
  std::string str(const std::string& flag, const std::string& fallback = "") const;
  Result<double> num(const std::string& flag, double fallback) const;
  Result<long> integer(const std::string& flag, long fallback) const;
  // "a,b[,c...]" with exactly `n` numbers.
  Result<std::vector<double>> list(const std::string& flag, size_t n,
                                   std::vector<double> fallback) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

}  // namespace omninav::bench
