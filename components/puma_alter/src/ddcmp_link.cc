#include "hpt/puma_alter/ddcmp_link.h"

#include <algorithm>
#include <limits>

namespace hpt::puma_alter {
namespace {
// True when `x` lies in (lo, hi] modulo 256 (the acknowledgement window).
bool InWindow(std::uint8_t lo, std::uint8_t x, std::uint8_t hi) {
  const auto dx = static_cast<std::uint8_t>(x - lo);
  const auto dh = static_cast<std::uint8_t>(hi - lo);
  return dx != 0 && dx <= dh;
}
}  // namespace

Status DdcmpLinkConfig::Validate() const {
  ConfigProblems p;
  p.Check(reply_timeout_ms > 0, "reply_timeout_ms", ValueToString(reply_timeout_ms) + " must be > 0");
  p.Check(max_failures > 0, "max_failures", ValueToString(max_failures) + " must be > 0");
  p.Check(strt_interval_ms > 0, "strt_interval_ms", ValueToString(strt_interval_ms) + " must be > 0");
  p.Check(ack_delay_ms >= 0, "ack_delay_ms", ValueToString(ack_delay_ms) + " must be >= 0");
  p.Check(max_data_bytes >= 1 && max_data_bytes <= static_cast<int>(kDdcmpMaxCount), "max_data_bytes",
          ValueToString(max_data_bytes) + " is outside [1, 16383]");
  return p.ToStatus("DDCMP link");
}

const char* ToString(DdcmpState s) {
  switch (s) {
    case DdcmpState::kHalted: return "halted";
    case DdcmpState::kIStrt: return "istrt";
    case DdcmpState::kAStrt: return "astrt";
    case DdcmpState::kRunning: return "running";
    case DdcmpState::kFailed: return "failed";
  }
  return "?";
}

DdcmpLink::DdcmpLink(const DdcmpLinkConfig& config) : config_(config) {
  HPT_DEMAND(config.Validate().has_value(), "invalid DdcmpLinkConfig");
}

void DdcmpLink::Halt() {
  state_ = DdcmpState::kHalted;
  r_ = n_ = a_ = 0;
  unacked_.clear();
  ack_pending_ = false;
  failures_ = 0;
}

void DdcmpLink::Start(TimeNs now_ns, std::vector<std::uint8_t>* out) {
  Halt();
  state_ = DdcmpState::kIStrt;
  last_strt_ns_ = now_ns;
  SendControl(MakeStrt(), out);
}

void DdcmpLink::SendControl(const ControlMessage& m, std::vector<std::uint8_t>* out) {
  const auto b = EncodeControl(m);
  out->insert(out->end(), b.begin(), b.end());
  if (m.type == ControlType::kAck || m.type == ControlType::kNak) ack_pending_ = false;
}

void DdcmpLink::Fail() {
  Halt();
  state_ = DdcmpState::kFailed;
}

void DdcmpLink::ProcessResp(std::uint8_t resp) {
  if (!InWindow(a_, resp, n_)) return;  // old or impossible acknowledgement
  while (!unacked_.empty() && static_cast<std::uint8_t>(resp - unacked_.front().num) < 128) unacked_.pop_front();
  a_ = resp;
  failures_ = 0;
}

void DdcmpLink::Retransmit(TimeNs now_ns, std::vector<std::uint8_t>* out) {
  if (config_.drop_unacked_on_nak) {
    counters_.dropped_unacked += unacked_.size();
    unacked_.clear();
    n_ = a_;  // the next message reuses the first unacknowledged number
    return;
  }
  for (const Pending& p : unacked_) {
    DataMessage m;
    m.resp = r_;
    m.num = p.num;
    m.data = p.payload;
    (void)EncodeDataTo(m, out);
    ++counters_.retransmissions;
  }
  ack_pending_ = false;
  last_tx_data_ns_ = now_ns;
}

void DdcmpLink::EnterRunning() {
  state_ = DdcmpState::kRunning;
  ++counters_.starts_completed;
}

void DdcmpLink::OnEvent(const DecodeEvent& event, TimeNs now_ns, std::vector<std::uint8_t>* out,
                        std::vector<std::vector<std::uint8_t>>* delivered) {
  NakReason reason{};
  if (event.NakReasonFor(&reason)) {
    // Only a running link answers damage with a NAK; during start-up the STRT repeat recovers.
    if (state_ == DdcmpState::kRunning) {
      SendControl(MakeNak(reason, r_), out);
      ++counters_.naks_sent;
    }
    return;
  }
  if (const auto* c = std::get_if<ControlMessage>(&event.message)) {
    switch (c->type) {
      case ControlType::kStrt:
        if (state_ == DdcmpState::kRunning) ++counters_.restarts;
        if (state_ == DdcmpState::kRunning || state_ == DdcmpState::kFailed || state_ == DdcmpState::kHalted) {
          Halt();
        }
        state_ = DdcmpState::kAStrt;
        SendControl(MakeStack(), out);
        return;
      case ControlType::kStack:
        if (state_ == DdcmpState::kIStrt || state_ == DdcmpState::kAStrt) EnterRunning();
        if (state_ == DdcmpState::kRunning) {
          SendControl(MakeAck(r_), out);
        }
        return;
      case ControlType::kAck:
        if (state_ == DdcmpState::kAStrt && c->resp == 0) EnterRunning();
        if (state_ == DdcmpState::kRunning) ProcessResp(c->resp);
        return;
      case ControlType::kNak:
        if (state_ != DdcmpState::kRunning) return;
        ++counters_.naks_received;
        ProcessResp(c->resp);
        if (++failures_ >= config_.max_failures) {
          Fail();
          return;
        }
        Retransmit(now_ns, out);
        return;
      case ControlType::kRep:
        if (state_ != DdcmpState::kRunning) return;
        ++counters_.reps_received;
        if (c->num == r_) {
          SendControl(MakeAck(r_), out);
        } else {
          SendControl(MakeNak(NakReason::kRepResponse, r_), out);
          ++counters_.naks_sent;
        }
        return;
    }
    return;
  }
  const auto& d = std::get<DataMessage>(event.message);
  if (state_ == DdcmpState::kAStrt) EnterRunning();  // data acknowledges our STACK
  if (state_ != DdcmpState::kRunning) return;
  ProcessResp(d.resp);
  if (d.num == static_cast<std::uint8_t>(r_ + 1)) {
    r_ = d.num;
    ++counters_.data_received;
    delivered->push_back(d.data);
    if (!ack_pending_) ack_pending_since_ns_ = now_ns;
    ack_pending_ = true;
  } else {
    ++counters_.out_of_sequence;
  }
}

Status DdcmpLink::SendData(std::span<const std::uint8_t> payload, TimeNs now_ns, std::vector<std::uint8_t>* out) {
  if (state_ != DdcmpState::kRunning) {
    return MakeError(ErrorCode::kUnavailable, std::string("DDCMP link is ") + ToString(state_) + ", not running");
  }
  if (payload.size() > static_cast<std::size_t>(config_.max_data_bytes)) {
    return MakeError(ErrorCode::kInvalidArgument, "DDCMP payload of " + std::to_string(payload.size()) +
                                                      " bytes exceeds max_data_bytes " + std::to_string(config_.max_data_bytes));
  }
  DataMessage m;
  m.resp = r_;
  m.num = static_cast<std::uint8_t>(n_ + 1);
  m.data.assign(payload.begin(), payload.end());
  HPT_TRY(EncodeDataTo(m, out));
  n_ = m.num;
  if (unacked_.empty()) last_tx_data_ns_ = now_ns;
  unacked_.push_back(Pending{m.num, std::move(m.data)});
  ack_pending_ = false;
  ++counters_.data_sent;
  return Ok();
}

void DdcmpLink::SendRep(TimeNs now_ns, std::vector<std::uint8_t>* out) {
  if (state_ != DdcmpState::kRunning || unacked_.empty()) return;
  SendControl(MakeRep(n_), out);
  ++counters_.reps_sent;
  last_tx_data_ns_ = now_ns;
}

void DdcmpLink::Poll(TimeNs now_ns, std::vector<std::uint8_t>* out) {
  if (state_ == DdcmpState::kIStrt && now_ns - last_strt_ns_ >= config_.strt_interval_ms * kNsPerMs) {
    last_strt_ns_ = now_ns;
    SendControl(MakeStrt(), out);
    return;
  }
  if (state_ != DdcmpState::kRunning) return;
  if (ack_pending_ && now_ns - ack_pending_since_ns_ >= config_.ack_delay_ms * kNsPerMs) {
    SendControl(MakeAck(r_), out);
  }
  if (!unacked_.empty() && now_ns - last_tx_data_ns_ >= config_.reply_timeout_ms * kNsPerMs) {
    ++counters_.timeouts;
    if (++failures_ >= config_.max_failures) {
      Fail();
      return;
    }
    SendRep(now_ns, out);
  }
}

TimeNs DdcmpLink::NextTimerNs() const {
  TimeNs t = kNever;
  if (state_ == DdcmpState::kIStrt) t = std::min(t, last_strt_ns_ + config_.strt_interval_ms * kNsPerMs);
  if (state_ == DdcmpState::kRunning) {
    if (ack_pending_) t = std::min(t, ack_pending_since_ns_ + config_.ack_delay_ms * kNsPerMs);
    if (!unacked_.empty()) t = std::min(t, last_tx_data_ns_ + config_.reply_timeout_ms * kNsPerMs);
  }
  return t;
}

}  // namespace hpt::puma_alter
