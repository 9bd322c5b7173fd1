#include "hpt/core/clock_offset.h"

#include <string>

namespace hpt {

Status ClockOffsetConfig::Validate() const {
  if (window < 1 || window > 1024) {
    return MakeError(ErrorCode::kInvalidConfig, "clock offset: window must be in [1, 1024], got " + std::to_string(window));
  }
  if (!(max_drift_ppm >= 0.0 && max_drift_ppm <= 1000.0)) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "clock offset: max_drift_ppm must be in [0, 1000], got " + std::to_string(max_drift_ppm));
  }
  if (max_delay_ns <= 0) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "clock offset: max_delay_ns must be > 0, got " + std::to_string(max_delay_ns));
  }
  return Ok();
}

ClockOffsetEstimator::ClockOffsetEstimator(const ClockOffsetConfig& config) : config_(config) {
  const Status valid = config_.Validate();
  HPT_DEMAND(valid.has_value(), valid.has_value() ? std::string() : valid.error().message);
}

Status ClockOffsetEstimator::Add(const ClockExchange& e) {
  const auto times = [&e] {
    return " (t1 " + std::to_string(e.t1_local_ns) + ", t2 " + std::to_string(e.t2_remote_ns) + ", t3 " +
           std::to_string(e.t3_remote_ns) + ", t4 " + std::to_string(e.t4_local_ns) + " ns)";
  };
  if (e.t4_local_ns < e.t1_local_ns) {
    return MakeError(ErrorCode::kInvalidArgument, "clock exchange: the reply arrived before the request left" + times());
  }
  if (e.t3_remote_ns < e.t2_remote_ns) {
    return MakeError(ErrorCode::kInvalidArgument, "clock exchange: the reply left before the request arrived" + times());
  }
  const TimeNs delay = (e.t4_local_ns - e.t1_local_ns) - (e.t3_remote_ns - e.t2_remote_ns);
  if (delay < 0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "clock exchange: the remote host held the request longer than the round trip" + times());
  }
  if (delay > config_.max_delay_ns) {
    return MakeError(ErrorCode::kInvalidArgument, "clock exchange: round trip of " + std::to_string(delay) +
                                                      " ns exceeds max_delay_ns " + std::to_string(config_.max_delay_ns) +
                                                      times());
  }
  ClockOffset o;
  // Halved separately so that the sum of two offsets of hours cannot overflow.
  o.offset_ns = (e.t2_remote_ns - e.t1_local_ns) / 2 + (e.t3_remote_ns - e.t4_local_ns) / 2;
  o.delay_ns = delay;
  o.uncertainty_ns = (delay + 1) / 2;
  o.measured_at_ns = e.t4_local_ns;
  window_.push_front(o);
  while (window_.size() > static_cast<std::size_t>(config_.window)) window_.pop_back();
  return Ok();
}

std::optional<ClockOffset> ClockOffsetEstimator::Estimate(TimeNs now_ns) const {
  std::optional<ClockOffset> best;
  TimeNs best_bound = 0;
  for (const ClockOffset& o : window_) {
    const TimeNs age = now_ns > o.measured_at_ns ? now_ns - o.measured_at_ns : 0;
    const auto drift = static_cast<TimeNs>(static_cast<double>(age) * config_.max_drift_ppm * 1e-6 + 0.5);
    const TimeNs bound = o.uncertainty_ns + drift;
    if (!best || bound < best_bound) {
      best = o;
      best->uncertainty_ns = bound;
      best_bound = bound;
    }
  }
  return best;
}

}  // namespace hpt
