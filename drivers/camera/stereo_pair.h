// StereoPairSource: left and right frames paired by timestamp with a bounded skew.
//
// Two free-running cameras (or a hardware-synchronised pair whose frames still arrive one at a
// time) deliver frames independently. A pair is emitted only when |right.stamp - left.stamp| <=
// max_skew; otherwise the older frame can never find a partner (stamps only grow), so it is
// dropped and counted, and the next frame of that side is taken. The pairing itself
// (StereoPairer) is pure and unit-tested; StereoPairSource drives it from two FrameSources.
//
// Thread-safety: one capture thread calls everything; both FrameSources belong to that thread.
#pragma once

#include <cstdint>

#include "drivers/base/time.h"
#include "drivers/camera/frame_source.h"

namespace omninav {

struct StereoFrame {
  Frame left;
  Frame right;
  Duration skew{0};  // right.stamp - left.stamp
};

struct StereoPairOptions {
  Duration max_skew = std::chrono::milliseconds(5);
};

struct StereoStats {
  uint64_t pairs = 0;
  uint64_t dropped_left = 0;   // left frames that had no right partner within max_skew
  uint64_t dropped_right = 0;  // likewise
};

// The pairing decision for the two oldest pending frames.
enum class PairDecision { kPair, kDropLeft, kDropRight };
PairDecision DecidePair(Timestamp left, Timestamp right, Duration max_skew);

class StereoPairSource {
 public:
  // The sources must outlive this object.
  StereoPairSource(FrameSource& left, FrameSource& right, StereoPairOptions options = {});

  // Starts both; if the right one fails the left one is stopped again.
  Status start();
  void stop();
  // Waits up to `timeout` in total for a pair. Errors of either source pass through (ETIMEDOUT,
  // ENODEV ...); a frame already taken from the other side is kept for the next call.
  Status next(StereoFrame& out, Duration timeout);

  const StereoStats& stats() const { return stats_; }

 private:
  Status Fill(FrameSource& src, Frame& slot, bool& have, Timestamp deadline);

  FrameSource& left_;
  FrameSource& right_;
  StereoPairOptions options_;
  Frame pending_left_, pending_right_;
  bool have_left_ = false, have_right_ = false;
  StereoStats stats_;
};

}  // namespace omninav
