// End-to-end tests of the omninavd process: started in a temp dir, talked to over its socket by
// the Client and by the omninav CLI, sd_notify messages captured on a datagram socket of our own
// (NOTIFY_SOCKET), socket activation through LISTEN_FDS, and a clean SIGTERM shutdown.
// Synchronisation is by events (READY=1 on the notify socket, replies, waitpid), never sleeps.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/cli/client.h"
#include "daemon/server/listen_socket.h"
#include "drivers/base/unique_fd.h"

namespace omninav {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

std::string BuildDir() {
  const char* d = std::getenv("OMNINAV_BUILD_DIR");
  return d ? d : OMNINAV_TEST_BUILD_DIR;
}
std::string SourceDir() {
  const char* d = std::getenv("OMNINAV_SOURCE_DIR");
  return d ? d : OMNINAV_TEST_SOURCE_DIR;
}

struct Proc {
  pid_t pid = -1;
  UniqueFd out;  // merged stdout+stderr
};

// fork/exec with extra environment; `listen_fd` >= 0 is passed as fd 3 with LISTEN_FDS=1.
Proc Spawn(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
           int listen_fd = -1) {
  int pipefd[2];
  EXPECT_EQ(::pipe2(pipefd, O_CLOEXEC), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(pipefd[1], 1);
    ::dup2(pipefd[1], 2);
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
  ::close(pipefd[1]);
  Proc p;
  p.pid = pid;
  p.out.reset(pipefd[0]);
  return p;
}

std::string ReadAll(int fd) {
  std::string s;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof(buf))) > 0) s.append(buf, static_cast<size_t>(n));
  return s;
}

int WaitExit(pid_t pid) {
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

class OmninavdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/omninavd-test-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    socket_ = dir_ + "/omninavd.sock";
    daemon_ = BuildDir() + "/bin/omninavd";
    cli_ = BuildDir() + "/bin/omninav";
    config_ = SourceDir() + "/etc/omninav-sim.toml";
  }
  void TearDown() override {
    if (proc_.pid > 0) {
      ::kill(proc_.pid, SIGKILL);
      WaitExit(proc_.pid);
    }
    std::string cmd = "rm -rf '" + dir_ + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  }

  // Starts omninavd and waits for READY=1.
  void StartDaemon(NotifySocket& notify, std::vector<std::string> extra = {},
                   std::map<std::string, std::string> env = {}, int listen_fd = -1) {
    std::vector<std::string> argv = {daemon_,
                                     "--config",
                                     config_,
                                     "--db",
                                     dir_ + "/map.db",
                                     "--world",
                                     SourceDir() + "/etc/worlds/small.json"};
    if (listen_fd < 0) {
      argv.push_back("--socket");
      argv.push_back(socket_);
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    env["NOTIFY_SOCKET"] = notify.path();
    proc_ = Spawn(argv, env, listen_fd);
    auto seen = notify.Until("READY=1");
    ASSERT_FALSE(seen.empty()) << "no sd_notify message; output:\n" << ReadAll(proc_.out.get());
    ASSERT_EQ(seen.back(), "READY=1");
  }

  int StopDaemon() {
    ::kill(proc_.pid, SIGTERM);
    const int rc = WaitExit(proc_.pid);
    proc_.pid = -1;
    return rc;
  }

  // Runs the CLI; returns {exit code, output}.
  std::pair<int, std::string> Cli(std::vector<std::string> args) {
    std::vector<std::string> argv = {cli_, "--socket", socket_};
    argv.insert(argv.end(), args.begin(), args.end());
    Proc p = Spawn(argv, {});
    std::string out = ReadAll(p.out.get());
    return {WaitExit(p.pid), out};
  }

  std::string dir_, socket_, daemon_, cli_, config_;
  Proc proc_;
};

