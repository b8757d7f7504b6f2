// The CiA 402 master against two omninav-simdrive processes on vcan0, recorded by candump -L
// (label hil_guest: runs inside the HIL VM, where vcan and can-utils exist). Real time, real
// kernel sockets; tolerances allow for an emulated (TCG) VM.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "drivers/base/clock.h"
#include "drivers/can/candump.h"
#include "drivers/can/faulty_bus.h"
#include "drivers/can/socketcan_bus.h"
#include "drivers/motor/canopen_frames.h"
#include "drivers/motor/diff_drive_master.h"
#include "tests/drivers/motor/bus_trace_check.h"

extern char** environ;

namespace omninav::motor::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

const char* kIface = "vcan0";
constexpr uint16_t kConsumerMs = 1000;

std::string BuildDir() {
  const char* b = std::getenv("OMNINAV_BUILD_DIR");
  return b ? b : ".";
}

class Child {
 public:
  Child(std::vector<std::string> argv, const std::string& stdout_path = "") {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (!stdout_path.empty())
      posix_spawn_file_actions_addopen(&fa, 1, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                       0644);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawnp(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() { stop(); }
  bool ok() const { return pid_ > 0; }
  void signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  int stop() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    return wait();
  }
  int wait() {
    if (pid_ <= 0) return -1;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  pid_t pid_ = -1;
};

// candump binds its socket some time after the spawn, and in the emulated VM that can be after
// the master's first NMT resets, which the trace checks then miss. So a marker frame (an id no
// CANopen node here uses) is sent until it shows up in the log; candump -L flushes every line.
bool WaitForMarker(const std::string& log, const std::string& marker, int attempts = 200) {
  for (int attempt = 0; attempt < attempts; ++attempt) {
    Child send({"cansend", kIface, marker});
    if (!send.ok()) return false;
    send.wait();
    std::this_thread::sleep_for(milliseconds(50));
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    if (ss.str().find(marker) != std::string::npos) return true;
  }
  return false;
}
bool WaitForCandump(const std::string& log) {
  return WaitForMarker(log, "7F0#CA");
}

// candump can lag the bus by seconds in the VM (one write per frame, the emulated CPUs busy), and
// SIGTERM makes it exit at once, dropping what is still in its socket: the end of the run (the
// heartbeat-loss EMCY) went missing from the log. So an end marker is sent and candump is
// stopped only once the marker is in the log, i.e. every frame before it has been written. It
// records into a local file (tmpfs in the VM, not the slow 9p export); the log is copied to
// `keep` (the build folder) for inspection afterwards.
bool StopCandump(Child& candump, const std::string& log, const std::string& keep) {
  const bool caught_up = WaitForMarker(log, "7F0#EE", 600);  // up to ~30 s
  candump.stop();
  std::ifstream in(log, std::ios::binary);
  std::ofstream out(keep, std::ios::binary | std::ios::trunc);
  out << in.rdbuf();
  return caught_up;
}

// A number from the simdrive's one-line JSON status file.
double StatusNumber(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  const size_t at = s.find("\"" + key + "\":");
  if (at == std::string::npos) return NAN;
  return std::strtod(s.c_str() + at + key.size() + 3, nullptr);
}
std::string StatusString(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  const size_t at = s.find("\"" + key + "\":\"");
  if (at == std::string::npos) return "";
  const size_t from = at + key.size() + 4;
  return s.substr(from, s.find('"', from) - from);
}

struct HilMaster {
  explicit HilMaster(can::CanBus& raw, const DiffDriveOptions& o = TestOptions())
      : faulty(raw, clock), master(faulty, o) {}
  // Protocol as on the robot, timeouts stretched: an emulated (TCG) VM on a busy host stalls for
  // hundreds of milliseconds at times, and a stall must not read as a dead node.
  static DiffDriveOptions TestOptions() {
    DiffDriveOptions o;
    o.geometry.counts_per_rev = 4096;
    o.geometry.invert_right = true;
    o.cycle = milliseconds(20);
    o.drive_heartbeat_ms = 200;
    o.drive_consumer_timeout_ms = kConsumerMs;
    o.drive_heartbeat_timeout = milliseconds(2000);
    o.command_timeout = milliseconds(1000);
    o.odometry_timeout = milliseconds(500);
    o.sdo_timeout = milliseconds(500);
    o.boot_timeout = milliseconds(3000);
    o.start_timeout = milliseconds(2000);
    return o;
  }
  // The same with the stereo pan head on node 3, its timeouts stretched the same way.
  static DiffDriveOptions HeadTestOptions() {
    DiffDriveOptions o = TestOptions();
    o.head.node_id = 3;
    o.head.command_timeout = milliseconds(1000);
    o.head.feedback_timeout = milliseconds(500);
    o.head.setpoint_ack_timeout = milliseconds(500);
    // A slow profile (0x6081), so that the stale-command halt, stretched to 1 s above, still
    // comes in the middle of the 2.1 rad move below (at 3 rad/s the move would be over first).
    o.head.max_speed_radps = 0.6;
    return o;
  }
  // Runs the CAN thread's loop for `d` of real time, commanding (l, r).
  void run_for(Duration d, double l, double r) {
    run_until([] { return false; }, d, l, r);
  }
  template <typename Pred>
  bool run_until(Pred done, Duration limit, double l, double r) {
    const Timestamp end = clock.now() + limit;
    while (clock.now() < end) {
      Timestamp now = clock.now();
      const Timestamp due = std::min(master.next_deadline(), end);
      if (due > now) faulty.wait(due - now);
      master.process_bus();
      now = clock.now();
      master.set_wheel_velocities(l, r, now);
      if (command_pan) master.set_pan_target(pan, now);
      const uint64_t rpdos = master.state().counters.rpdo_sent;
      master.step(now);
      if (master.state().counters.rpdo_sent != rpdos) step_times.push_back(now);
      if (done()) return true;
    }
    return false;
  }
  bool moving() const { return master.state().motion_allowed; }
  bool head_ready() const { return master.head_state().motion_allowed; }

  MonotonicClock clock;
  can::FaultyCanBus faulty;
  DiffDriveMaster master;
  std::vector<Timestamp> step_times;  // step() calls that sent RPDOs
  double pan = 0.0;                   // commanded every loop while command_pan
  bool command_pan = true;
};

std::unique_ptr<can::SocketCanBus> OpenMasterBus(
    const DiffDriveOptions& options = HilMaster::TestOptions()) {
  can::SocketCanOptions o;
  o.interface = kIface;
  o.filters = DiffDriveMaster::Filters(options);
  auto bus = can::SocketCanBus::Open(o);
  EXPECT_TRUE(bus.ok()) << bus.status().ToString();
  return bus.ok() ? std::move(bus.value()) : nullptr;
}

void EnsureVcan0() {
  if (std::system("ip link show vcan0 >/dev/null 2>&1") != 0) {
    ASSERT_EQ(std::system("ip link add dev vcan0 type vcan && ip link set vcan0 up"), 0)
        << "no vcan0 and cannot create it: is this the HIL VM?";
  }
}

// Waits (bounded) until every simdrive has sent its power-on boot-up (its status file counts
// boots). Only then may the master's socket be opened: a simdrive writes its first status at
// its first loop, 20 ms before that boot-up, and a boot-up that reaches the master after
// start() but before its first step() is acted on at once (CANopen: the node is pre-operational
// with its defaults), so that node is configured without the NMT reset the trace check demands.
// Waiting for the files alone let the pan head (started last) hit that window now and then.
bool WaitForBootedDrives(const std::vector<std::string>& files) {
  MonotonicClock clock;
  const Timestamp end = clock.now() + seconds(10);
  auto all = [&] {
    for (const auto& f : files)
      if (!(StatusNumber(f, "boots") >= 1)) return false;  // NaN while the file is missing
    return true;
  };
  while (!all() && clock.now() < end) clock.sleep_until(clock.now() + milliseconds(10));
  return all();
}

std::vector<can::CanFrameEvent> ReadCandump(const std::string& log, size_t* bad_lines) {
  std::ifstream in(log);
  std::vector<can::CanFrameEvent> trace;
  std::string line;
  *bad_lines = 0;
  while (std::getline(in, line)) {
    auto r = can::ParseCandumpLine(line);
    if (r.ok())
      trace.push_back(r->event);
    else
      ++*bad_lines;
  }
  return trace;
}

TEST(MotorHil, TwoSimulatedDrivesOnVcan0) {
  ASSERT_NO_FATAL_FAILURE(EnsureVcan0());
  const std::string dir = BuildDir() + "/hil";
  ::mkdir(dir.c_str(), 0755);
  const std::string keep = dir + "/candump.log";
  // Status files and the candump log on a local tmpfs: writing them over the VM's 9p export would
  // stall the drives and make candump lag.
  char tmpl[] = "/tmp/omninav-motor-hil-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string log = std::string(tmpl) + "/candump.log";
  const std::string st1 = std::string(tmpl) + "/simdrive-1.json";
  const std::string st2 = std::string(tmpl) + "/simdrive-2.json";
  ::unlink(st1.c_str());
  ::unlink(st2.c_str());
  // A 4 MiB receive buffer: in the emulated VM candump can be starved for hundreds of ms, and a
  // frame it drops (the heartbeat-loss EMCY, say) would fail the trace checks for nothing.
  Child candump({"candump", "-L", "-r", "4194304", std::string(kIface) + ",0:0,#FFFFFFFF"}, log);
  ASSERT_TRUE(candump.ok()) << "candump (can-utils) not found";
  ASSERT_TRUE(WaitForCandump(log)) << "candump recorded no marker frame in 10 s";
  const std::string simdrive = BuildDir() + "/bin/omninav-simdrive";
  Child d1({simdrive, "--bus", kIface, "--node", "1", "--status-file", st1, "--report-ms", "20"});
  Child d2({simdrive, "--bus", kIface, "--node", "2", "--status-file", st2, "--report-ms", "20"});
  ASSERT_TRUE(d1.ok() && d2.ok());
  MonotonicClock clock;
  ASSERT_TRUE(WaitForBootedDrives({st1, st2})) << "a simdrive did not boot";

  auto bus = OpenMasterBus();
  ASSERT_TRUE(bus);
  const WheelGeometry g = HilMaster::TestOptions().geometry;
  {
    HilMaster m(*bus);
    ASSERT_TRUE(m.master.start().ok());
    // Bring-up: NMT reset, SDO configuration, NMT start, ladder.
    ASSERT_TRUE(m.run_until([&] { return m.moving(); }, seconds(30), 0, 0))
        << "drives not enabled; stop reasons 0x" << std::hex << m.master.state().stop_reasons;

    // Velocity profile, then stand still and compare odometry with the plants.
    m.run_for(milliseconds(300), 0, 0);
    const Odometry o0 = m.master.odometry();
    const double l0 = StatusNumber(st1, "true_position_counts");
    const double r0 = StatusNumber(st2, "true_position_counts");
    // A monitor socket sees the left drive's RPDOs: step() -> kernel receive timestamp is the
    // command latency on a real (virtual) bus. Measured and printed, not asserted.
    can::SocketCanOptions mo;
    mo.interface = kIface;
    mo.filters = {{cob::kRpdo1 + 1, CAN_SFF_MASK}};
    auto monitor = can::SocketCanBus::Open(mo);
    ASSERT_TRUE(monitor.ok());
    m.step_times.clear();
    m.run_for(seconds(1), 4.0, 4.0);
    m.run_for(seconds(1), 2.0, 5.0);
    {
      std::vector<double> us;
      can::CanFrameEvent ev;
      size_t k = 0;
      while ((*monitor)->receive(&ev) == 1) {
        while (k + 1 < m.step_times.size() && m.step_times[k + 1] <= ev.timestamp) ++k;
        if (k < m.step_times.size() && m.step_times[k] <= ev.timestamp)
          us.push_back(
              std::chrono::duration<double, std::micro>(ev.timestamp - m.step_times[k]).count());
      }
      std::sort(us.begin(), us.end());
      if (!us.empty())
        std::printf(
            "command latency on %s (step -> RPDO kernel rx timestamp): p50 %.1f us, p99 "
            "%.1f us, max %.1f us over %zu RPDOs\n",
            kIface, us[us.size() / 2], us[us.size() * 99 / 100], us.back(), us.size());
      EXPECT_GT(us.size(), 20u);
    }
    m.run_for(milliseconds(800), 0.0, 0.0);
    const Odometry o1 = m.master.odometry();
    const double l1 = StatusNumber(st1, "true_position_counts");
    const double r1 = StatusNumber(st2, "true_position_counts");
    const double true_l = g.counts_to_rad(l1 - l0), true_r = -g.counts_to_rad(r1 - r0);
    EXPECT_GT(true_l, 1.0) << "the left wheel did not move";
    EXPECT_NEAR(o1.left_wheel_rad - o0.left_wheel_rad, true_l, g.counts_to_rad(3));
    EXPECT_NEAR(o1.right_wheel_rad - o0.right_wheel_rad, true_r, g.counts_to_rad(3));
    std::printf(
        "odometry vs plant on %s: left %.4f / %.4f rad, right %.4f / %.4f rad; TPDO2 "
        "lost %llu of %llu, rejected jumps %llu\n",
        kIface, o1.left_wheel_rad - o0.left_wheel_rad, true_l,
        o1.right_wheel_rad - o0.right_wheel_rad, true_r,
        static_cast<unsigned long long>(m.master.state().counters.odometry_frames_lost),
        static_cast<unsigned long long>(m.master.state().counters.odometry_frames_expected),
        static_cast<unsigned long long>(o1.rejected_jumps));
    EXPECT_GT(o1.theta_rad - o0.theta_rad, 0.1);

    // A drive fault (SIGUSR1 -> EMCY 0x2310): both wheels stop, the master resets and goes on.
    m.run_for(milliseconds(300), 3.0, 3.0);
    d1.signal(SIGUSR1);
    EXPECT_TRUE(
        m.run_until([&] { return (m.master.state().stop_reasons & stop::kDriveFault) != 0; },
                    seconds(2), 3, 3));
    EXPECT_TRUE(m.run_until([&] { return m.moving(); }, seconds(15), 3, 3)) << "no recovery";
    EXPECT_GE(m.master.state().drives[0].fault_resets, 1u);

    // A reboot (SIGUSR2): boot-up seen, reconfigured, going again.
    d2.signal(SIGUSR2);
    EXPECT_TRUE(m.run_until([&] { return !m.moving(); }, seconds(5), 3, 3));
    EXPECT_TRUE(m.run_until([&] { return m.moving(); }, seconds(15), 3, 3)) << "no reconfiguration";
    EXPECT_EQ(m.master.state().drives[1].configurations, 2u);

    // Error frames (vcan makes none: injected in the master's view): bus-off stops, then recovery.
    m.faulty.inject_error(can::MakeErrorFrame(CAN_ERR_BUSOFF));
    EXPECT_TRUE(m.run_until([&] { return m.master.state().bus_off; }, seconds(2), 3, 3));
    EXPECT_TRUE(m.run_until([&] { return m.moving(); }, seconds(10), 3, 3));
    m.faulty.inject_error(can::MakeErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE));
    m.faulty.inject_enobufs(5);
    m.run_for(milliseconds(300), 3.0, 3.0);
    EXPECT_TRUE(m.moving());

    // The master dies with the wheels turning (no shutdown): the drives' heartbeat consumers
    // must stop them by themselves.
    m.run_for(milliseconds(500), 3.0, 3.0);
    ASSERT_TRUE(m.moving());
  }
  const Timestamp died = clock.now();
  bool stopped = false;
  while (clock.now() - died < seconds(6) && !stopped) {
    clock.sleep_until(clock.now() + milliseconds(20));
    stopped = StatusString(st1, "power") == "fault" && StatusString(st2, "power") == "fault" &&
              std::abs(StatusNumber(st1, "velocity_counts_per_s")) < 1 &&
              std::abs(StatusNumber(st2, "velocity_counts_per_s")) < 1;
  }
  EXPECT_TRUE(stopped) << "wheels still turning after the master died";
  EXPECT_GE(StatusNumber(st1, "consumer_timeouts"), 1);

  // A new master (the daemon restarted) brings the faulted drives back.
  {
    HilMaster m(*bus);
    ASSERT_TRUE(m.master.start().ok());
    EXPECT_TRUE(m.run_until([&] { return m.moving(); }, seconds(30), 0, 0));
    m.run_for(milliseconds(500), 2.0, 2.0);
    m.master.shutdown(clock.now());
    EXPECT_TRUE(m.run_until([&] { return m.master.shut_down(); }, seconds(10), 0, 0));
  }
  d1.stop();
  d2.stop();
  ASSERT_TRUE(StopCandump(candump, log, keep)) << "candump did not catch up with the bus";

  // The recorded bus: the whole sequence, with SYNC at 10 ms, and the consumer's reaction time.
  size_t bad_lines = 0;
  const std::vector<can::CanFrameEvent> trace = ReadCandump(log, &bad_lines);
  EXPECT_EQ(bad_lines, 0u);
  ASSERT_GT(trace.size(), 1000u) << "candump recorded too little: " << keep;
  TraceExpectations want;
  want.sync_period = HilMaster::TestOptions().cycle;
  want.sync_period_tolerance = 0.5;
  const TraceReport report = CheckCia402Trace(trace, want);
  EXPECT_TRUE(report.ok()) << report.summary();
  std::printf("candump: %zu frames; %s\n", trace.size(), report.summary().c_str());

  // Last master heartbeat before the first heartbeat-loss EMCY, and that EMCY.
  Timestamp last_hb{0}, emcy{0};
  for (const auto& e : trace) {
    if (e.is_error()) continue;
    if (e.id() == cob::kHeartbeat + 0x7F) last_hb = e.timestamp;
    if ((e.id() == cob::kEmcy + 1 || e.id() == cob::kEmcy + 2) && e.frame.len == 8 &&
        GetU16(e.frame.data) == emcy::kHeartbeatLost) {
      emcy = e.timestamp;
      break;
    }
  }
  ASSERT_GT(emcy.count(), 0) << "no EMCY 0x8130 recorded";
  const double reaction_ms = ToMillis(emcy - last_hb);
  std::printf("heartbeat consumer reaction: %.1f ms after the last master heartbeat\n",
              reaction_ms);
  EXPECT_GE(reaction_ms, kConsumerMs);
  EXPECT_LE(reaction_ms, kConsumerMs + 1000.0);  // the drive process must get the CPU
}

// The stereo pan head: a third omninav-simdrive in profile position mode (node 3) beside the two
// wheel drives. Bring-up in mode 1, a move to a target checked against the drive's own plant,
// the set-point handshake on the recorded bus, halt on a stale command, a fault and recovery.
TEST(MotorHil, PanHeadInProfilePositionModeOnVcan0) {
  ASSERT_NO_FATAL_FAILURE(EnsureVcan0());
  const std::string dir = BuildDir() + "/hil";
  ::mkdir(dir.c_str(), 0755);
  const std::string keep = dir + "/candump-head.log";
  char tmpl[] = "/tmp/omninav-head-hil-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string log = std::string(tmpl) + "/candump.log";
  const std::string st[3] = {std::string(tmpl) + "/simdrive-1.json",
                             std::string(tmpl) + "/simdrive-2.json",
                             std::string(tmpl) + "/simdrive-3.json"};
  // A 4 MiB receive buffer: in the emulated VM candump can be starved for hundreds of ms, and a
  // frame it drops (the heartbeat-loss EMCY, say) would fail the trace checks for nothing.
  Child candump({"candump", "-L", "-r", "4194304", std::string(kIface) + ",0:0,#FFFFFFFF"}, log);
  ASSERT_TRUE(candump.ok()) << "candump (can-utils) not found";
  ASSERT_TRUE(WaitForCandump(log)) << "candump recorded no marker frame in 10 s";
  const std::string simdrive = BuildDir() + "/bin/omninav-simdrive";
  Child d1({simdrive, "--bus", kIface, "--node", "1", "--status-file", st[0]});
  Child d2({simdrive, "--bus", kIface, "--node", "2", "--status-file", st[1]});
  Child d3({simdrive, "--bus", kIface, "--node", "3", "--mode", "position", "--status-file", st[2],
            "--report-ms", "20"});
  ASSERT_TRUE(d1.ok() && d2.ok() && d3.ok());
  ASSERT_TRUE(WaitForBootedDrives({st[0], st[1], st[2]})) << "a simdrive did not boot";

  const DiffDriveOptions options = HilMaster::HeadTestOptions();
  const PanHeadOptions& h = options.head;
  auto bus = OpenMasterBus(options);
  ASSERT_TRUE(bus);
  {
    HilMaster m(*bus, options);
    ASSERT_TRUE(m.master.start().ok());
    ASSERT_TRUE(m.run_until([&] { return m.moving() && m.head_ready(); }, seconds(30), 0, 0))
        << "not enabled; wheel reasons 0x" << std::hex << m.master.state().stop_reasons
        << ", head reasons 0x" << m.master.head_state().stop_reasons;
    EXPECT_EQ(m.master.state().head_drive.mode_display, 1);

    // A move to 0.8 rad: acknowledged, reached, and the drive's plant agrees with the master.
    const uint64_t acked0 = m.master.head_state().setpoints_acknowledged;
    m.pan = 0.8;
    const Timestamp t0 = m.clock.now();
    ASSERT_TRUE(m.run_until([&] { return m.master.head_state().setpoints_acknowledged > acked0; },
                            seconds(5), 0, 0));
    const double ack_ms = ToMillis(m.clock.now() - t0);
    ASSERT_TRUE(m.run_until(
        [&] {
          const PanHeadState s = m.master.head_state();
          return s.target_reached && std::abs(s.position_rad - 0.8) < h.counts_to_rad(2);
        },
        seconds(10), 0, 0));
    const double reached_ms = ToMillis(m.clock.now() - t0);
    std::printf(
        "pan head on %s: 0.8 rad set-point acknowledged after %.1f ms, reached after %.1f "
        "ms (profile at 0.6 rad/s: ~1.4 s of motion)\n",
        kIface, ack_ms, reached_ms);
    m.run_for(milliseconds(200), 0, 0);  // the status file catches up
    EXPECT_NEAR(StatusNumber(st[2], "counter_position_counts"), h.rad_to_counts(0.8), 1.0);
    EXPECT_EQ(StatusString(st[2], "mode"), "position");

    // Stale command: the head halts short of a long move and holds.
    m.pan = -1.3;
    m.run_for(milliseconds(100), 0, 0);
    m.command_pan = false;
    EXPECT_TRUE(
        m.run_until([&] { return (m.master.head_state().stop_reasons & stop::kDeadman) != 0; },
                    seconds(3), 0, 0));
    m.run_for(milliseconds(1000), 0, 0);
    const double held = StatusNumber(st[2], "counter_position_counts");
    EXPECT_GT(held, h.rad_to_counts(-1.3) + 100) << "the halt did not stop the move";
    EXPECT_NEAR(StatusNumber(st[2], "velocity_counts_per_s"), 0.0, 1.0);
    EXPECT_TRUE(m.master.head_state().halted);
    EXPECT_TRUE(m.moving()) << "the wheels do not depend on the head";

    // A head fault (SIGUSR1): stopped, reset by the ladder, then on to a new target.
    m.command_pan = true;
    m.pan = 0.3;
    d3.signal(SIGUSR1);
    EXPECT_TRUE(
        m.run_until([&] { return (m.master.head_state().stop_reasons & stop::kDriveFault) != 0; },
                    seconds(3), 0, 0));
    EXPECT_TRUE(m.run_until(
        [&] {
          const PanHeadState s = m.master.head_state();
          return s.motion_allowed && s.target_reached && std::abs(s.position_rad - 0.3) < 0.002;
        },
        seconds(15), 0, 0))
        << "no recovery";
    EXPECT_GE(m.master.state().head_drive.fault_resets, 1u);
    m.master.shutdown(m.clock.now());
    EXPECT_TRUE(m.run_until([&] { return m.master.shut_down(); }, seconds(10), 0, 0));
  }
  d1.stop();
  d2.stop();
  d3.stop();
  ASSERT_TRUE(StopCandump(candump, log, keep)) << "candump did not catch up with the bus";

  size_t bad_lines = 0;
  const std::vector<can::CanFrameEvent> trace = ReadCandump(log, &bad_lines);
  EXPECT_EQ(bad_lines, 0u);
  ASSERT_GT(trace.size(), 500u) << "candump recorded too little: " << keep;
  TraceExpectations want;
  want.sync_period = options.cycle;
  want.sync_period_tolerance = 0.5;
  want.drive_nodes = {1, 2};
  want.expect_motion = false;  // the wheels stood still
  const TraceReport wheels = CheckCia402Trace(trace, want);
  EXPECT_TRUE(wheels.ok()) << wheels.summary();
  want.drive_nodes = {};
  want.position_nodes = {3};
  want.expect_motion = true;  // the set-point handshake
  const TraceReport head = CheckCia402Trace(trace, want);
  EXPECT_TRUE(head.ok()) << head.summary();
  std::printf("candump (head run): %zu frames; %s\n", trace.size(), head.summary().c_str());
}

}  // namespace
}  // namespace omninav::motor::testing
