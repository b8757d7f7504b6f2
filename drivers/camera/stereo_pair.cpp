#include "drivers/camera/stereo_pair.h"

#include <time.h>

#include <utility>

namespace omninav {
namespace {

Timestamp MonoNow() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp{static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec};
}

}  // namespace

PairDecision DecidePair(Timestamp left, Timestamp right, Duration max_skew) {
  const Duration d = right - left;
  if (d <= max_skew && -d <= max_skew) return PairDecision::kPair;
  return d > Duration::zero() ? PairDecision::kDropLeft : PairDecision::kDropRight;
}

StereoPairSource::StereoPairSource(FrameSource& left, FrameSource& right, StereoPairOptions options)
    : left_(left), right_(right), options_(options) {}

Status StereoPairSource::start() {
  if (options_.max_skew < Duration::zero())
    return Status::Invalid("stereo: max_skew must not be negative");
  have_left_ = have_right_ = false;
  Status st = left_.start();
  if (!st.ok()) return st;
  st = right_.start();
  if (!st.ok()) left_.stop();
  return st;
}

void StereoPairSource::stop() {
  left_.stop();
  right_.stop();
  have_left_ = have_right_ = false;
}

Status StereoPairSource::Fill(FrameSource& src, Frame& slot, bool& have, Timestamp deadline) {
  if (have) return Status::Ok();
  const Duration remaining = std::max(Duration::zero(), deadline - MonoNow());
  Status st = src.next(slot, remaining);
  if (st.ok()) have = true;
  return st;
}

Status StereoPairSource::next(StereoFrame& out, Duration timeout) {
  const Timestamp deadline = MonoNow() + timeout;
  for (;;) {
    if (Status st = Fill(left_, pending_left_, have_left_, deadline); !st.ok()) return st;
    if (Status st = Fill(right_, pending_right_, have_right_, deadline); !st.ok()) return st;
    switch (DecidePair(pending_left_.stamp, pending_right_.stamp, options_.max_skew)) {
      case PairDecision::kPair:
        // Swap rather than copy: the caller's old buffers become the next pending slots.
        std::swap(out.left, pending_left_);
        std::swap(out.right, pending_right_);
        out.skew = out.right.stamp - out.left.stamp;
        have_left_ = have_right_ = false;
        ++stats_.pairs;
        return Status::Ok();
      case PairDecision::kDropLeft:
        have_left_ = false;
        ++stats_.dropped_left;
        break;
      case PairDecision::kDropRight:
        have_right_ = false;
        ++stats_.dropped_right;
        break;
    }
    if (MonoNow() >= deadline) return Status(ETIMEDOUT, "stereo: no pair within the timeout");
  }
}

}  // namespace omninav
