#include "drivers/motor/sdo_client.h"

namespace omninav::motor {

void SdoClient::begin(std::vector<SdoTransfer> transfers) {
  transfers_ = std::move(transfers);
  next_ = 0;
  in_flight_ = false;
  need_send_ = !transfers_.empty();
  attempts_ = 0;
  failure_code_ = 0;
  progress_ = transfers_.empty() ? Progress::kDone : Progress::kBusy;
}

void SdoClient::cancel() {
  transfers_.clear();
  next_ = 0;
  in_flight_ = need_send_ = false;
  progress_ = Progress::kIdle;
}

const SdoTransfer* SdoClient::failed_transfer() const {
  if (progress_ != Progress::kFailed || next_ >= transfers_.size()) return nullptr;
  return &transfers_[next_];
}

std::optional<can_frame> SdoClient::poll(Timestamp now) {
  if (progress_ != Progress::kBusy) return std::nullopt;
  if (in_flight_ && now - sent_at_ >= timeout_) {
    ++timeouts_;
    in_flight_ = false;
    if (attempts_ > retries_) {
      progress_ = Progress::kFailed;
      failure_code_ = sdo_abort::kTimeout;
      return std::nullopt;
    }
    need_send_ = true;
  }
  if (!need_send_) return std::nullopt;
  const SdoTransfer& t = transfers_[next_];
  SdoMessage m;
  m.kind = t.write ? SdoMessage::Kind::kDownloadRequest : SdoMessage::Kind::kUploadRequest;
  m.index = t.index;
  m.sub = t.sub;
  m.value = t.value;
  m.size = t.size;
  need_send_ = false;
  in_flight_ = true;
  sent_at_ = now;
  ++attempts_;
  return EncodeSdo(node_, m);
}

SdoClient::Reply SdoClient::on_response(const std::optional<SdoMessage>& m) {
  if (!m) return Reply::kGarbage;
  if (progress_ != Progress::kBusy || !in_flight_) return Reply::kUnexpected;
  const SdoTransfer& t = transfers_[next_];
  if (m->index != t.index || m->sub != t.sub) return Reply::kGarbage;
  if (m->kind == SdoMessage::Kind::kAbort) {
    in_flight_ = false;
    progress_ = Progress::kFailed;
    failure_code_ = m->value;
    return Reply::kAccepted;
  }
  const auto want =
      t.write ? SdoMessage::Kind::kDownloadResponse : SdoMessage::Kind::kUploadResponse;
  if (m->kind != want) return Reply::kGarbage;
  if (!t.write && (m->value & t.expect_mask) != t.expect_value) {
    in_flight_ = false;
    progress_ = Progress::kFailed;
    failure_code_ = sdo_abort::kValueRange;
    return Reply::kAccepted;
  }
  in_flight_ = false;
  attempts_ = 0;
  if (++next_ >= transfers_.size()) {
    progress_ = Progress::kDone;
  } else {
    need_send_ = true;
  }
  return Reply::kAccepted;
}

}  // namespace omninav::motor
