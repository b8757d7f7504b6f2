// omninavd in robot mode on real kernel drivers (label hil_guest: inside the HIL VM): the
// SocketCAN drive thread on vcan0 against two omninav-simdrive processes, driven through the
// omninav CLI, then killed with SIGKILL while moving — issue 7's fault "the daemon killed with
// kill -9 while moving": the drives must stop on their own (heartbeat consumer timeout).
//
// Real time in an emulated VM: every wait is a bounded poll of the simdrives' status files or of
// the daemon's socket, with limits far above what a step needs.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/cli/client.h"
#include "drivers/base/clock.h"
#include "tests/daemon/daemon_process.h"

namespace omninav {
namespace {

using namespace daemon_test;  // NOLINT
using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr double kConsumerTimeoutS = 1.0;  // drive_heartbeat_timeout_ms in omninavd_hil.toml

// A child process whose stdout+stderr go to a file (no pipe to fill up).
struct Child {
  pid_t pid = -1;
  Child() = default;
  Child(const std::vector<std::string>& argv, const std::string& log) {
    pid = ::fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
  }
  Child(Child&& o) noexcept : pid(o.pid) { o.pid = -1; }
  Child& operator=(Child&& o) noexcept {
    std::swap(pid, o.pid);
    return *this;
  }
  ~Child() { Stop(SIGTERM); }
  int Stop(int sig) {
    if (pid <= 0) return -1;
    ::kill(pid, sig);
    const int rc = WaitExit(pid);
    pid = -1;
    return rc;
  }
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The simdrive's one-line JSON status (rewritten atomically); null if not there (yet).
json DriveStatus(const std::string& path) {
  json j = json::parse(Slurp(path), nullptr, false);
  return j.is_discarded() ? json() : j;
}

// Polls `done` every 20 ms for at most `limit`.
bool PollUntil(Duration limit, const std::function<bool()>& done) {
  MonotonicClock clock;
  const Timestamp end = clock.now() + limit;
  while (clock.now() < end) {
    if (done()) return true;
    clock.sleep_until(clock.now() + milliseconds(20));
  }
  return done();
}

class OmninavdHil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::system("ip link show vcan0 >/dev/null 2>&1") != 0) {
      ASSERT_EQ(std::system("ip link add dev vcan0 type vcan && ip link set vcan0 up"), 0)
          << "no vcan0 and cannot create it: is this the HIL VM?";
    }
    // Status files and the socket on the guest's tmpfs (the 9p build export is slow); logs in
    // the build folder, which survives the VM.
    char tmpl[] = "/tmp/omninavd-hil-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    logs_ = BuildDir() + "/hil";
    ::mkdir(logs_.c_str(), 0755);
    socket_ = dir_ + "/omninavd.sock";
  }
  void TearDown() override {
    daemon_.Stop(SIGKILL);
    camera_.Stop(SIGKILL);
    for (auto& d : drives_) d.Stop(SIGTERM);
    const std::string cmd = "rm -rf '" + dir_ + "'";
    (void)std::system(cmd.c_str());
  }

