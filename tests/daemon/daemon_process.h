// Helpers for tests that run omninavd as a process: build/source dirs, fork/exec with the output
// captured, and a datagram socket that receives its sd_notify messages. No sleeps: waits are
// poll() with timeouts.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <map>
#include <string>
#include <vector>

#include "drivers/base/unique_fd.h"

namespace omninav::daemon_test {

inline std::string BuildDir() {
  const char* d = std::getenv("OMNINAV_BUILD_DIR");
  return d ? d : OMNINAV_TEST_BUILD_DIR;
}
inline std::string SourceDir() {
  const char* d = std::getenv("OMNINAV_SOURCE_DIR");
  return d ? d : OMNINAV_TEST_SOURCE_DIR;
}

struct Proc {
  pid_t pid = -1;
  UniqueFd out;  // merged stdout+stderr
};

// fork/exec with extra environment; `listen_fd` >= 0 is passed as fd 3 with LISTEN_FDS=1.
// With `log_path` the output goes to that file (appended) and `out` reads it from its start: a
// long-running daemon then never blocks on a full pipe nobody reads, and a failing test can
// print what the daemon said. Without it, `out` is a pipe (read it, or keep the output short).
inline Proc Spawn(const std::vector<std::string>& argv,
                  const std::map<std::string, std::string>& env, int listen_fd = -1,
                  const std::string& log_path = "") {
  int out_fds[2] = {-1, -1};  // {read end, the child's stdout/stderr}: a pipe or the log file
  if (log_path.empty()) {
    EXPECT_EQ(::pipe2(out_fds, O_CLOEXEC), 0);
  } else {
    out_fds[1] = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    out_fds[0] = ::open(log_path.c_str(), O_RDONLY | O_CLOEXEC);
    EXPECT_GE(out_fds[0], 0) << log_path;
    EXPECT_GE(out_fds[1], 0) << log_path;
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out_fds[1], 1);
    ::dup2(out_fds[1], 2);
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    if (listen_fd >= 0) {
      if (listen_fd == 3) {
        ::fcntl(3, F_SETFD, 0);  // dup2 onto itself would keep FD_CLOEXEC
      } else {
        ::dup2(listen_fd, 3);  // dup2 clears FD_CLOEXEC on the new fd
      }
      ::setenv("LISTEN_FDS", "1", 1);
      ::setenv("LISTEN_PID", std::to_string(::getpid()).c_str(), 1);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(out_fds[1]);
  Proc p;
  p.pid = pid;
  p.out.reset(out_fds[0]);
  return p;
}

inline std::string ReadAll(int fd) {
  std::string s;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof(buf))) > 0) s.append(buf, static_cast<size_t>(n));
  return s;
}

inline int WaitExit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof(a.sun_path), "%s", path.c_str());
    EXPECT_EQ(::bind(fd_.get(), reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  }
  // Next datagram, or "" after `timeout_ms`.
  std::string Next(int timeout_ms = 20000) {
    pollfd p{fd_.get(), POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return "";
    char buf[4096];
    const ssize_t n = ::recv(fd_.get(), buf, sizeof(buf), 0);
    return n > 0 ? std::string(buf, static_cast<size_t>(n)) : "";
  }
  // Reads until a message equal to (or starting with) `want`; returns everything seen.
  std::vector<std::string> Until(const std::string& want, int timeout_ms = 20000) {
    std::vector<std::string> seen;
    for (;;) {
      std::string m = Next(timeout_ms);
      if (m.empty()) return seen;
      seen.push_back(m);
      if (m.rfind(want, 0) == 0) return seen;
    }
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  UniqueFd fd_;
};

}  // namespace omninav::daemon_test
