// SdoClient: runs a list of expedited SDO transfers against one node, one at a time, with a
// timeout and retries per transfer. The master uses it for the pre-operational configuration.
//
// A response is accepted only if it answers the transfer in flight (same kind, index and
// sub-index); anything else is counted as garbage and ignored, so a confused or hostile peer can
// at worst make the transfer time out. An abort from the node fails the whole sequence.
//
// Thread-safety: one thread (the master's).
#pragma once

#include <linux/can.h>

#include <optional>
#include <string>
#include <vector>

#include "drivers/base/time.h"
#include "drivers/motor/canopen_frames.h"

namespace omninav::motor {

struct SdoTransfer {
  bool write = true;  // download (write) or upload (read)
  uint16_t index = 0;
  uint8_t sub = 0;
  uint32_t value = 0;  // the value to write
  uint8_t size = 4;    // bytes to write (1, 2 or 4)
  // For reads: the value must satisfy (v & expect_mask) == expect_value.
  uint32_t expect_mask = 0;
  uint32_t expect_value = 0;
};

// An expedited write of `size` bytes (1, 2 or 4).
inline SdoTransfer SdoWrite(uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
  SdoTransfer t;
  t.write = true;
  t.index = index;
  t.sub = sub;
  t.value = value;
  t.size = size;
  return t;
}

class SdoClient {
 public:
  enum class Progress { kIdle, kBusy, kDone, kFailed };
  enum class Reply { kAccepted, kGarbage, kUnexpected };

  SdoClient(uint8_t node_id, Duration timeout, int retries)
      : node_(node_id), timeout_(timeout), retries_(retries) {}

  void begin(std::vector<SdoTransfer> transfers);
  void cancel();
  // The request frame to send now (first try or retry), if any. Call every step.
  std::optional<can_frame> poll(Timestamp now);
  // A decoded response from this node (nullopt: it did not parse).
  Reply on_response(const std::optional<SdoMessage>& m);

  Progress progress() const { return progress_; }
  size_t completed() const { return next_; }
  size_t total() const { return transfers_.size(); }
  // Why it failed: abort code (or kTimeout) and the transfer.
  uint32_t failure_code() const { return failure_code_; }
  const SdoTransfer* failed_transfer() const;
  uint64_t timeouts() const { return timeouts_; }

 private:
  uint8_t node_;
  Duration timeout_;
  int retries_;
  std::vector<SdoTransfer> transfers_;
  size_t next_ = 0;
  bool in_flight_ = false;
  bool need_send_ = false;
  int attempts_ = 0;
  Timestamp sent_at_{0};
  Progress progress_ = Progress::kIdle;
  uint32_t failure_code_ = 0;
  uint64_t timeouts_ = 0;
};

}  // namespace omninav::motor
