// omninav-simdrive: one simulated CiA 402 drive on a SocketCAN interface (vcan0 in the HIL VM),
// a real peer for the master and for can-utils.
//
//   omninav-simdrive --bus vcan0 --node 1 [--mode velocity|position] [--status-file PATH]
//                    [--report-ms 100] [--fault-at-ms T] [--reboot-at-ms T] [--die-at-ms T]
//                    [--noise-counts S] [--slip F] [--initial-counts C] [-v]
//
// --mode velocity (default): a wheel drive, profile velocity mode (0x6060 = 3) only.
// --mode position: the stereo pan head, profile position mode (0x6060 = 1) only: trapezoidal
// moves to the target position, software limits 0x607D, the set-point handshake.
//
// Signals: SIGUSR1 injects a drive fault (EMCY 0x2310), SIGUSR2 reboots the drive, SIGTERM/SIGINT
// end it. --*-at-ms schedule the same faults at a time after start (for scripted HIL runs). The
// status file (JSON, rewritten atomically every --report-ms and at exit) holds the plant truth:
// true position in counts, velocity, power and NMT state, counters (and, in position mode, the
// set-point being moved to and how many were accepted).
#include <sys/signalfd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "drivers/base/clock.h"
#include "drivers/base/log.h"
#include "drivers/base/unique_fd.h"
#include "drivers/can/socketcan_bus.h"
#include "drivers/motor/cia402.h"
#include "drivers/sim/drive/sim_drive.h"

namespace {

using namespace omninav;  // NOLINT
using std::chrono::milliseconds;

struct Flags {
  std::string bus = "vcan0";
  int node = 1;
  bool position_mode = false;
  std::string status_file;
  long report_ms = 100;
  long fault_at_ms = -1, reboot_at_ms = -1, die_at_ms = -1;
  double noise = 0, slip = 0, initial = 0;
  bool verbose = false;
};

[[noreturn]] void Usage(const char* why) {
  std::fprintf(stderr,
               "omninav-simdrive: %s\nusage: omninav-simdrive --bus IFACE --node N "
               "[--mode velocity|position] [--status-file PATH] [--report-ms MS] [--fault-at-ms T] "
               "[--reboot-at-ms T] "
               "[--die-at-ms T] [--noise-counts S] [--slip F] [--initial-counts C] [-v]\n",
               why);
  std::exit(2);
}

double Number(const char* flag, const char* text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (errno || end == text || *end) Usage((std::string(flag) + ": not a number").c_str());
  return v;
}

Flags Parse(int argc, char** argv) {
  Flags f;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) Usage((a + " needs a value").c_str());
      return argv[++i];
    };
    if (a == "--bus")
      f.bus = value();
    else if (a == "--node")
      f.node = static_cast<int>(Number("--node", value()));
    else if (a == "--mode") {
      const std::string m = value();
      if (m != "velocity" && m != "position") Usage("--mode must be velocity or position");
      f.position_mode = m == "position";
    } else if (a == "--status-file")
      f.status_file = value();
    else if (a == "--report-ms")
      f.report_ms = static_cast<long>(Number("--report-ms", value()));
    else if (a == "--fault-at-ms")
      f.fault_at_ms = static_cast<long>(Number(a.c_str(), value()));
    else if (a == "--reboot-at-ms")
      f.reboot_at_ms = static_cast<long>(Number(a.c_str(), value()));
    else if (a == "--die-at-ms")
      f.die_at_ms = static_cast<long>(Number(a.c_str(), value()));
    else if (a == "--noise-counts")
      f.noise = Number(a.c_str(), value());
    else if (a == "--slip")
      f.slip = Number(a.c_str(), value());
    else if (a == "--initial-counts")
      f.initial = Number(a.c_str(), value());
    else if (a == "-v" || a == "--verbose")
      f.verbose = true;
    else
      Usage(("unknown argument " + a).c_str());
  }
  if (f.node < 1 || f.node > 127) Usage("--node must be 1..127");
  if (f.report_ms <= 0) Usage("--report-ms must be > 0");
  if (f.slip < 0 || f.slip >= 1) Usage("--slip must be in [0, 1)");
  return f;
}