  std::string StatusFile(int node) const {
    return dir_ + "/simdrive-" + std::to_string(node) + ".json";
  }
  void StartDrives() {
    for (int node : {1, 2}) {
      drives_.emplace_back(
          std::vector<std::string>{BuildDir() + "/bin/omninav-simdrive", "--bus", "vcan0", "--node",
                                   std::to_string(node), "--status-file", StatusFile(node),
                                   "--report-ms", "20"},
          logs_ + "/omninavd-hil-simdrive-" + std::to_string(node) + ".log");
    }
    ASSERT_TRUE(PollUntil(seconds(30), [&] {
      return !DriveStatus(StatusFile(1)).is_null() && !DriveStatus(StatusFile(2)).is_null();
    })) << "the simdrives wrote no status";
  }
  // The simulated omni camera on the v4l2loopback node /dev/video10, the robot at the small
  // world's start pose, with the calibration omninavd uses.
  // `outputs`: the devices to write (omni by default) and the pose.
  void StartCamera(std::vector<std::string> outputs = {"--device", "/dev/video10"}) {
    const std::string log = logs_ + "/omninavd-hil-simcam.log";
    std::vector<std::string> argv = {BuildDir() + "/bin/omninav-simcam",
                                     "--world",
                                     SourceDir() + "/etc/worlds/small.json",
                                     "--config",
                                     Config(),
                                     "--fps",
                                     "1"};
    argv.insert(argv.end(), outputs.begin(), outputs.end());
    camera_ = Child(argv, log);
    ASSERT_TRUE(PollUntil(seconds(60), [&] { return Slurp(log).find("fps") != std::string::npos; }))
        << "omninav-simcam did not start: " << Slurp(log);
  }
  std::string Config() const { return SourceDir() + "/tests/daemon/" + config_name_; }
  // Figures for the README / issue 7, kept in the build folder (the guest's stdout is not).
  void Figure(const std::string& what, double value_s) {
    char line[256];
    std::snprintf(line, sizeof(line), "%s: %.2f s", what.c_str(), value_s);
    std::printf("omninavd_hil: %s\n", line);
    std::ofstream(logs_ + "/omninavd-hil-figures.txt", std::ios::app) << line << "\n";
  }
  // The CLI command must succeed.
  void CliOk(std::vector<std::string> args) {
    auto [rc, out] = Cli(args);
    ASSERT_EQ(rc, 0) << out;
  }
  // map_start / node_add: the reply waits for the vision thread's next frame, which the
  // emulated CPU takes seconds to process (more than the CLI's 10 s reply timeout at worst), so
  // these go through the same socket protocol with a longer wait.
  void Teach(const std::string& cmd, json fields = json::object()) {
    auto c = Client::Connect(socket_);
    ASSERT_TRUE(c.ok()) << c.status().message();
    auto r = c->Call(cmd, std::move(fields), seconds(120));
    ASSERT_TRUE(r.ok()) << cmd << ": " << r.status().message();
    ASSERT_EQ((*r)["ok"], true) << r->dump();
    ASSERT_GE((*r)["result"]["node"].get<int>(), 1) << r->dump();
  }
  json Nodes() {
    auto [rc, out] = Cli({"--json", "nodes"});
    json j = json::parse(out, nullptr, false);
    return rc == 0 && !j.is_discarded() ? j["result"] : json();
  }
  void StartDaemon(const std::string& log_name = "omninavd-hil.log") {
    daemon_ = Child({BuildDir() + "/bin/omninavd", "--config", Config(), "--socket", socket_,
                     "--db", dir_ + "/map.db"},
                    logs_ + "/" + log_name);
    ASSERT_TRUE(PollUntil(seconds(60), [&] { return Status().is_object(); }))
        << "omninavd never answered status; log:\n"
        << Slurp(logs_ + "/" + log_name);
  }
  // `omninav status --json` through the CLI, as a user would; null on failure.
  json Status() {
    Proc p = Spawn({BuildDir() + "/bin/omninav", "--socket", socket_, "status", "--json"}, {});
    const std::string out = ReadAll(p.out.get());
    if (WaitExit(p.pid) != 0) return json();
    json j = json::parse(out, nullptr, false);
    return j.is_discarded() ? json() : j;
  }
  std::pair<int, std::string> Cli(std::vector<std::string> args) {
    std::vector<std::string> argv = {BuildDir() + "/bin/omninav", "--socket", socket_};
    argv.insert(argv.end(), args.begin(), args.end());
    Proc p = Spawn(argv, {});
    std::string out = ReadAll(p.out.get());
    return {WaitExit(p.pid), out};
  }

  std::string dir_, logs_, socket_, config_name_ = "omninavd_hil.toml";
  std::vector<Child> drives_;
  Child daemon_, camera_;
};

