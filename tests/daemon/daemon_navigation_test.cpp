// The paper's navigation through omninavd end to end, in simulation on etc/worlds/small.json:
// an operator teaches nodes through the socket (drive + node add, as `omninav drive` and
// `omninav node add` do), then `goto` the far node; the daemon's own threads (vision: omni camera
// -> panorama -> SIFT -> match with the targeted node; storage: SQLite map; planner: Dijkstra;
// stereo obstacles) drive the robot there through ALIGNMENT, GENERAL_POSITIONING and
// POSE_STABILIZATION. The nodes are still in the map file after a restart.
//
// The simulated clock runs in lockstep with the vision and stereo threads; only the operator's
// commands (sent from this process) land on wall-clock-dependent cycles. Synchronisation is by
// replies and the simulated time in status (the teleoperation below is the operator's eyes: it
// steers from the simulator's true pose).
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "daemon/cli/client.h"
#include "tests/daemon/daemon_process.h"

namespace omninav {
namespace {

using daemon_test::NotifySocket;
using nlohmann::json;

class DaemonNavigation : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/omninavd-nav-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    socket_ = dir_ + "/omninavd.sock";
    // The shipped simulation config, unpaced (as fast as the machine allows).
    std::ifstream in(daemon_test::SourceDir() + "/etc/omninav-sim.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const std::string paced = "speed_up = ";
    const size_t at = text.find(paced);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, text.find('\n', at) - at, "speed_up = 0.0");
    config_ = dir_ + "/omninav-sim.toml";
    std::ofstream(config_) << text;
  }
  void TearDown() override {
    if (HasFailure()) {
      std::printf("timeline of the last goal:\n%s", timeline_.c_str());
      // The daemons' own log (every start appends): what vision stored and matched.
      std::printf("omninavd log:\n");
      std::fflush(stdout);
      const std::string cmd = "tail -n 150 '" + dir_ + "/omninavd.log'";
      (void)std::system(cmd.c_str());
    }
    if (proc_.pid > 0) {
      ::kill(proc_.pid, SIGKILL);
      daemon_test::WaitExit(proc_.pid);
    }
    std::string cmd = "rm -rf '" + dir_ + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  }

  void Start(std::string world = "") {
    if (world.empty()) world = daemon_test::SourceDir() + "/etc/worlds/small.json";
    NotifySocket notify(dir_ + "/notify" + std::to_string(starts_++));
    proc_ = daemon_test::Spawn({daemon_test::BuildDir() + "/bin/omninavd", "--config", config_,
                                "--db", dir_ + "/map.db", "--world", world, "--socket", socket_},
                               {{"NOTIFY_SOCKET", notify.path()}}, -1, dir_ + "/omninavd.log");
    auto seen = notify.Until("READY=1");
    ASSERT_FALSE(seen.empty()) << daemon_test::ReadAll(proc_.out.get());
    auto c = Client::Connect(socket_);
    ASSERT_TRUE(c.ok()) << c.status().message();
    client_.emplace(std::move(*c));
    // The drives come up in simulated time.
    for (int i = 0; i < 20000; ++i) {
      const json s = Status();
      if (s["pose"]["valid"] == true && s["reason"] == "") return;
    }
    FAIL() << "drives did not come up: " << Status().dump();
  }
  int Stop() {
    client_.reset();
    ::kill(proc_.pid, SIGTERM);
    const int rc = daemon_test::WaitExit(proc_.pid);
    proc_.pid = -1;
    return rc;
  }

  json Call(const std::string& cmd, json fields = json::object()) {
    auto r = client_->Call(cmd, std::move(fields), std::chrono::seconds(120));
    EXPECT_TRUE(r.ok()) << cmd << ": " << r.status().message();
    return r.ok() ? *r : json{{"ok", false}};
  }
  json Status() { return Call("status")["result"]; }

  // Simulated time advances: polls status until `seconds` of it have passed.
  json RunFor(double seconds) {
    json s = Status();
    const double end = s["time_s"].get<double>() + seconds;
    while (s["time_s"].get<double>() < end) s = Status();
    return s;
  }

  // Polls status until the goal is no longer active (or a bounded number of polls); collects the
  // navigation phases seen on the way, and in timeline_ every change of state or phase with the
  // simulated time and true pose (printed by the tests when the goal is not reached).
  json WaitForGoal(std::set<std::string>* phases) {
    json s;
    std::string last;
    double next_line_s = 0;
    timeline_.clear();
    for (int i = 0; i < 2000000; ++i) {
      s = Status();
      if (s["state"] == "NAVIGATING") phases->insert(s["substate"].get<std::string>());
      const std::string now = s["state"].get<std::string>() + "/" +
                              s["substate"].get<std::string>() + " " + s["reason"].dump() +
                              " node " + s["node"].dump();
      const double t = s["time_s"].get<double>();
      // Every change, and twice a simulated second meanwhile: where the robot truly is, where
      // it believes it is, and what vision sees.
      if (now != last || t >= next_line_s) {
        char line[300];
        std::snprintf(line, sizeof line,
                      "%8.2f s truth (%5.2f, %5.2f, %5.2f) pose (%5.2f, %5.2f, %5.2f) matches %3d "
                      "%s\n",
                      t, s["truth"]["x_m"].get<double>(), s["truth"]["y_m"].get<double>(),
                      s["truth"]["theta_rad"].get<double>(), s["pose"]["x_m"].get<double>(),
                      s["pose"]["y_m"].get<double>(), s["pose"]["theta_rad"].get<double>(),
                      s["matches"].get<int>(), now.c_str());
        timeline_ += line;
        last = now;
        next_line_s = t + 0.5;
      }
      if (s["goal"]["outcome"] != "active") break;
    }
    return s;
  }
  std::string timeline_;

