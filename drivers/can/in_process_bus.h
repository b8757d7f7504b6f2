// InProcessCanNetwork: a simulated CAN bus inside one process, for unit tests and the simulation
// mode. Like a real bus, every frame an endpoint sends reaches every *other* endpoint whose filter
// accepts it (the sender does not see its own frames, as with CAN_RAW's default
// CAN_RAW_RECV_OWN_MSGS = 0), stamped with the clock's time at send. Delivery order is send order,
// so a run driven by a SimClock is deterministic.
//
// Each endpoint has a bounded receive queue (a socket's receive buffer); a full queue drops the
// frame and counts an rx overflow, as the kernel would.
//
// Thread-safety: the network and its endpoints may be used from several threads (a mutex guards
// the queues); each endpoint object itself belongs to one thread. The network must outlive no one:
// endpoints keep its state alive.
#pragma once

#include <linux/can/raw.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "drivers/base/clock.h"
#include "drivers/can/can_bus.h"

namespace omninav::can {

struct InProcessBusOptions {
  size_t rx_queue_frames = 1024;
};

class InProcessCanNetwork {
 public:
  explicit InProcessCanNetwork(const Clock& clock, InProcessBusOptions options = {});
  ~InProcessCanNetwork();
  InProcessCanNetwork(const InProcessCanNetwork&) = delete;
  InProcessCanNetwork& operator=(const InProcessCanNetwork&) = delete;

  // A new endpoint. `filters` follow CAN_RAW_FILTER semantics ((id & mask) == (f.id & mask), an
  // empty list accepts every data frame); `error_mask` selects error classes (CAN_RAW_ERR_FILTER).
  std::unique_ptr<CanBus> connect(std::string name, std::vector<can_filter> filters = {},
                                  uint32_t error_mask = CAN_ERR_MASK);

  // A bus-level condition (bus-off, error passive, restarted) seen by every endpoint's controller.
  void broadcast_error(const can_frame& error_frame);

  // Observes every frame put on the bus (not error events), e.g. to record a candump log. Called
  // with the network's lock held: the tap must not call back into the network.
  using Tap = std::function<void(const CanFrameEvent& ev, const std::string& sender)>;
  void set_tap(Tap tap);

  uint64_t frames_on_bus() const;

  struct State;

 private:
  std::shared_ptr<State> state_;
};

}  // namespace omninav::can