TEST_F(OmninavdTest, StartsAnswersAndStopsCleanly) {
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify);
  struct stat st {};
  ASSERT_EQ(::stat(socket_.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);

  auto c = Client::Connect(socket_);
  ASSERT_TRUE(c.ok()) << c.status().message();
  auto s = c->Call("status");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ((*s)["ok"], true);
  const json& st_json = (*s)["result"];
  EXPECT_EQ(st_json["state"], "READY");
  EXPECT_EQ(st_json["mode"], "simulation");
  EXPECT_TRUE(st_json.contains("substate"));
  EXPECT_TRUE(st_json["pose"].contains("x_m"));

  // A malformed line does not break the connection.
  ASSERT_TRUE(c->SendRaw("{nope\n").ok());
  auto bad = c->ReadLine(std::chrono::seconds(10));
  ASSERT_TRUE(bad.ok());
  EXPECT_EQ(json::parse(*bad)["error"]["code"], "bad_json");

  // drive goes through the control thread's queue and comes back as a reply.
  auto d = c->Call("drive", {{"v_mps", 0.1}, {"w_radps", 0.0}, {"duration_s", 5.0}});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ((*d)["ok"], true) << d->dump();
  auto stop = c->Call("stop");
  ASSERT_TRUE(stop.ok());
  EXPECT_EQ((*stop)["ok"], true);
  // After the stop reply, the next snapshot has zero velocity.
  auto s2 = c->Call("status");
  ASSERT_TRUE(s2.ok());
  EXPECT_EQ((*s2)["result"]["velocity"]["v_mps"], 0.0);

  EXPECT_EQ(StopDaemon(), 0);
  auto rest = notify.Until("STOPPING=1");
  ASSERT_FALSE(rest.empty());
  EXPECT_EQ(rest.back(), "STOPPING=1");
  EXPECT_NE(::stat(socket_.c_str(), &st), 0) << "socket file left behind";
}

// The simulated drive train end to end: the CLI's drive goes through the control thread and the
// state machine to the real CiA 402 master, over the in-process CAN bus to the simulated drives,
// whose wheels move the plant; odometry comes back from the drives' TPDOs.
TEST_F(OmninavdTest, DriveMovesTheSimulatedRobotThroughCanopen) {
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify);
  auto c = Client::Connect(socket_);
  ASSERT_TRUE(c.ok());
  // Wait (in simulated time, by polling status) until the drives are enabled and odometry flows.
  json st;
  for (int i = 0; i < 2000; ++i) {
    auto s = c->Call("status");
    ASSERT_TRUE(s.ok());
    st = (*s)["result"];
    if (st["pose"]["valid"] == true && st["reason"] == "") break;
  }
  ASSERT_EQ(st["pose"]["valid"], true) << st.dump();
  const double t0 = st["time_s"];
  const double x0 = st["pose"]["x_m"];
  auto d = c->Call("drive", {{"v_mps", 0.2}, {"w_radps", 0.0}, {"duration_s", 2.0}});
  ASSERT_TRUE(d.ok());
  ASSERT_EQ((*d)["ok"], true) << d->dump();
  for (int i = 0; i < 20000; ++i) {
    auto s = c->Call("status");
    ASSERT_TRUE(s.ok());
    st = (*s)["result"];
    if (st["time_s"].get<double>() > t0 + 3.0) break;
  }
  const double dx = st["pose"]["x_m"].get<double>() - x0;
  // 2 s at 0.2 m/s with acceleration ramps: a bit under 0.4 m; the plant's truth agrees.
  EXPECT_GT(dx, 0.3) << st.dump();
  EXPECT_LT(dx, 0.45) << st.dump();
  EXPECT_EQ(st["velocity"]["v_mps"], 0.0);  // the drive ended by itself
  ASSERT_TRUE(st.contains("truth"));
  EXPECT_EQ(st["truth"]["collisions"], 0);
  EXPECT_EQ(StopDaemon(), 0);
}

TEST_F(OmninavdTest, SendsStatusAndWatchdogOnlyWhileTheLoopRuns) {
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify, {}, {{"WATCHDOG_USEC", "200000"}});
  // The watchdog ticks every 100 ms; we must see WATCHDOG=1 and a STATUS= line with the state.
  auto seen = notify.Until("WATCHDOG=1");
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), "WATCHDOG=1");
  bool status_seen = false;
  for (int i = 0; i < 50 && !status_seen; ++i) {
    const std::string m = notify.Next();
    status_seen = m.rfind("STATUS=READY", 0) == 0;
  }
  EXPECT_TRUE(status_seen);
  EXPECT_EQ(StopDaemon(), 0);
}

