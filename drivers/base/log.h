// Logging to stderr with syslog priority prefixes ("<3>" ... "<7>") so journald keeps the levels.
// One write(2) per line, so lines from different threads never interleave.
//
// LogCounter makes "log once, count the rest": a bad CAN frame or a dropped camera frame is logged
// the first time and then only counted (and periodically summarised by its owner).
//
// Thread-safety: every function may be called from any thread.
#pragma once

#include <atomic>
#include <cstdint>

namespace omninav {

enum class LogLevel : int { kErr = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

void SetLogLevel(LogLevel max_level);  // default kInfo; -v sets kDebug
LogLevel GetLogLevel();
bool LogEnabled(LogLevel level);
void Log(LogLevel level, const char* component, const char* fmt, ...)
    __attribute__((format(printf, 3, 4)));

class LogCounter {
 public:
  // Returns true the first time (the caller logs), false afterwards; counts every call.
  bool first() { return count_.fetch_add(1, std::memory_order_relaxed) == 0; }
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }

 private:
  std::atomic<uint64_t> count_{0};
};

}  // namespace omninav

#define OMNI_LOG(level, component, ...)                                              \
  do {                                                                               \
    if (::omninav::LogEnabled(level)) ::omninav::Log(level, component, __VA_ARGS__); \
  } while (0)
#define OMNI_ERR(component, ...) OMNI_LOG(::omninav::LogLevel::kErr, component, __VA_ARGS__)
#define OMNI_WARN(component, ...) OMNI_LOG(::omninav::LogLevel::kWarning, component, __VA_ARGS__)
#define OMNI_NOTICE(component, ...) OMNI_LOG(::omninav::LogLevel::kNotice, component, __VA_ARGS__)
#define OMNI_INFO(component, ...) OMNI_LOG(::omninav::LogLevel::kInfo, component, __VA_ARGS__)
#define OMNI_DEBUG(component, ...) OMNI_LOG(::omninav::LogLevel::kDebug, component, __VA_ARGS__)