TEST_F(OmninavdHil, DrivesOnVcan0ThroughTheCliAndStopOnTheirOwnAfterKill9) {
  ::unlink((logs_ + "/omninavd-hil-figures.txt").c_str());
  ASSERT_NO_FATAL_FAILURE(StartCamera());
  ASSERT_NO_FATAL_FAILURE(StartDrives());
  ASSERT_NO_FATAL_FAILURE(StartDaemon());

  // Bring-up: omninavd's CAN thread configures and enables both drives.
  json st;
  ASSERT_TRUE(PollUntil(seconds(90),
                        [&] {
                          st = Status();
                          return st.is_object() && st["drives"]["operational"] == true;
                        }))
      << "drives never operational; status: " << st.dump() << "\nlog:\n"
      << Slurp(logs_ + "/omninavd-hil.log");
  EXPECT_EQ(st["mode"], "robot");
  EXPECT_EQ(st["drives"]["left"]["power"], "operation-enabled") << st.dump();
  EXPECT_EQ(st["drives"]["right"]["power"], "operation-enabled") << st.dump();
  for (int node : {1, 2}) EXPECT_EQ(DriveStatus(StatusFile(node))["power"], "operation-enabled");
  const double x0 = st["pose"]["x_m"].get<double>();

  // The omni camera: V4l2Camera on /dev/video10 feeds the vision thread.
  ASSERT_TRUE(PollUntil(seconds(90),
                        [&] {
                          st = Status();
                          return st.is_object() && st["camera"]["frames"].get<int>() >= 2 &&
                                 st["camera"]["stale"] == false;
                        }))
      << "no camera frames: " << st.dump();
  // Teaching in robot mode: map start stores the first node from the camera's view.
  ASSERT_NO_FATAL_FAILURE(Teach("map_start"));

  // Teleoperation forward: the left wheel's counter counts up, the mirrored right one down.
  ASSERT_NO_FATAL_FAILURE(CliOk({"drive", "--v", "0.2", "--w", "0", "--for", "30"}));
  json left, right;
  ASSERT_TRUE(PollUntil(seconds(30),
                        [&] {
                          left = DriveStatus(StatusFile(1));
                          right = DriveStatus(StatusFile(2));
                          return left.is_object() && right.is_object() &&
                                 left["velocity_counts_per_s"].get<double>() > 1000 &&
                                 right["velocity_counts_per_s"].get<double>() < -1000;
                        }))
      << "wheels not turning forward: " << left.dump() << " " << right.dump();
  // Odometry (the drives' TPDO2 positions through the master) advances in status.
  ASSERT_TRUE(PollUntil(seconds(30),
                        [&] {
                          st = Status();
                          return st.is_object() && st["pose"]["x_m"].get<double>() > x0 + 0.10;
                        }))
      << "odometry did not advance: " << st.dump();
  EXPECT_NEAR(st["pose"]["y_m"].get<double>(), 0.0, 0.05);
  EXPECT_GT(st["velocity"]["v_mps"].get<double>(), 0.1);
  ASSERT_NO_FATAL_FAILURE(Teach("node_add", {{"name", "hil-b"}}));
  json nodes = Nodes();
  ASSERT_EQ(nodes["count"], 2) << nodes.dump();
  for (const json& n : nodes["nodes"]) EXPECT_GT(n["features"].get<int>(), 20) << n.dump();
  EXPECT_GT(nodes["nodes"][1]["x_m"].get<double>(), nodes["nodes"][0]["x_m"].get<double>());

  // The camera gone for 2 s (its writer stopped): no new frames reach the vision thread (after
  // the one in flight); when the writer resumes, frames come back and a node can be added again.
  MonotonicClock clock;
  ::kill(camera_.pid, SIGSTOP);
  const Timestamp gone = clock.now();
  uint64_t frames_gone = 0;
  ASSERT_TRUE(PollUntil(seconds(60), [&] {
    st = Status();
    if (!st.is_object()) return false;
    const uint64_t f = st["camera"]["frames"].get<uint64_t>();
    if (f != frames_gone) {  // the frame in flight, or one already in the driver's ring
      frames_gone = f;
      return false;
    }
    return clock.now() - gone >= seconds(2);  // the fault lasts 2 s, without a new frame
  })) << st.dump();
  ::kill(camera_.pid, SIGCONT);
  const Timestamp back = clock.now();
  ASSERT_TRUE(PollUntil(seconds(90), [&] {
    st = Status();
    return st.is_object() && st["camera"]["frames"].get<uint64_t>() > frames_gone;
  })) << st.dump();
  Figure("camera writer resumed after 2 s away -> a new frame through the vision thread after",
         ToSeconds(clock.now() - back));
  ASSERT_NO_FATAL_FAILURE(Teach("node_add", {{"name", "hil-c"}}));
  ASSERT_EQ(Nodes()["count"], 3);

  // kill -9 while moving (node add ended the teleoperation: drive again): nothing of omninavd
  // runs any more, no quick stop is sent; the drives' heartbeat consumers notice the silent
  // master and stop the wheels on their own.
  ASSERT_NO_FATAL_FAILURE(CliOk({"drive", "--v", "0.2", "--w", "0", "--for", "30"}));
  ASSERT_TRUE(PollUntil(seconds(30),
                        [&] {
                          left = DriveStatus(StatusFile(1));
                          return left.is_object() &&
                                 left["velocity_counts_per_s"].get<double>() > 1000;
                        }))
      << "not moving before the kill: " << left.dump();
  const Timestamp killed = clock.now();
  ASSERT_EQ(daemon_.Stop(SIGKILL), 128 + SIGKILL);
  ASSERT_TRUE(PollUntil(seconds(20),
                        [&] {
                          left = DriveStatus(StatusFile(1));
                          right = DriveStatus(StatusFile(2));
                          return left.is_object() && right.is_object() &&
                                 left["power"] == "fault" && right["power"] == "fault" &&
                                 std::abs(left["velocity_counts_per_s"].get<double>()) < 1 &&
                                 std::abs(right["velocity_counts_per_s"].get<double>()) < 1;
                        }))
      << "the wheels kept turning after kill -9: " << left.dump() << " " << right.dump();
  const double stopped_s = ToSeconds(clock.now() - killed);
  EXPECT_GE(left["consumer_timeouts"].get<int>(), 1) << left.dump();
  EXPECT_GE(right["consumer_timeouts"].get<int>(), 1) << right.dump();
  // Consumer timeout, then the quick-stop ramp; the rest is the VM's polling and stalls.
  EXPECT_LT(stopped_s, kConsumerTimeoutS + 5.0);
  Figure(
      "kill -9 while moving at 0.2 m/s -> wheels stopped by the drives' heartbeat consumer "
      "(1.0 s) + quick stop after",
      stopped_s);

  // omninavd restarted (systemd's Restart=on-failure): it resets the faulted drives and enables
  // them again.
  const Timestamp restarted = clock.now();
  ASSERT_NO_FATAL_FAILURE(StartDaemon("omninavd-hil-restart.log"));
  ASSERT_TRUE(PollUntil(seconds(90),
                        [&] {
                          st = Status();
                          return st.is_object() && st["drives"]["operational"] == true;
                        }))
      << "drives not operational after the restart: " << st.dump();
  Figure("omninavd restarted -> drives reset and operational again after",
         ToSeconds(clock.now() - restarted));
  // Nothing acknowledged was lost with the process.
  nodes = Nodes();
  EXPECT_EQ(nodes["count"], 3) << nodes.dump();
  EXPECT_EQ(daemon_.Stop(SIGTERM), 0);
  // A clean stop quick-stops and disables: the drives leave operation enabled, wheels at rest.
  ASSERT_TRUE(PollUntil(seconds(20),
                        [&] {
                          left = DriveStatus(StatusFile(1));
                          right = DriveStatus(StatusFile(2));
                          return left.is_object() && right.is_object() &&
                                 left["power"] != "operation-enabled" &&
                                 right["power"] != "operation-enabled";
                        }))
      << left.dump() << " " << right.dump();
}