TEST_F(OmninavdTest, WatchdogForAnotherPidIsIgnored) {
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify, {}, {{"WATCHDOG_USEC", "200000"}, {"WATCHDOG_PID", "1"}});
  EXPECT_EQ(StopDaemon(), 0);
  for (std::string m = notify.Next(2000); !m.empty(); m = notify.Next(2000))
    EXPECT_NE(m, "WATCHDOG=1");
}

TEST_F(OmninavdTest, CliCommandsAndExitCodes) {
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify);
  auto [rc, out] = Cli({"status"});
  EXPECT_EQ(rc, 0) << out;
  EXPECT_THAT(out, HasSubstr("state     READY"));
  std::tie(rc, out) = Cli({"status", "--json"});
  EXPECT_EQ(rc, 0);
  auto j = json::parse(out);
  EXPECT_EQ(j["state"], "READY");
  EXPECT_TRUE(j.contains("substate"));
  EXPECT_TRUE(j.contains("pose"));
  std::tie(rc, out) = Cli({"drive", "--v", "0.1", "--w", "0", "--for", "1"});
  EXPECT_EQ(rc, 0) << out;
  std::tie(rc, out) = Cli({"drive", "--v", "3", "--w", "0", "--for", "1"});
  EXPECT_EQ(rc, 1) << out;  // above [nav] max_speed_mps: refused
  EXPECT_THAT(out, HasSubstr("bad_argument"));
  std::tie(rc, out) = Cli({"stop"});
  EXPECT_EQ(rc, 0) << out;
  std::tie(rc, out) = Cli({"drive", "--v", "0.1"});
  EXPECT_EQ(rc, 2) << out;  // usage
  std::tie(rc, out) = Cli({"fly"});
  EXPECT_EQ(rc, 2) << out;
  EXPECT_EQ(StopDaemon(), 0);
  std::tie(rc, out) = Cli({"status"});
  EXPECT_EQ(rc, 3) << out;  // no daemon
}

TEST_F(OmninavdTest, SocketActivation) {
  auto ls = BindListenSocket(socket_, 0660);
  ASSERT_TRUE(ls.ok()) << ls.status().message();
  // Make the fd blocking to check omninavd sets O_NONBLOCK itself.
  ::fcntl(ls->fd.get(), F_SETFL, ::fcntl(ls->fd.get(), F_GETFL) & ~O_NONBLOCK);
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify, {}, {}, ls->fd.get());
  auto c = Client::Connect(socket_);
  ASSERT_TRUE(c.ok());
  auto s = c->Call("ping");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ((*s)["result"]["pong"], true);
  EXPECT_EQ(StopDaemon(), 0);
  // The socket belongs to systemd (the .socket unit): omninavd must not unlink it.
  struct stat st {};
  EXPECT_EQ(::stat(socket_.c_str(), &st), 0);
}

TEST_F(OmninavdTest, BadConfigExitsWithCode3AndAMessage) {
  const std::string bad = dir_ + "/bad.toml";
  std::ofstream(bad) << "[daemon]\ncontrol_rate_hz = -5\nbogus = 1\n";
  Proc p = Spawn({daemon_, "--config", bad, "--socket", socket_}, {});
  const std::string out = ReadAll(p.out.get());
  EXPECT_EQ(WaitExit(p.pid), 3);
  EXPECT_THAT(out, HasSubstr("[daemon] control_rate_hz = -5"));
  EXPECT_THAT(out, HasSubstr("unknown key 'bogus'"));
}

TEST_F(OmninavdTest, SecondDaemonOnTheSameSocketIsRefused) {
  NotifySocket notify(dir_ + "/notify");
  StartDaemon(notify);
  Proc p = Spawn({daemon_, "--config", config_, "--socket", socket_, "--db", dir_ + "/x.db"}, {});
  const std::string out = ReadAll(p.out.get());
  EXPECT_EQ(WaitExit(p.pid), 4);
  EXPECT_THAT(out, HasSubstr("already listening"));
  EXPECT_EQ(StopDaemon(), 0);
}

TEST_F(OmninavdTest, UnknownFlagIsAUsageError) {
  Proc p = Spawn({daemon_, "--frobnicate"}, {});
  const std::string out = ReadAll(p.out.get());
  EXPECT_EQ(WaitExit(p.pid), 2);
  EXPECT_THAT(out, HasSubstr("unknown argument"));
}

}  // namespace
}  // namespace omninav
