#include "drivers/sim/drive/object_dictionary.h"

namespace omninav::sim {
namespace {
uint32_t Mask(uint8_t size) {
  return size >= 4 ? 0xFFFFFFFFu : (1u << (8 * size)) - 1;
}
}  // namespace

void ObjectDictionary::add(uint16_t index, uint8_t sub, uint8_t size, Access access,
                           uint32_t default_value, bool pdo_mappable) {
  OdEntry e;
  e.size = size;
  e.access = access;
  e.default_value = default_value & Mask(size);
  e.value = e.default_value;
  e.pdo_mappable = pdo_mappable;
  entries_[Key(index, sub)] = e;
  indices_.insert(index);
}

OdEntry* ObjectDictionary::find(uint16_t index, uint8_t sub) {
  auto it = entries_.find(Key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

const OdEntry* ObjectDictionary::find(uint16_t index, uint8_t sub) const {
  auto it = entries_.find(Key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

uint32_t ObjectDictionary::get(uint16_t index, uint8_t sub) const {
  const OdEntry* e = find(index, sub);
  return e ? e->value : 0;
}

void ObjectDictionary::set(uint16_t index, uint8_t sub, uint32_t value) {
  if (OdEntry* e = find(index, sub)) e->value = value & Mask(e->size);
}

void ObjectDictionary::reset(uint16_t from, uint16_t to) {
  for (auto& [key, e] : entries_) {
    const uint16_t index = static_cast<uint16_t>(key >> 8);
    if (index >= from && index <= to) e.value = e.default_value;
  }
}

}  // namespace omninav::sim
