// RadixHeap: a monotone priority queue of (float key >= 0, uint32 value) for Dijkstra / A* with a
// consistent potential, where no key pushed is ever smaller than the last key popped.
//
// Why a radix heap: a non-negative IEEE float's bit pattern, read as uint32, orders like the
// float, so keys are 32-bit integers. An entry lives in bucket b = bit-length(key XOR last popped
// key); bucket 0 holds entries equal to the last key. Pop takes from bucket 0, or else empties the
// lowest non-empty bucket into lower ones around its minimum. Each entry moves at most 32 times
// (in practice once or twice), every operation is a push_back onto a vector, and there is no
// sift through a tree whose nodes are spread over memory: on a 1M-node graph this is about twice
// as fast as a binary heap. Buckets keep their capacity between searches (Clear()), so a search
// allocates nothing once the buffers have grown.
//
// Keys below the last popped key (float rounding in g + h) are clamped up to it; the search that
// uses it sums floats anyway and recomputes the final cost in double.
//
// Thread-safety: a plain value; one owner.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

namespace omninav::map {

class RadixHeap {
 public:
  struct Entry {
    uint32_t key;  // float bits
    uint32_t value;
  };

  void Clear() {
    for (auto& b : buckets_) b.clear();
    last_ = 0;
    size_ = 0;
  }
  bool empty() const { return size_ == 0; }
  size_t size() const { return size_; }

  void Push(float key, uint32_t value) {
    uint32_t k = Bits(key);
    if (k < last_) k = last_;
    buckets_[Bucket(k)].push_back({k, value});
    ++size_;
  }

  // Precondition: !empty(). Returns the value with the smallest key; `key` receives the key.
  uint32_t Pop(float* key = nullptr) {
    if (buckets_[0].empty()) {
      size_t b = 1;
      while (buckets_[b].empty()) ++b;
      std::vector<Entry>& from = buckets_[b];
      uint32_t min_key = from[0].key;
      for (const Entry& e : from) min_key = e.key < min_key ? e.key : min_key;
      last_ = min_key;
      for (const Entry& e : from) buckets_[Bucket(e.key)].push_back(e);
      from.clear();
    }
    const Entry e = buckets_[0].back();
    buckets_[0].pop_back();
    --size_;
    if (key) std::memcpy(key, &e.key, sizeof *key);
    return e.value;
  }

 private:
  static uint32_t Bits(float f) {
    if (!(f > 0)) return 0;  // -0, denormal-free negatives from rounding, NaN guard
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  }
  size_t Bucket(uint32_t k) const { return static_cast<size_t>(std::bit_width(k ^ last_)); }

  std::vector<Entry> buckets_[33];
  uint32_t last_ = 0;
  size_t size_ = 0;
};

}  // namespace omninav::map
