#include "hpt/puma_alter/adapter_link.h"

#include "hpt/core/realtime.h"

#include <sys/prctl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace hpt::puma_alter {

Status AdapterLinkConfig::Validate() const {
  ConfigProblems p;
  p.Check(!device.empty(), "device", "must name a serial device");
  p.Merge("adapter", adapter.Validate());
  p.Merge("ddcmp", ddcmp.Validate());
  p.Check(reconnect_interval_ms > 0, "reconnect_interval_ms", ValueToString(reconnect_interval_ms) + " must be > 0");
  p.Check(realtime_priority >= 0 && realtime_priority <= 99, "realtime_priority", ValueToString(realtime_priority) + " is outside 0..99");
  p.Check(cpu >= -1, "cpu", ValueToString(cpu) + " must be a CPU number or -1 (no pinning)");
  p.Check(leave_timeout_ms >= 0, "leave_timeout_ms", ValueToString(leave_timeout_ms) + " must be >= 0");
  return p.ToStatus("ALTER adapter link");
}

Expected<std::unique_ptr<AdapterLink>> AdapterLink::Open(const AdapterLinkConfig& config) {
  HPT_TRY(config.Validate());
  HPT_ASSIGN_OR_RETURN(AlterAdapter adapter, AlterAdapter::Create(config.adapter));
  HPT_ASSIGN_OR_RETURN(SerialPort port, SerialPort::Open(config.device, config.adapter.profile.baud_bps));
  return std::unique_ptr<AdapterLink>(new AdapterLink(config, std::move(adapter), std::move(port)));
}

AdapterLink::AdapterLink(const AdapterLinkConfig& config, AlterAdapter adapter, SerialPort port)
    : config_(config),
      adapter_(std::move(adapter)),
      port_(std::move(port)),
      link_(config.ddcmp),
      decoder_(static_cast<std::size_t>(config.ddcmp.max_data_bytes)) {}

std::optional<CommandProblem> AdapterLink::SetScrew(ScrewCommand cmd) {
  if (cmd.received_ns == 0) cmd.received_ns = MonotonicNowNs();
  std::optional<CommandProblem> problem;
  {
    std::lock_guard<std::mutex> lock(mu_);
    problem = adapter_.SetScrew(cmd);
  }
  if (!problem) command_cv_.notify_all();
  return problem;
}

std::optional<CommandProblem> AdapterLink::SetSetPoint(SetPointCommand cmd) {
  if (cmd.received_ns == 0) cmd.received_ns = MonotonicNowNs();
  std::optional<CommandProblem> problem;
  {
    std::lock_guard<std::mutex> lock(mu_);
    problem = adapter_.SetSetPoint(cmd);
  }
  if (!problem) command_cv_.notify_all();
  return problem;
}

void AdapterLink::WriterGone(const CommandSource& source) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    adapter_.WriterGone(source);
  }
  command_cv_.notify_all();
}

AdapterLinkStats AdapterLink::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  AdapterLinkStats s = stats_;
  s.commands = adapter_.command_counts();
  s.wait_budget_ns = adapter_.wait_budget_ns();
  s.late_commands = adapter_.late_commands();
  return s;
}

void AdapterLink::StartLink(TimeNs now) {
  std::vector<std::uint8_t> tx;
  decoder_.Reset();
  link_.Start(now, &tx);
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.link_starts;
    adapter_.Reset();
  }
  if (Status s = port_.WriteAll(tx, now + 100 * kNsPerMs); !s) {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.last_error = s.error().message;
  }
}

bool AdapterLink::Reconnect() {
  port_.Close();
  link_.Halt();
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.link_up = false;
  }
  const TimeNs period = static_cast<TimeNs>(config_.reconnect_interval_ms * 1e6);
  TimeNs next = MonotonicNowNs();
  while (!stop_.load()) {
    auto port = SerialPort::Open(config_.device, config_.adapter.profile.baud_bps);
    if (port) {
      port_ = std::move(*port);
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.reconnects;
      return true;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      stats_.last_error = port.error().message;
    }
    next += period;
    const TimeNs left = next - MonotonicNowNs();
    if (left > 0) {
      timespec ts{static_cast<time_t>(left / kNsPerSecond), static_cast<long>(left % kNsPerSecond)};
      ::nanosleep(&ts, nullptr);
    }
  }
  return false;
}