  // Teleoperation, as an operator with `omninav drive` would: short drive commands steered from
  // where the robot truly is.
  void Teleop(double v, double w) {
    const json r = Call("drive", {{"v_mps", v}, {"w_radps", w}, {"duration_s", 0.2}});
    ASSERT_EQ(r["ok"], true) << r.dump();
    RunFor(0.2);
  }
  void DriveTo(double x, double y) {
    for (int i = 0; i < 2000; ++i) {
      const json t = Status()["truth"];
      const double dx = x - t["x_m"].get<double>(), dy = y - t["y_m"].get<double>();
      const double d = std::hypot(dx, dy);
      if (d < 0.04) break;
      const double err =
          std::remainder(std::atan2(dy, dx) - t["theta_rad"].get<double>(), 2 * M_PI);
      const double v = std::fabs(err) > 0.5 ? 0.0 : std::min(0.3, 0.8 * d);
      Teleop(v, std::clamp(2.0 * err, -0.8, 0.8));
    }
    RunFor(0.5);  // settle
  }

  std::string dir_, socket_, config_;
  daemon_test::Proc proc_;
  std::optional<Client> client_;
  int starts_ = 0;
};

TEST_F(DaemonNavigation, TeachesNodesThenGoesToTheFarOneThroughThePhasesAndKeepsTheMap) {
  Start();
  // Teach: the first node at the start pose, then three more along the world's route.
  json r = Call("map_start");
  ASSERT_EQ(r["ok"], true) << r.dump();
  const int64_t first = r["result"]["node"];
  const std::vector<std::pair<double, double>> route = {{3.8, 0.8}, {4.2, 2.0}, {6.0, 2.0}};
  std::vector<int64_t> ids = {first};
  for (const auto& [x, y] : route) {
    DriveTo(x, y);
    r = Call("node_add", {{"name", "p" + std::to_string(ids.size())}});
    ASSERT_EQ(r["ok"], true) << r.dump();
    ids.push_back(r["result"]["node"]);
  }
  // A name already taken: refused with the reason, nothing stored.
  r = Call("node_add", {{"name", "p1"}});
  EXPECT_EQ(r["ok"], false) << r.dump();
  EXPECT_NE(r.dump().find("already exists"), std::string::npos) << r.dump();
  // The last node's validation view (its waypoint score): a little further on, then back.
  DriveTo(6.4, 2.0);
  DriveTo(6.0, 2.0);
  const json scored = Status();
  EXPECT_EQ(scored["score_node"]["node"], ids.back()) << scored.dump();
  // Eq. 3 entropy in [0, ln 256]; 0 when too few features matched (a poor waypoint). The
  // teleoperation's timing follows the wall clock, so the exact view differs between runs.
  EXPECT_GE(scored["score"].get<double>(), 0.0);
  EXPECT_LE(scored["score"].get<double>(), std::log(256.0) + 1e-9);
  ASSERT_EQ(Call("map_stop")["ok"], true);

  const json nodes = Call("nodes")["result"];
  ASSERT_EQ(nodes["count"], 4) << nodes.dump();
  EXPECT_EQ(Call("edges")["result"]["count"], 3);

  // goto the far node: three legs back along the taught route.
  r = Call("goto", {{"node", first}});
  ASSERT_EQ(r["ok"], true) << r.dump();
  std::set<std::string> phases;
  const json s = WaitForGoal(&phases);
  EXPECT_EQ(s["goal"]["outcome"], "reached") << s.dump();
  EXPECT_TRUE(phases.count("ALIGNMENT"));
  EXPECT_TRUE(phases.count("GENERAL_POSITIONING"));
  EXPECT_TRUE(phases.count("POSE_STABILIZATION"));
  // The true robot is at the node's taught place (the start pose, 1.0, 1.0).
  EXPECT_LT(
      std::hypot(s["truth"]["x_m"].get<double>() - 1.0, s["truth"]["y_m"].get<double>() - 1.0),
      0.10)
      << s.dump();
  EXPECT_EQ(s["truth"]["collisions"], 0);
  EXPECT_EQ(Stop(), 0);

  // A new daemon on the same map file has every acknowledged node and edge.
  Start();
  const json again = Call("nodes")["result"];
  ASSERT_EQ(again["count"], 4);
  for (size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(again["nodes"][i]["id"], ids[i]);
  EXPECT_EQ(again["nodes"][0]["name"], "node-" + std::to_string(ids[0]));  // map start: unnamed
  EXPECT_EQ(again["nodes"][3]["name"], "p3");
  EXPECT_EQ(Call("edges")["result"]["count"], 3);
  const json show = Call("node_show", {{"node", ids[1]}});
  EXPECT_EQ(show["ok"], true) << show.dump();
  const json dot = Call("map_export", {{"format", "dot"}});
  ASSERT_EQ(dot["ok"], true) << dot.dump();
  EXPECT_NE(dot["result"]["dot"].get<std::string>().find("graph"), std::string::npos);
  EXPECT_EQ(Stop(), 0);
}

// Issue 6's "a box put in the way is avoided": the route is taught in the plain world, then
// omninavd restarts on the same map in a copy of the world with a box standing on the taught
// edge. The stereo pair sees it, the robot follows its contour (OBSTACLE_AVOIDANCE) and still
// reaches the node, touching nothing.
// The edge is the second room's, from (6.0, 2.0) to (8.0, 1.0): the box leaves 1.35 m of floor
// on either side. (On the first room's edge a box leaves 0.55 m to the table and 0.75 m to a
// plain wall that stereo cannot see: no passage for a 0.5 m robot that keeps 5 cm margins to
// what it sees; tests/nav/statemachine/stereo_closed_loop_test.cpp runs the same scene faster.)
// In one CI run (fdd926d) the goal was reported reached with the true robot 1.61 m from the
// node, at (6.39, 1.04), with no OBSTACLE_AVOIDANCE: the robot was south-west of the box
// (gap steering in general positioning), the visual switch started homing about 1.5 m out, and
// homing settled in a false equilibrium of the image error that `omninav-bench homing` shows at
// that very place (the field points back west there). Homing that settles where trusted odometry
// disagrees is now refused (Params::homing_odometry_check_m;
// PhasesTest.HomingSettledWhereOdometryDisagreesIsNotArrival).
TEST_F(DaemonNavigation, AvoidsABoxPutOnTheTaughtRoute) {
  Start();
  // Teleoperate through the doorway into the second room, then teach its edge.
  DriveTo(3.8, 0.8);
  DriveTo(4.2, 2.0);
  DriveTo(6.0, 2.0);
  json r = Call("map_start");
  ASSERT_EQ(r["ok"], true) << r.dump();
  const json first = Status()["truth"];
  DriveTo(8.0, 1.0);
  r = Call("node_add", {{"name", "far"}});
  ASSERT_EQ(r["ok"], true) << r.dump();
  const int64_t far = r["result"]["node"];
  ASSERT_EQ(Call("map_stop")["ok"], true);
  EXPECT_EQ(Stop(), 0);

  std::ifstream in(daemon_test::SourceDir() + "/etc/worlds/small.json");
  json world = json::parse(in);
  // 0.3 m square, 0.5 m tall, halfway along the taught edge.
  world["boxes"].push_back(
      {{"center", {7.0, 1.5}},
       {"size", {0.3, 0.3}},
       {"height", 0.5},
       {"texture", {{"procedural", "noise"}, {"seed", 21}, {"color", {60, 120, 60}}}}});
  // Restart where the first node was taught.
  world["start"] = {first["x_m"], first["y_m"], first["theta_rad"]};
  const std::string boxed = dir_ + "/small-with-box.json";
  std::ofstream(boxed) << world.dump(1);
  Start(boxed);

  r = Call("goto", {{"node", far}});
  ASSERT_EQ(r["ok"], true) << r.dump();
  std::set<std::string> phases;
  const json s = WaitForGoal(&phases);
  EXPECT_EQ(s["goal"]["outcome"], "reached") << s.dump();
  EXPECT_TRUE(phases.count("OBSTACLE_AVOIDANCE")) << "the box was not seen";
  EXPECT_LT(
      std::hypot(s["truth"]["x_m"].get<double>() - 8.0, s["truth"]["y_m"].get<double>() - 1.0),
      0.10)
      << s.dump();
  EXPECT_EQ(s["truth"]["collisions"], 0) << s.dump();
  std::printf("box avoided: %s, final error %.1f cm, %s s simulated, collisions %s\n",
              s["goal"]["outcome"].get<std::string>().c_str(),
              100 * std::hypot(s["truth"]["x_m"].get<double>() - 8.0,
                               s["truth"]["y_m"].get<double>() - 1.0),
              s["time_s"].dump().c_str(), s["truth"]["collisions"].dump().c_str());
  if (!HasFailure()) std::printf("timeline:\n%s", timeline_.c_str());
  EXPECT_EQ(Stop(), 0);
}

}  // namespace
}  // namespace omninav
