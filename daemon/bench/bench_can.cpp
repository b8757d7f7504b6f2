// `omninav-bench can`: CAN command latency and odometry frame loss.
//
//   omninav-bench can [--seconds 600] [--drop 0.01] [--cycles 2000] [--bus vcan0]
//
// 1. Command latency on the in-process bus: wall time from calling DiffDriveMaster::step() to the
//    RPDO being receivable by another endpoint (the cost of the master's cycle + the bus).
// 2. With --bus IFACE (SocketCAN, e.g. vcan0 in the HIL VM): the same master and two SimDrives on
//    kernel sockets, in real time; latency from step() to the kernel's receive timestamp of the
//    RPDO on a monitoring socket, and to the monitor's userland.
// 2b. The stereo pan head (third node, profile position mode), in-process: wall time from
//    set_pan_target() + step() to the RPDO carrying the new set-point (controlword bit 4) being
//    receivable; and on the simulated clock, from a new pan command to the drive's acknowledge
//    (statusword bit 12 seen by the master) and to target reached, for 0.5 rad steps.
// 3. Odometry frame loss at 100 Hz for --seconds of simulated time (SimClock, in-process bus),
//    once clean and once with --drop of the master's received frames lost, with a moving profile;
//    reports TPDO2 frames expected/lost, odometry updates, and the wheel-angle error against the
//    plant at the end.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "daemon/bench/args.h"
#include "daemon/bench/bench_command.h"
#include "drivers/base/clock.h"
#include "drivers/can/faulty_bus.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/can/socketcan_bus.h"
#include "drivers/motor/canopen_frames.h"
#include "drivers/motor/diff_drive_master.h"
#include "drivers/sim/drive/can_lockstep.h"
#include "drivers/sim/drive/sim_drive.h"

namespace omninav::bench {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using SteadyClock = std::chrono::steady_clock;

struct Percentiles {
  double p50, p99, max;
};
Percentiles Summarise(std::vector<double> v) {
  if (v.empty()) return {0, 0, 0};
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 99 / 100)], v.back()};
}

motor::DiffDriveOptions Options(bool head = false) {
  motor::DiffDriveOptions o;
  o.geometry.counts_per_rev = 4096;
  o.geometry.invert_right = true;
  if (head) o.head.node_id = 3;
  return o;
}

// The in-process robot: master (behind a fault wrapper), two drives, a monitor endpoint.
struct InProcessRig {
  explicit InProcessRig(const can::CanFaultOptions& faults = {}, bool with_head = false)
      : clock(Timestamp{seconds(10)}),
        net(clock),
        mep(net.connect("master")),
        lep(net.connect("left")),
        rep(net.connect("right")),
        monitor(net.connect("monitor", {{with_head ? 0x203u : 0x201u, CAN_SFF_MASK}})),
        faulty(*mep, clock, faults),
        left(*lep, Drive(1), clock.now()),
        right(*rep, Drive(2), clock.now()),
        master(faulty, Options(with_head)),
        loop(clock, milliseconds(1)) {
    loop.add(master);
    loop.add(left);
    loop.add(right);
    if (with_head) {
      hep = net.connect("head");
      sim::SimDriveOptions o = Drive(3);
      o.profile_velocity = false;
      o.profile_position = true;
      head = std::make_unique<sim::SimDrive>(*hep, o, clock.now());
      loop.add(*head);
    }
  }
  static sim::SimDriveOptions Drive(uint8_t n) {
    sim::SimDriveOptions o;
    o.node_id = n;
    return o;
  }
  bool bring_up() {
    if (!master.start().ok()) return false;
    for (int i = 0; i < 5000; ++i) {
      master.set_wheel_velocities(0, 0, clock.now());
      master.set_pan_target(0, clock.now());
      loop.tick();
      if (master.state().motion_allowed && (!head || master.head_state().motion_allowed))
        return true;
    }
    return false;
  }
  SimClock clock;
  can::InProcessCanNetwork net;
  std::unique_ptr<can::CanBus> mep, lep, rep, monitor, hep;
  can::FaultyCanBus faulty;
  sim::SimDrive left, right;
  std::unique_ptr<sim::SimDrive> head;
  motor::DiffDriveMaster master;
  sim::CanLockstep loop;
};