// The stereo pair on V4L2: omninav-simcam writes the rendered pair (the robot facing room A's
// north wall, its pan axis 1.2 m away) into /dev/video9 and /dev/video10; omninavd's obstacle
// thread pairs them by timestamp, runs SGBM and marks the wall in the local grid.
TEST_F(OmninavdHil, StereoPairOnV4l2LoopbackMarksTheWallAhead) {
  config_name_ = "omninavd_hil_stereo.toml";
  ASSERT_NO_FATAL_FAILURE(
      StartCamera({"--left", "/dev/video9", "--right", "/dev/video10", "--pose", "1.5,2.65,90"}));
  MonotonicClock clock;
  const Timestamp start = clock.now();
  ASSERT_NO_FATAL_FAILURE(StartDaemon("omninavd-hil-stereo.log"));
  json st;
  ASSERT_TRUE(PollUntil(seconds(180),
                        [&] {
                          st = Status();
                          return st.is_object() && st.contains("obstacles") &&
                                 st["obstacles"]["occupied_cells"].get<int>() >= 5;
                        }))
      << "no obstacle from the stereo pair: " << st.dump() << "\nlog:\n"
      << Slurp(logs_ + "/omninavd-hil-stereo.log");
  Figure("stereo pair on v4l2loopback -> the wall in the obstacle grid, after omninavd's start",
         ToSeconds(clock.now() - start));
  EXPECT_EQ(daemon_.Stop(SIGTERM), 0);
}

}  // namespace
}  // namespace omninav
