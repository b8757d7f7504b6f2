// Latest<T>: single-writer, many-reader mailbox for small trivially-copyable values (odometry,
// wheel commands, state snapshots, observation summaries).
//
// A sequence lock over atomic words: the writer never waits, readers retry only while a write is
// in progress and always see a complete, newest value. Because every access is atomic the pattern
// is free of data races in the C++ memory model. The words are stored with release and loaded
// with acquire instead of relaxed accesses between std::atomic_thread_fence()s: ThreadSanitizer
// does not model stand-alone fences (GCC 12 rejects them under -fsanitize=thread, -Wtsan), and on
// x86 both forms compile to plain moves. No allocation, no syscalls: safe on the control thread's
// cycle.
//
// Thread-safety: write() from exactly one thread at a time; read() from any thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <optional>
#include <type_traits>

namespace omninav {

template <typename T>
class Latest {
  static_assert(std::is_trivially_copyable_v<T>, "Latest<T> needs a trivially copyable T");
  static constexpr size_t kWords = (sizeof(T) + 7) / 8;

 public:
  void write(const T& value) {
    std::array<uint64_t, kWords> buf{};
    std::memcpy(buf.data(), &value, sizeof(T));
    const uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    // Release per word: a reader that sees any word of this write also sees the odd sequence
    // number stored before it, so it retries instead of keeping a torn value.
    for (size_t i = 0; i < kWords; ++i) words_[i].store(buf[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  // Returns nullopt until the first write.
  std::optional<T> read() const {
    std::array<uint64_t, kWords> buf{};
    uint64_t s1, s2;
    do {
      s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1) continue;
      // Acquire per word: the second sequence load below cannot move before the word loads.
      for (size_t i = 0; i < kWords; ++i) buf[i] = words_[i].load(std::memory_order_acquire);
      s2 = seq_.load(std::memory_order_relaxed);
      if (s1 == s2) break;
    } while (true);
    if (s1 == 0) return std::nullopt;
    T out{};
    // Through void*: T is trivially copyable, but GCC's -Wclass-memaccess also objects to a T
    // with default member initialisers, which is a legitimate mailbox value.
    std::memcpy(static_cast<void*>(&out), buf.data(), sizeof(T));
    return out;
  }

  // Number of completed writes; lets a reader tell whether anything new arrived.
  uint64_t version() const { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  std::atomic<uint64_t> seq_{0};
  std::array<std::atomic<uint64_t>, kWords> words_{};
};

}  // namespace omninav