int InProcessLatency(long cycles) {
  InProcessRig rig;
  if (!rig.bring_up()) {
    std::fprintf(stderr, "can: in-process bring-up failed\n");
    return 1;
  }
  std::vector<double> us;
  can::CanFrameEvent ev;
  while (rig.monitor->receive(&ev) == 1) {
  }
  for (long i = 0; i < cycles; ++i) {
    // Advance to the next SYNC deadline, then time step() -> RPDO receivable.
    rig.clock.advance_to(rig.master.next_deadline());
    const Timestamp now = rig.clock.now();
    rig.master.set_wheel_velocities(2.0, 2.0, now);
    const auto t0 = SteadyClock::now();
    rig.master.step(now);
    bool got = false;
    while (rig.monitor->receive(&ev) == 1) got |= ev.id() == 0x201;
    const auto t1 = SteadyClock::now();
    if (got) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    rig.left.step(now);
    rig.right.step(now);
    for (int round = 0; round < 10; ++round)
      if (rig.left.process_bus() + rig.right.process_bus() + rig.master.process_bus() == 0) break;
  }
  const Percentiles p = Summarise(us);
  std::printf(
      "can latency in-process: step() -> RPDO on the bus: p50 %.2f us, p99 %.2f us, "
      "max %.2f us over %zu cycles\n",
      p.p50, p.p99, p.max, us.size());
  return us.size() > static_cast<size_t>(cycles) / 2 ? 0 : 1;
}

int HeadLatency(long cycles) {
  InProcessRig rig({}, /*with_head=*/true);
  if (!rig.bring_up()) {
    std::fprintf(stderr, "can: in-process bring-up with the head failed\n");
    return 1;
  }
  const motor::PanHeadOptions& h = rig.master.options().head;
  std::vector<double> wall_us, ack_ms, reached_ms;
  can::CanFrameEvent ev;
  double pan = 0.0;
  for (long i = 0; i < cycles; ++i) {
    // A new 0.5 rad step, alternating sides; tick until the master's next SYNC is due.
    pan = (i % 2 == 0) ? 0.5 : 0.0;
    const uint64_t acked = rig.master.head_state().setpoints_acknowledged;
    while (rig.monitor->receive(&ev) == 1) {
    }
    rig.clock.advance_to(rig.master.next_deadline());
    const Timestamp t0 = rig.clock.now();
    const auto w0 = SteadyClock::now();
    rig.master.set_wheel_velocities(0, 0, t0);
    rig.master.set_pan_target(pan, t0);
    rig.master.step(t0);
    bool got = false;
    while (rig.monitor->receive(&ev) == 1)
      got |= (motor::GetU16(ev.frame.data) & motor::cw::kNewSetpoint) != 0;
    const auto w1 = SteadyClock::now();
    if (got) wall_us.push_back(std::chrono::duration<double, std::micro>(w1 - w0).count());
    // Let the peers answer, then run on the simulated clock until acknowledged and reached.
    rig.left.step(t0);
    rig.right.step(t0);
    rig.head->step(t0);
    for (int round = 0; round < 10; ++round)
      if (rig.left.process_bus() + rig.right.process_bus() + rig.head->process_bus() +
              rig.master.process_bus() ==
          0)
        break;
    bool have_ack = false;
    const Timestamp limit = t0 + seconds(2);
    while (rig.clock.now() < limit) {
      const motor::PanHeadState s = rig.master.head_state();
      if (!have_ack && s.setpoints_acknowledged > acked) {
        have_ack = true;
        ack_ms.push_back(ToMillis(rig.clock.now() - t0));
      }
      if (have_ack && s.target_reached && std::abs(s.position_rad - pan) < h.counts_to_rad(1)) {
        reached_ms.push_back(ToMillis(rig.clock.now() - t0));
        break;
      }
      rig.master.set_wheel_velocities(0, 0, rig.clock.now());
      rig.master.set_pan_target(pan, rig.clock.now());
      rig.loop.tick();
    }
  }
  const Percentiles w = Summarise(wall_us), a = Summarise(ack_ms), r = Summarise(reached_ms);
  std::printf(
      "can head in-process: set_pan_target + step() -> set-point RPDO on the bus: p50 %.2f us, "
      "p99 %.2f us, max %.2f us over %zu commands\n",
      w.p50, w.p99, w.max, wall_us.size());
  std::printf(
      "can head simulated time, 0.5 rad steps: command -> set-point acknowledged p50 %.1f ms, "
      "max %.1f ms; -> target reached (measured at SYNC) p50 %.1f ms, max %.1f ms (%zu of %ld "
      "steps reached)\n",
      a.p50, a.max, r.p50, r.max, reached_ms.size(), cycles);
  return reached_ms.size() == static_cast<size_t>(cycles) ? 0 : 1;
}

