// ObjectDictionary: the simulated drive's CANopen object dictionary — typed entries (1, 2 or 4
// bytes) with access rights and defaults. The SDO server and the PDO engine both go through it,
// so a PDO mapping written by the master really decides what the drive puts on the bus.
//
// Thread-safety: one thread (the simulated drive's).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>

namespace omninav::sim {

enum class Access : uint8_t { kConst, kReadOnly, kReadWrite, kWriteOnly };

struct OdEntry {
  uint8_t size = 4;  // bytes
  Access access = Access::kReadWrite;
  uint32_t value = 0;
  uint32_t default_value = 0;
  bool pdo_mappable = false;
};

class ObjectDictionary {
 public:
  void add(uint16_t index, uint8_t sub, uint8_t size, Access access, uint32_t default_value,
           bool pdo_mappable = false);

  bool has_index(uint16_t index) const { return indices_.count(index) > 0; }
  OdEntry* find(uint16_t index, uint8_t sub);
  const OdEntry* find(uint16_t index, uint8_t sub) const;

  // Raw access for the drive's own logic (no access checks).
  uint32_t get(uint16_t index, uint8_t sub) const;
  int32_t get_i32(uint16_t index, uint8_t sub) const {
    return static_cast<int32_t>(get(index, sub));
  }
  void set(uint16_t index, uint8_t sub, uint32_t value);

  // Every entry back to its default; `from`..`to` limits it to a range of indices.
  void reset(uint16_t from = 0x0000, uint16_t to = 0xFFFF);

 private:
  static uint32_t Key(uint16_t index, uint8_t sub) { return uint32_t{index} << 8 | sub; }
  std::map<uint32_t, OdEntry> entries_;
  std::set<uint16_t> indices_;
};

}  // namespace omninav::sim
