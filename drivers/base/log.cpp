#include "drivers/base/log.h"

#include <unistd.h>

#include <cstdarg>
#include <cstdio>

namespace omninav {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};
}

void SetLogLevel(LogLevel max_level) {
  g_level.store(static_cast<int>(max_level));
}
LogLevel GetLogLevel() {
  return static_cast<LogLevel>(g_level.load());
}
bool LogEnabled(LogLevel level) {
  return static_cast<int>(level) <= g_level.load(std::memory_order_relaxed);
}

void Log(LogLevel level, const char* component, const char* fmt, ...) {
  char line[1024];
  int n = std::snprintf(line, sizeof(line), "<%d>%s: ", static_cast<int>(level), component);
  if (n < 0) return;
  if (static_cast<size_t>(n) < sizeof(line)) {
    va_list ap;
    va_start(ap, fmt);
    const int m = std::vsnprintf(line + n, sizeof(line) - static_cast<size_t>(n), fmt, ap);
    va_end(ap);
    if (m > 0) n += m;
  }
  if (static_cast<size_t>(n) >= sizeof(line) - 1) n = sizeof(line) - 2;  // truncated
  line[n++] = '\n';
  // A short or failed write to stderr has nowhere better to be reported.
  [[maybe_unused]] ssize_t w = ::write(STDERR_FILENO, line, static_cast<size_t>(n));
}

}  // namespace omninav