int SocketCanLatency(const std::string& iface, long cycles) {
  auto open = [&](std::vector<can_filter> filters) {
    can::SocketCanOptions o;
    o.interface = iface;
    o.filters = std::move(filters);
    return can::SocketCanBus::Open(o);
  };
  auto mbus = open(motor::DiffDriveMaster::Filters(Options()));
  auto lbus = open({});
  auto rbus = open({});
  auto mon = open({{0x201, CAN_SFF_MASK}});
  if (!mbus.ok() || !lbus.ok() || !rbus.ok() || !mon.ok()) {
    std::fprintf(stderr, "can: cannot open %s: %s\n", iface.c_str(),
                 (!mbus.ok()  ? mbus.status()
                  : !mon.ok() ? mon.status()
                              : lbus.status())
                     .ToString()
                     .c_str());
    return 1;
  }
  MonotonicClock clock;
  sim::SimDrive left(**lbus, InProcessRig::Drive(1), clock.now());
  sim::SimDrive right(**rbus, InProcessRig::Drive(2), clock.now());
  motor::DiffDriveMaster master(**mbus, Options());
  if (!master.start().ok()) return 1;
  auto service = [&](Timestamp until) {
    // One thread plays master and both drives; wake every millisecond.
    while (clock.now() < until) {
      const Timestamp next = std::min(until, clock.now() + milliseconds(1));
      (*mbus)->wait(next - clock.now());
      left.process_bus();
      right.process_bus();
      master.process_bus();
      const Timestamp now = clock.now();
      left.step(now);
      right.step(now);
      if (now >= master.next_deadline()) {
        master.set_wheel_velocities(2.0, 2.0, now);
        master.step(now);
      }
    }
  };
  const Timestamp up_end = clock.now() + seconds(20);
  while (!master.state().motion_allowed && clock.now() < up_end)
    service(clock.now() + milliseconds(10));
  if (!master.state().motion_allowed) {
    std::fprintf(stderr, "can: bring-up on %s failed (stop reasons 0x%x)\n", iface.c_str(),
                 master.state().stop_reasons);
    return 1;
  }
  can::CanFrameEvent ev;
  while ((*mon)->receive(&ev) == 1) {
  }
  std::vector<double> kernel_us, user_us;
  long held_cycles = 0, heartbeat_only = 0, missing = 0, early_stamps = 0;
  for (long i = 0; i < cycles; ++i) {
    service(master.next_deadline() - std::chrono::microseconds(200));
    clock.sleep_until(master.next_deadline());
    // Only the RPDO this step sends counts: frames still queued from servicing are older.
    while ((*mon)->receive(&ev) == 1) {
    }
    const Timestamp t0 = clock.now();
    // A cycle in which the master holds the wheels (e.g. a drive's heartbeat went late in a slow
    // VM and it is being reconfigured) sends no RPDO to node 1: counted apart, not timed.
    const bool allowed = master.state().motion_allowed;
    const uint64_t syncs = master.state().counters.sync_sent;
    master.set_wheel_velocities(2.0, 2.0, t0);
    master.step(t0);
    // RPDOs go out with SYNC; a deadline that was only the master's heartbeat sends none.
    if (master.state().counters.sync_sent == syncs) {
      ++heartbeat_only;
      continue;
    }
    if (!allowed) {
      ++held_cycles;
      continue;
    }
    const Timestamp give_up = t0 + milliseconds(50);
    bool seen = false;
    while (!seen && clock.now() < give_up && (*mon)->wait(give_up - clock.now()) > 0) {
      while ((*mon)->receive(&ev) == 1) {
        if (ev.id() != 0x201) continue;
        const Timestamp user = clock.now();
        seen = true;
        // The kernel stamp is CLOCK_REALTIME moved onto CLOCK_MONOTONIC by an offset read in
        // userland; a stall between the two clock reads can put it before t0.
        if (ev.timestamp < t0) {
          ++early_stamps;
        } else {
          kernel_us.push_back(std::chrono::duration<double, std::micro>(ev.timestamp - t0).count());
        }
        user_us.push_back(std::chrono::duration<double, std::micro>(user - t0).count());
        break;
      }
    }
    if (!seen) ++missing;
  }
  const Percentiles k = Summarise(kernel_us), u = Summarise(user_us);
  std::printf(
      "can latency SocketCAN %s: step() -> RPDO kernel rx timestamp: p50 %.1f us, p99 "
      "%.1f us, max %.1f us; -> monitor userland: p50 %.1f us, p99 %.1f us (%zu cycles)\n",
      iface.c_str(), k.p50, k.p99, k.max, u.p50, u.p99, user_us.size());
  const auto s = master.state();
  // One thread plays master and drives here and waits on the monitor after each step, so the
  // drives answer SYNC late: the odometry count below is this bench's, not the master's quality
  // (that is the 100 Hz loss figure further down, and the HIL motor test).
  std::printf("can SocketCAN %s: SYNC %llu, odometry frames late %llu of %llu, tx errors %llu\n",
              iface.c_str(), static_cast<unsigned long long>(s.counters.sync_sent),
              static_cast<unsigned long long>(s.counters.odometry_frames_lost),
              static_cast<unsigned long long>(s.counters.odometry_frames_expected),
              static_cast<unsigned long long>(s.counters.tx_errors));
  // A figure from a run in which RPDOs went missing or the drives stopped would be no figure.
  std::printf(
      "can SocketCAN %s: %zu of %ld deadlines timed, %ld heartbeat-only, %ld with the wheels "
      "held, %ld RPDOs not seen within 50 ms, %ld kernel stamps before the step (clock-offset "
      "read stalled)\n",
      iface.c_str(), user_us.size(), cycles, heartbeat_only, held_cycles, missing, early_stamps);
  if (missing > 0 || held_cycles > cycles / 10 || !s.motion_allowed) {
    std::fprintf(stderr, "can: SocketCAN %s: %ld RPDOs missing, %ld cycles held, motion %s\n",
                 iface.c_str(), missing, held_cycles, s.motion_allowed ? "allowed" : "stopped");
    return 1;
  }
  return 0;
}

