// TripleBuffer<T>: single-producer, single-consumer handoff of large values (camera frames,
// obstacle grids) where the consumer wants only the newest one.
//
// Three slots; the producer fills its private slot and swaps it with the shared middle slot; the
// consumer swaps the middle slot for its own when a new value is flagged. Neither side ever
// waits, and frames the consumer was too slow to take are dropped, never queued.
//
// Thread-safety: back()/publish() from the producer thread only; fetch()/front() from the
// consumer thread only.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace omninav {

template <typename T>
class TripleBuffer {
  static constexpr uint8_t kNewBit = 0x4;
  static constexpr uint8_t kIndexMask = 0x3;

 public:
  // The producer's slot: fill it in place, then publish().
  T& back() { return slots_[back_]; }
  void publish() {
    const uint8_t old =
        middle_.exchange(static_cast<uint8_t>(back_ | kNewBit), std::memory_order_acq_rel);
    if (old & kNewBit) dropped_.fetch_add(1, std::memory_order_relaxed);
    back_ = old & kIndexMask;
    published_.fetch_add(1, std::memory_order_relaxed);
  }

  // Takes the newest published value if there is one; returns true if front() changed.
  bool fetch() {
    if (!(middle_.load(std::memory_order_relaxed) & kNewBit)) return false;
    const uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndexMask;
    return true;
  }
  // The consumer's slot; valid until the next fetch().
  T& front() { return slots_[front_]; }

  uint64_t published() const { return published_.load(std::memory_order_relaxed); }
  // Values overwritten before the consumer took them.
  uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::array<T, 3> slots_{};
  uint8_t back_ = 0;   // producer-owned
  uint8_t front_ = 1;  // consumer-owned
  std::atomic<uint8_t> middle_{2};
  std::atomic<uint64_t> published_{0};
  std::atomic<uint64_t> dropped_{0};
};

}  // namespace omninav