void AdapterLink::HandleBatch(const std::vector<std::vector<std::uint8_t>>& payloads, TimeNs rx_ns,
                              std::vector<std::uint8_t>* tx) {
  // Only the newest STATUS of a batch is answered: the older ones were delayed or retransmitted
  // and their cycle is already over.
  const std::vector<std::uint8_t>* newest = nullptr;
  std::uint64_t older = 0;
  for (const auto& p : payloads) {
    if (newest != nullptr) ++older;
    newest = &p;
  }
  if (newest == nullptr) return;
  auto status = DecodeStatus(*newest);
  std::unique_lock<std::mutex> lock(mu_);
  stats_.statuses_skipped += older;
  if (!status) {
    ++stats_.decode_errors;
    stats_.last_error = status.error().message;
    return;
  }
  const RobotStateSample state = adapter_.BeginCycle(*status, rx_ns, link_.running());
  ++stats_.statuses;
  stats_.in_alter = status->flags.in_alter;
  last_in_alter_ = status->flags.in_alter;
  // The state goes out first: it is the camera's trigger, and the screw of that image is what
  // the wait below is for. Publishing is not done under the lock (SetScrew takes it).
  lock.unlock();
  if (on_state_) on_state_(state);
  lock.lock();
  TimeNs waited = 0;
  const TimeNs wait_ns = adapter_.wait_budget_ns();
  if (wait_ns > 0 && adapter_.AwaitsFreshCommand()) {
    const TimeNs start = MonotonicNowNs();
    const TimeNs left = adapter_.CommandWaitUntilNs() - start;
    if (left > 0) {
      command_cv_.wait_for(lock, std::chrono::nanoseconds(left),
                           [&] { return stop_.load() || !adapter_.AwaitsFreshCommand(); });
    }
    waited = MonotonicNowNs() - start;
    if (adapter_.AwaitsFreshCommand()) ++stats_.waits_expired;
  }
  const TimeNs decided = MonotonicNowNs();
  const AdapterCycle cyc = adapter_.FinishCycle(decided);
  if (cyc.command_used) ++stats_.commands_used;
  if (cyc.stale_command) ++stats_.stale_commands;
  if (cyc.same_cycle) ++stats_.same_cycle;
  pending_correction_ = CorrectionSample{0, waited, state.cycle, cyc};
  // Two CORRECTIONs not covered by this STATUS's RESP: one was lost, ask now rather than after
  // the 3 s reply timer, so that the sequence recovers within a few cycles. (One uncovered
  // CORRECTION is only late; asking would add traffic to a full line.)
  if (link_.unacked() >= 2) link_.SendRep(decided, tx);
  payload_.clear();
  EncodeCorrection(cyc.correction, &payload_);
  (void)link_.SendData(payload_, decided, tx);
}

void AdapterLink::Run() {
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
  (void)EnterRealtime("alter_adapter", config_.realtime_priority, config_.lock_memory, config_.cpu);
  StartLink(MonotonicNowNs());
  std::uint8_t buf[512];
  std::vector<DecodeEvent> events;
  std::vector<std::vector<std::uint8_t>> delivered;
  std::vector<std::uint8_t> tx;
  TimeNs leave_deadline = 0;
  bool leaving = false;
  const TimeNs cycle_ns = config_.adapter.profile.CycleNs();
  while (true) {
    if (stop_.load() && !leaving) {
      leaving = true;
      leave_deadline = MonotonicNowNs() + static_cast<TimeNs>(config_.leave_timeout_ms * 1e6);
      std::lock_guard<std::mutex> lock(mu_);
      adapter_.RequestLeave();
    }
    if (leaving && (!last_in_alter_ || !link_.running() || MonotonicNowNs() >= leave_deadline)) break;
    TimeNs now = MonotonicNowNs();
    const TimeNs wake = std::min(now + 5 * kNsPerMs, link_.NextTimerNs());
    auto n = port_.Read(buf, wake);
    now = MonotonicNowNs();
    if (!n) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        stats_.last_error = n.error().message;
      }
      if (leaving) break;
      if (!Reconnect()) break;
      StartLink(MonotonicNowNs());
      continue;
    }
    tx.clear();
    delivered.clear();
    if (*n > 0) {
      events.clear();
      decoder_.Feed(std::span<const std::uint8_t>(buf, *n), &events);
      for (const DecodeEvent& e : events) link_.OnEvent(e, now, &tx, &delivered);
      HandleBatch(delivered, now, &tx);
    }
    link_.Poll(now, &tx);
    if (link_.state() == DdcmpState::kFailed) {
      StartLink(now);
      continue;
    }
    if (!tx.empty()) {
      if (Status s = port_.WriteAll(tx, now + cycle_ns); !s) {
        std::lock_guard<std::mutex> lock(mu_);
        stats_.last_error = s.error().message;
      }
    }
    if (pending_correction_) {
      CorrectionSample& c = *pending_correction_;
      c.sent_ns = MonotonicNowNs();
      if (on_timing_) on_timing_(AdapterCycleTiming{now, c.sent_ns - now - c.wait_ns, c.wait_ns});
      if (on_correction_) on_correction_(c);
      pending_correction_.reset();
    }
    std::lock_guard<std::mutex> lock(mu_);
    stats_.link_up = link_.running();
    stats_.naks_sent = link_.counters().naks_sent;
    stats_.reps_sent = link_.counters().reps_sent;
    stats_.retransmissions = link_.counters().retransmissions;
  }
  port_.Close();
}

}  // namespace hpt::puma_alter
