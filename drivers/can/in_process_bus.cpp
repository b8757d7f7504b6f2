#include "drivers/can/in_process_bus.h"

#include <poll.h>
#include <sys/eventfd.h>

#include <cerrno>
#include <deque>
#include <mutex>

#include "drivers/base/unique_fd.h"

namespace omninav::can {

struct Endpoint;

struct InProcessCanNetwork::State {
  const Clock* clock = nullptr;
  InProcessBusOptions options;
  std::mutex mu;
  std::vector<Endpoint*> endpoints;  // guarded by mu
  Tap tap;                           // guarded by mu
  uint64_t frames_on_bus = 0;        // guarded by mu
};

namespace {

bool Accepts(const std::vector<can_filter>& filters, uint32_t error_mask, const can_frame& f) {
  if (f.can_id & CAN_ERR_FLAG) return (f.can_id & error_mask & CAN_ERR_MASK) != 0;
  if (filters.empty()) return true;
  for (const can_filter& flt : filters) {
    const bool inverted = flt.can_id & CAN_INV_FILTER;
    const uint32_t fid = flt.can_id & ~CAN_INV_FILTER;
    const bool match = (f.can_id & flt.can_mask) == (fid & flt.can_mask);
    if (match != inverted) return true;
  }
  return false;
}

}  // namespace

struct Endpoint final : public CanBus {
  Endpoint(std::shared_ptr<InProcessCanNetwork::State> s, std::string n, std::vector<can_filter> f,
           uint32_t em)
      : state(std::move(s)),
        name(std::move(n)),
        filters(std::move(f)),
        error_mask(em),
        event(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
    std::lock_guard lock(state->mu);
    state->endpoints.push_back(this);
  }
  ~Endpoint() override {
    std::lock_guard lock(state->mu);
    std::erase(state->endpoints, this);
  }

  // Called with state->mu held.
  void deliver(const CanFrameEvent& ev) {
    if (!Accepts(filters, error_mask, ev.frame)) return;
    if (queue.size() >= state->options.rx_queue_frames) {
      ++counters.rx_overflows;
      return;
    }
    const bool was_empty = queue.empty();
    queue.push_back(ev);
    if (was_empty && event.valid()) {
      const uint64_t one = 1;
      [[maybe_unused]] ssize_t w = ::write(event.get(), &one, sizeof(one));
    }
  }

  int send(const can_frame& frame) override {
    if (frame.len > CAN_MAX_DLEN) return -EINVAL;
    CanFrameEvent ev;
    ev.frame = frame;
    ev.timestamp = state->clock->now();
    std::lock_guard lock(state->mu);
    ++state->frames_on_bus;
    ++counters.tx_frames;
    if (state->tap) state->tap(ev, name);
    for (Endpoint* e : state->endpoints)
      if (e != this) e->deliver(ev);
    return 0;
  }

  int receive(CanFrameEvent* out) override {
    std::lock_guard lock(state->mu);
    if (queue.empty()) return 0;
    *out = queue.front();
    queue.pop_front();
    if (out->is_error())
      ++counters.rx_error_events;
    else
      ++counters.rx_frames;
    if (queue.empty() && event.valid()) {
      uint64_t v;
      [[maybe_unused]] ssize_t r = ::read(event.get(), &v, sizeof(v));
    }
    return 1;
  }

  int wait(Duration timeout) override {
    {
      std::lock_guard lock(state->mu);
      if (!queue.empty()) return 1;
    }
    if (!event.valid()) return -EBADF;
    pollfd p{event.get(), POLLIN, 0};
    const int64_t ns = timeout.count() < 0 ? 0 : timeout.count();
    const timespec ts{static_cast<time_t>(ns / 1'000'000'000),
                      static_cast<long>(ns % 1'000'000'000)};
    const int rc = ::ppoll(&p, 1, &ts, nullptr);
    if (rc < 0) return -errno;
    return rc;
  }

  int fd() const override { return event.get(); }

  CanBusStats stats() const override {
    std::lock_guard lock(state->mu);
    return counters;
  }

  std::shared_ptr<InProcessCanNetwork::State> state;
  std::string name;
  std::vector<can_filter> filters;
  uint32_t error_mask;
  UniqueFd event;
  std::deque<CanFrameEvent> queue;  // guarded by state->mu
  CanBusStats counters;             // guarded by state->mu
};

InProcessCanNetwork::InProcessCanNetwork(const Clock& clock, InProcessBusOptions options)
    : state_(std::make_shared<State>()) {
  state_->clock = &clock;
  state_->options = options;
}

InProcessCanNetwork::~InProcessCanNetwork() = default;

std::unique_ptr<CanBus> InProcessCanNetwork::connect(std::string name,
                                                     std::vector<can_filter> filters,
                                                     uint32_t error_mask) {
  return std::make_unique<Endpoint>(state_, std::move(name), std::move(filters), error_mask);
}

void InProcessCanNetwork::broadcast_error(const can_frame& error_frame) {
  CanFrameEvent ev;
  ev.frame = error_frame;
  ev.frame.can_id |= CAN_ERR_FLAG;
  ev.timestamp = state_->clock->now();
  std::lock_guard lock(state_->mu);
  for (Endpoint* e : state_->endpoints) e->deliver(ev);
}

void InProcessCanNetwork::set_tap(Tap tap) {
  std::lock_guard lock(state_->mu);
  state_->tap = std::move(tap);
}

uint64_t InProcessCanNetwork::frames_on_bus() const {
  std::lock_guard lock(state_->mu);
  return state_->frames_on_bus;
}

}  // namespace omninav::can