void WriteStatus(const Flags& f, const sim::SimDrive& d, Timestamp now, bool final_report) {
  if (f.status_file.empty()) return;
  const auto& s = d.stats();
  char buf[1024];
  const int n = std::snprintf(
      buf, sizeof(buf),
      "{\"node\":%d,\"time_s\":%.6f,\"final\":%s,\"true_position_counts\":%.3f,"
      "\"ground_travel_counts\":%.3f,\"velocity_counts_per_s\":%.3f,\"target_counts_per_s\":%d,"
      "\"power\":\"%s\",\"nmt\":\"%s\",\"dead\":%s,\"boots\":%llu,\"sync_received\":%llu,"
      "\"rpdo_received\":%llu,\"tpdo_sent\":%llu,\"sdo_requests\":%llu,\"emcy_sent\":%llu,"
      "\"consumer_timeouts\":%llu,\"fault_resets\":%llu,\"tx_errors\":%llu,"
      "\"mode\":\"%s\",\"counter_position_counts\":%.3f,\"position_target_counts\":%.3f,"
      "\"setpoints_accepted\":%llu}\n",
      f.node, ToSeconds(now), final_report ? "true" : "false", d.plant().true_position_counts(),
      d.plant().ground_travel_counts(), d.plant().velocity(), d.target_velocity(),
      motor::ToString(d.power()), motor::ToString(d.nmt()), d.dead() ? "true" : "false",
      static_cast<unsigned long long>(s.boots), static_cast<unsigned long long>(s.sync_received),
      static_cast<unsigned long long>(s.rpdo_received),
      static_cast<unsigned long long>(s.tpdo_sent), static_cast<unsigned long long>(s.sdo_requests),
      static_cast<unsigned long long>(s.emcy_sent),
      static_cast<unsigned long long>(s.consumer_timeouts),
      static_cast<unsigned long long>(s.fault_resets), static_cast<unsigned long long>(s.tx_errors),
      f.position_mode ? "position" : "velocity", d.plant().counter_position(), d.position_target(),
      static_cast<unsigned long long>(d.setpoints_accepted()));
  const std::string tmp = f.status_file + ".tmp";
  FILE* out = std::fopen(tmp.c_str(), "we");
  if (!out) return;
  std::fwrite(buf, 1, static_cast<size_t>(n), out);
  std::fclose(out);
  std::rename(tmp.c_str(), f.status_file.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const Flags f = Parse(argc, argv);
  if (f.verbose) SetLogLevel(LogLevel::kDebug);
  const uint8_t n = static_cast<uint8_t>(f.node);

  can::SocketCanOptions bo;
  bo.interface = f.bus;
  bo.filters = {{0x000, CAN_SFF_MASK},      {0x080, CAN_SFF_MASK},
                {0x200u + n, CAN_SFF_MASK}, {0x300u + n, CAN_SFF_MASK},
                {0x400u + n, CAN_SFF_MASK}, {0x500u + n, CAN_SFF_MASK},
                {0x600u + n, CAN_SFF_MASK}, {0x700, 0x780}};
  auto bus = can::SocketCanBus::Open(bo);
  if (!bus.ok()) {
    std::fprintf(stderr, "omninav-simdrive: %s\n", bus.status().ToString().c_str());
    return 1;
  }

  sigset_t mask;
  sigemptyset(&mask);
  for (int s : {SIGTERM, SIGINT, SIGUSR1, SIGUSR2}) sigaddset(&mask, s);
  sigprocmask(SIG_BLOCK, &mask, nullptr);
  UniqueFd sfd(signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK));
  if (!sfd) {
    std::perror("omninav-simdrive: signalfd");
    return 1;
  }

  MonotonicClock clock;
  const Timestamp t0 = clock.now();
  sim::SimDriveOptions o;
  o.node_id = n;
  o.profile_velocity = !f.position_mode;
  o.profile_position = f.position_mode;
  o.plant.encoder_noise_counts = f.noise;
  o.plant.slip_fraction = f.slip;
  o.plant.initial_position_counts = f.initial;
  o.plant.seed = n;
  sim::SimDrive drive(**bus, o, t0);
  OMNI_INFO("simdrive", "node %d on %s, %s mode", f.node, f.bus.c_str(),
            f.position_mode ? "profile position" : "profile velocity");

  // Sleep until a frame arrives or a timer of the drive is due (at most 5 ms, for the ramps):
  // no fixed fast tick, so several drives fit in a slow emulated VM.
  Timestamp next_report = t0;
  bool fault_done = false, reboot_done = false, die_done = false;
  bool running = true;
  while (running) {
    Timestamp now = clock.now();
    const Timestamp due = std::min(drive.next_deadline(milliseconds(5)), next_report);
    if (due > now) {
      const int rc = (*bus)->wait(due - now);
      if (rc < 0 && rc != -EINTR && rc != -EAGAIN) OMNI_DEBUG("simdrive", "wait: %d", rc);
    }
    now = clock.now();
    drive.process_bus();  // frames first: a SYNC samples the plant at its own timestamp
    drive.step(now);
    const long since_ms = static_cast<long>(ToMillis(now - t0));
    if (!fault_done && f.fault_at_ms >= 0 && since_ms >= f.fault_at_ms) {
      fault_done = true;
      drive.inject_fault(motor::emcy::kOverCurrent, now);
    }
    if (!reboot_done && f.reboot_at_ms >= 0 && since_ms >= f.reboot_at_ms) {
      reboot_done = true;
      drive.reboot(now);
    }
    if (!die_done && f.die_at_ms >= 0 && since_ms >= f.die_at_ms) {
      die_done = true;
      drive.kill(now);
    }
    signalfd_siginfo si;
    while (::read(sfd.get(), &si, sizeof(si)) == static_cast<ssize_t>(sizeof(si))) {
      if (si.ssi_signo == SIGUSR1)
        drive.inject_fault(motor::emcy::kOverCurrent, now);
      else if (si.ssi_signo == SIGUSR2)
        drive.reboot(now);
      else
        running = false;
    }
    if (now >= next_report) {
      WriteStatus(f, drive, now - t0, false);
      next_report = now + milliseconds(f.report_ms);
    }
  }
  WriteStatus(f, drive, clock.now() - t0, true);
  OMNI_INFO("simdrive", "node %d: exit", f.node);
  return 0;
}
