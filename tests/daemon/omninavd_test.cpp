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
#include "tests/daemon/daemon_process.h"

namespace omninav {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

using namespace daemon_test;  // NOLINT: the helpers are this file's vocabulary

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