int OdometryLoss(double sim_seconds, double drop) {
  can::CanFaultOptions f;
  f.rx_drop_probability = drop;
  f.match_id = 0x280;
  f.match_mask = 0x780;  // TPDO2 of any node
  f.seed = 7;
  InProcessRig rig(f);
  if (!rig.bring_up()) {
    std::fprintf(stderr, "can: bring-up failed\n");
    return 1;
  }
  const auto start_counters = rig.master.state().counters;
  const double l0 = rig.left.plant().true_position_counts();
  const motor::Odometry o0 = rig.master.odometry();
  const auto w0 = SteadyClock::now();
  const Timestamp t_begin = rig.clock.now();
  rig.loop.run_for(FromSeconds(sim_seconds), [&](Timestamp now) {
    // A slow weave: both wheels between 1 and 5 rad/s, out of phase.
    const double t = ToSeconds(now - t_begin);
    rig.master.set_wheel_velocities(3.0 + 2.0 * std::sin(t * 0.5), 3.0 + 2.0 * std::cos(t * 0.3),
                                    now);
  });
  const double wall = std::chrono::duration<double>(SteadyClock::now() - w0).count();
  const auto c = rig.master.state().counters;
  const uint64_t expected = c.odometry_frames_expected - start_counters.odometry_frames_expected;
  const uint64_t lost = c.odometry_frames_lost - start_counters.odometry_frames_lost;
  const uint64_t updates = c.odometry_updates - start_counters.odometry_updates;
  const motor::WheelGeometry& g = rig.master.options().geometry;
  const double true_l = g.counts_to_rad(rig.left.plant().true_position_counts() - l0);
  const double odo_l = rig.master.odometry().left_wheel_rad - o0.left_wheel_rad;
  std::printf(
      "can odometry %.0f s simulated at 100 Hz, injected TPDO2 drop %.2f %%: expected %llu, "
      "lost %llu (%.3f %%), odometry updates %llu, motion held %s, left wheel %.1f rad, "
      "odometry - plant %.4f rad; %.1f s wall\n",
      sim_seconds, drop * 100, static_cast<unsigned long long>(expected),
      static_cast<unsigned long long>(lost), expected ? 100.0 * lost / expected : 0.0,
      static_cast<unsigned long long>(updates), rig.master.state().stop_reasons ? "yes" : "no",
      true_l, odo_l - true_l, wall);
  return 0;
}

int RunCan(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"seconds", "drop", "cycles", "bus"});
  if (!args.ok()) {
    std::fprintf(stderr, "can: %s\n", args.status().ToString().c_str());
    return 2;
  }
  auto secs = args->num("seconds", 600);
  auto drop = args->num("drop", 0.01);
  auto cycles = args->integer("cycles", 2000);
  if (!secs.ok() || !drop.ok() || !cycles.ok() || *secs <= 0 || *drop < 0 || *drop > 1 ||
      *cycles <= 0) {
    std::fprintf(stderr, "can: bad --seconds/--drop/--cycles\n");
    return 2;
  }
  SetLogLevel(LogLevel::kWarning);
  int rc = InProcessLatency(*cycles);
  rc |= HeadLatency(std::min<long>(*cycles, 200));
  if (args->has("bus")) rc |= SocketCanLatency(args->str("bus"), *cycles);
  rc |= OdometryLoss(*secs, 0.0);
  if (*drop > 0) rc |= OdometryLoss(*secs, *drop);
  return rc;
}

}  // namespace
OMNINAV_BENCH_COMMAND(can, "CAN command latency and odometry frame loss (--seconds --drop --bus)",
                      RunCan);
}  // namespace omninav::bench
