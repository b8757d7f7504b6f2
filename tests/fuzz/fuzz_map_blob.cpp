// libFuzzer target: the map file's blob decoders (storage/blob_codec.h), fed what a damaged or
// hostile map file could hold: any bytes with any declared counts and strides. Each decoder must
// return a value whose size matches the declared count, or an error; never read out of bounds.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "storage/blob_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 9) return 0;
  int64_t count = 0;
  std::memcpy(&count, data, sizeof count);
  const uint8_t selector = data[8];
  const std::span<const uint8_t> blob(data + 9, size - 9);
  using namespace omninav::storage;
  switch (selector % 4) {
    case 0: {
      const int64_t stride = (selector >> 2) == 0 ? kKeypointStrideBytes : (selector >> 2);
      auto k = DecodeKeypoints(blob, count, stride, "fuzz");
      if (k.ok() && static_cast<int64_t>(k->size()) != count) __builtin_trap();
      break;
    }
    case 1: {
      const int64_t value_bytes = (selector >> 2) % 3 == 0   ? kDescriptorU8
                                  : (selector >> 2) % 3 == 1 ? kDescriptorF32
                                                             : (selector >> 4);
      auto d = DecodeDescriptors(blob, count, kDescriptorCols, value_bytes, "fuzz");
      if (d.ok() && d->rows != count) __builtin_trap();
      break;
    }
    case 2: {
      auto f = DecodeFloats(blob, count, "fuzz");
      if (f.ok() && static_cast<int64_t>(f->size()) != count) __builtin_trap();
      break;
    }
    default: {
      auto u = DecodeU32(blob, count, "fuzz");
      if (u.ok() && static_cast<int64_t>(u->size()) != count) __builtin_trap();
      break;
    }
  }
  return 0;
}
