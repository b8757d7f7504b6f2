#include "tests/drivers/motor/bus_trace_check.h"

#include <algorithm>
#include <cstdio>

#include "drivers/motor/canopen_frames.h"

namespace omninav::motor::testing {

std::string TraceReport::summary() const {
  std::string s;
  char buf[128];
  std::snprintf(buf, sizeof(buf), "SYNC: %zu frames, median %.2f ms, p99 %.2f ms", sync_count,
                sync_median_ms, sync_p99_ms);
  s = buf;
  for (const auto& f : failures) s += "\n  FAIL: " + f;
  return s;
}

namespace {

// Index of the first frame at or after `from` that satisfies `pred`, or npos.
template <typename Pred>
size_t Find(const std::vector<can::CanFrameEvent>& t, size_t from, Pred pred) {
  for (size_t i = from; i < t.size(); ++i)
    if (!t[i].is_error() && pred(t[i])) return i;
  return std::string::npos;
}

}  // namespace

TraceReport CheckCia402Trace(const std::vector<can::CanFrameEvent>& t, const TraceExpectations& w) {
  TraceReport r;
  auto fail = [&](std::string s) { r.failures.push_back(std::move(s)); };
  constexpr size_t npos = std::string::npos;

  std::vector<uint8_t> nodes = w.drive_nodes;
  nodes.insert(nodes.end(), w.position_nodes.begin(), w.position_nodes.end());
  for (uint8_t n : nodes) {
    const bool position_mode =
        std::find(w.position_nodes.begin(), w.position_nodes.end(), n) != w.position_nodes.end();
    const uint32_t want_mode = position_mode ? 1 : 3;
    const std::string node = "node " + std::to_string(n) + ": ";
    const size_t reset = Find(t, 0, [&](const can::CanFrameEvent& e) {
      return e.id() == cob::kNmt && e.frame.len == 2 && e.frame.data[0] == 0x81 &&
             (e.frame.data[1] == n || e.frame.data[1] == 0);
    });
    if (reset == npos) {
      fail(node + "no NMT reset node");
      continue;
    }
    const size_t boot = Find(t, reset, [&](const can::CanFrameEvent& e) {
      return e.id() == cob::kHeartbeat + n && e.frame.len == 1 && e.frame.data[0] == 0;
    });
    if (boot == npos) {
      fail(node + "no boot-up after the NMT reset");
      continue;
    }
    // SDO configuration: every request answered, the key objects written.
    size_t requests = 0, answered = 0, aborts = 0;
    bool mode_written = false, hb = false, consumer = false, rpdo_map = false, tpdo1_map = false,
         tpdo2_map = false;
    const size_t start = Find(t, boot, [&](const can::CanFrameEvent& e) {
      return e.id() == cob::kNmt && e.frame.len == 2 && e.frame.data[0] == 0x01 &&
             (e.frame.data[1] == n || e.frame.data[1] == 0);
    });
    if (start == npos) {
      fail(node + "no NMT start after boot-up");
      continue;
    }
    for (size_t i = boot; i < start; ++i) {
      const auto& e = t[i];
      if (e.is_error()) continue;
      if (e.id() == cob::kSdoRequest + n) {
        ++requests;
        if (auto m = DecodeSdoRequest(e.frame);
            m && m->kind == SdoMessage::Kind::kDownloadRequest) {
          mode_written |= m->index == od::kModesOfOperation && m->value == want_mode;
          hb |= m->index == od::kProducerHeartbeat && m->value > 0;
          consumer |= m->index == od::kConsumerHeartbeat && m->sub == 1 &&
                      (m->value >> 16) == w.master_node;
          rpdo_map |= m->index == od::kRpdo1Map && m->sub == 0 && m->value == 2;
          tpdo1_map |= m->index == od::kTpdo1Map && m->sub == 0 && m->value == 2;
          tpdo2_map |= m->index == od::kTpdo2Map && m->sub == 0 && m->value == 2;
        }
      } else if (e.id() == cob::kSdoResponse + n) {
        auto m = DecodeSdoResponse(e.frame);
        if (m && m->kind == SdoMessage::Kind::kAbort)
          ++aborts;
        else if (m)
          ++answered;
      }
    }
    if (requests == 0) fail(node + "no SDO configuration between boot-up and NMT start");
    if (answered < requests) fail(node + "not every SDO request was answered");
    if (aborts) fail(node + "SDO aborts during configuration");
    if (!mode_written)
      fail(node + "mode of operation " + std::to_string(want_mode) + " not written");
    if (!hb || !consumer) fail(node + "heartbeat producer/consumer not configured");
    if (!rpdo_map || !tpdo1_map || !tpdo2_map) fail(node + "PDO mappings not written explicitly");

    // The enable ladder: controlwords in order, each confirmed by the statusword.
    const uint16_t ladder[] = {0x0006, 0x0007, 0x000F};
    const PowerState confirm[] = {PowerState::kReadyToSwitchOn, PowerState::kSwitchedOn,
                                  PowerState::kOperationEnabled};
    size_t at = start;
    for (int hop = 0; hop < 3 && at != npos; ++hop) {
      at = Find(t, at, [&](const can::CanFrameEvent& e) {
        return e.id() == cob::kRpdo1 + n && e.frame.len >= 2 && GetU16(e.frame.data) == ladder[hop];
      });
      if (at == npos) {
        fail(node + "ladder controlword " + std::to_string(ladder[hop]) + " never sent");
        break;
      }
      at = Find(t, at, [&](const can::CanFrameEvent& e) {
        return e.id() == cob::kTpdo1 + n && e.frame.len >= 2 &&
               DecodeStatusword(GetU16(e.frame.data)) == confirm[hop];
      });
      if (at == npos) fail(node + "ladder hop " + std::to_string(hop + 1) + " not confirmed");
    }
    if (at != npos && w.expect_motion && position_mode) {
      const size_t rise = Find(t, at, [&](const can::CanFrameEvent& e) {
        return e.id() == cob::kRpdo1 + n && e.frame.len == 6 &&
               (GetU16(e.frame.data) & cw::kNewSetpoint);
      });
      const size_t ack = rise == npos ? npos : Find(t, rise, [&](const can::CanFrameEvent& e) {
        return e.id() == cob::kTpdo1 + n && e.frame.len >= 2 &&
               (GetU16(e.frame.data) & sw::kSetpointAcknowledge);
      });
      const size_t fall = ack == npos ? npos : Find(t, ack, [&](const can::CanFrameEvent& e) {
        return e.id() == cob::kRpdo1 + n && e.frame.len == 6 &&
               !(GetU16(e.frame.data) & cw::kNewSetpoint);
      });
      if (rise == npos) fail(node + "no set-point (controlword bit 4) after operation enabled");
      if (rise != npos && ack == npos) fail(node + "set-point never acknowledged (bit 12)");
      if (ack != npos && fall == npos) fail(node + "bit 4 not dropped after the acknowledge");
    } else if (at != npos && w.expect_motion) {
      const size_t moving = Find(t, at, [&](const can::CanFrameEvent& e) {
        return e.id() == cob::kRpdo1 + n && e.frame.len == 6 && GetI32(e.frame.data + 2) != 0;
      });
      if (moving == npos) fail(node + "no RPDO with a velocity after operation enabled");
    }
    // Heartbeats from the drive, operational after the start.
    const size_t hb_op = Find(t, start, [&](const can::CanFrameEvent& e) {
      return e.id() == cob::kHeartbeat + n && e.frame.len == 1 && e.frame.data[0] == 0x05;
    });
    if (hb_op == npos) fail(node + "no operational heartbeat from the drive");
    const size_t tpdo2 = Find(t, start, [&](const can::CanFrameEvent& e) {
      return e.id() == cob::kTpdo2 + n && e.frame.len == 8;
    });
    if (tpdo2 == npos) fail(node + "no TPDO2 (position) from the drive");
  }

  // SYNC period.
  std::vector<double> gaps;
  Timestamp last{-1};
  for (const auto& e : t) {
    if (e.is_error() || e.id() != cob::kSync || e.frame.len != 0) continue;
    if (last.count() >= 0) gaps.push_back(ToMillis(e.timestamp - last));
    last = e.timestamp;
    ++r.sync_count;
  }
  if (gaps.size() < 10) {
    fail("fewer than 10 SYNC frames");
  } else {
    std::sort(gaps.begin(), gaps.end());
    r.sync_median_ms = gaps[gaps.size() / 2];
    r.sync_p99_ms = gaps[std::min(gaps.size() - 1, gaps.size() * 99 / 100)];
    const double want = ToMillis(w.sync_period);
    if (std::abs(r.sync_median_ms - want) > want * w.sync_period_tolerance)
      fail("SYNC median period " + std::to_string(r.sync_median_ms) + " ms, want " +
           std::to_string(want));
  }
  // The master's heartbeat.
  size_t master_hb = 0;
  for (const auto& e : t)
    if (!e.is_error() && e.id() == cob::kHeartbeat + w.master_node && e.frame.len == 1 &&
        e.frame.data[0] == 0x05)
      ++master_hb;
  if (master_hb < 2) fail("master heartbeat missing");
  return r;
}

}  // namespace omninav::motor::testing
