#include "hpt/puma_alter/alter_adapter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hpt::puma_alter {

namespace {

constexpr double kRotationTolerance = 1e-6;  // |R^T R - I| per entry, for a set point's rotation

// The first non-finite component of v, as a problem naming `names[i]`.
std::optional<CommandProblem> FirstNonFinite(const Eigen::Vector3d& v, const char* const (&names)[3]) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(v[i])) return CommandProblem{CommandRefusal::kNonFinite, names[i], v[i]};
  }
  return std::nullopt;
}

std::string FormatMs(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", ms);
  return buf;
}

}  // namespace

std::string ToString(const CommandSource& source) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(33);
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (i == 12) out.push_back('.');  // GUID prefix . entity id
    out.push_back(kHex[source[i] >> 4]);
    out.push_back(kHex[source[i] & 0xF]);
  }
  return out;
}

const char* ToString(CommandRefusal reason) {
  switch (reason) {
    case CommandRefusal::kOtherWriter: return "other writer";
    case CommandRefusal::kNonFinite: return "non-finite";
    case CommandRefusal::kNotARotation: return "not a rotation";
    case CommandRefusal::kFutureStamp: return "stamped in the future";
    case CommandRefusal::kStaleStamp: return "stale stamp";
  }
  return "?";
}

std::string CommandProblem::ToString() const {
  switch (reason) {
    case CommandRefusal::kOtherWriter:
      return "writer " + hpt::puma_alter::ToString(writer) + " is not the latched writer " +
             hpt::puma_alter::ToString(latched) + " (other writer)";
    case CommandRefusal::kNonFinite: return std::string(field) + " = " + ValueToString(value) + " (non-finite)";
    case CommandRefusal::kNotARotation:
      return std::string(field) + " is not a rotation: " + (value < 0 ? "determinant " : "largest |R^T R - I| entry ") +
             ValueToString(value) + " (not a rotation)";
    case CommandRefusal::kFutureStamp:
      return std::string(field) + " is " + FormatMs(value) + " ms after its reception, more than max_future_stamp_ms " +
             ValueToString(bound) + " (stamped in the future)";
    case CommandRefusal::kStaleStamp:
      return std::string(field) + " is " + FormatMs(-value) + " ms before its reception, more than max_stamp_age_ms " +
             ValueToString(bound) + " (stale stamp)";
  }
  return "?";
}

std::optional<CommandProblem> CheckScrewValues(const ScrewCommand& cmd) {
  static constexpr const char* kV[3] = {"v_mm_s[0]", "v_mm_s[1]", "v_mm_s[2]"};
  static constexpr const char* kW[3] = {"w_deg_s[0]", "w_deg_s[1]", "w_deg_s[2]"};
  if (auto p = FirstNonFinite(cmd.v_mm_s, kV)) return p;
  return FirstNonFinite(cmd.w_deg_s, kW);
}

std::optional<CommandProblem> CheckSetPointValues(const SetPointCommand& cmd) {
  static constexpr const char* kT[3] = {"X_W_target.translation[0]", "X_W_target.translation[1]",
                                        "X_W_target.translation[2]"};
  if (auto p = FirstNonFinite(cmd.X_W_target.translation(), kT)) return p;
  const Eigen::Matrix3d R = cmd.X_W_target.linear();
  for (Eigen::Index k = 0; k < 9; ++k) {
    if (!std::isfinite(R(k))) return CommandProblem{CommandRefusal::kNonFinite, "X_W_target.rotation", R(k)};
  }
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > kRotationTolerance) return CommandProblem{CommandRefusal::kNotARotation, "X_W_target.rotation", err};
  const double det = R.determinant();
  if (det < 0) return CommandProblem{CommandRefusal::kNotARotation, "X_W_target.rotation", det};
  return std::nullopt;
}

Status AdapterConfig::Validate() const {
  ConfigProblems p;
  p.Merge("profile", profile.Validate());
  p.Check(max_command_age_ms > 0, "max_command_age_ms", ValueToString(max_command_age_ms) + " must be > 0");
  p.Check(max_stamp_age_ms > 0, "max_stamp_age_ms", ValueToString(max_stamp_age_ms) + " must be > 0");
  p.Check(max_future_stamp_ms >= 0, "max_future_stamp_ms", ValueToString(max_future_stamp_ms) + " must be >= 0");
  p.Check(command_wait_ms >= 0, "command_wait_ms", ValueToString(command_wait_ms) + " must be >= 0");
  p.Check(command_wait_margin_ms >= 0, "command_wait_margin_ms", ValueToString(command_wait_margin_ms) + " must be >= 0");
  p.Check(step_margin > 0 && step_margin <= 1, "step_margin", ValueToString(step_margin) + " is outside (0, 1]");
  p.Check(sampling_lead_ms >= 0 && sampling_lead_ms <= 14, "sampling_lead_ms", ValueToString(sampling_lead_ms) + " is outside 0..14");
  p.Check(status_line_ms >= 0 && status_line_ms <= 100, "status_line_ms", ValueToString(status_line_ms) + " is outside 0..100");
  for (std::size_t i = 0; i < tool_f_t.size(); ++i) {
    // A non-finite tool would turn every X_W_T set point into a non-finite flange target.
    p.Check(std::isfinite(tool_f_t[i]), "tool_f_t[" + std::to_string(i) + "]", ValueToString(tool_f_t[i]) + " is not finite");
  }
  return p.ToStatus("ALTER adapter");
}

TimeNs AdapterConfig::CommandWaitLimitNs() const {
  const TimeNs left = profile.DeadlineNs() - LineTimeNs(kCorrectionFrameBytes, profile.baud_bps) - kNsPerMs;
  return std::max(left, TimeNs{0});
}

TimeNs AdapterConfig::StatusLineNs() const {
  if (status_line_ms > 0) return static_cast<TimeNs>(status_line_ms * 1e6);
  return LineTimeNs(kStatusFrameBytes, profile.baud_bps);
}

TimeNs AdapterConfig::SamplingBeforeEndNs() const {
  return StatusLineNs() + static_cast<TimeNs>(sampling_lead_ms * 1e6);
}

TimeNs AdapterConfig::CommandWaitNs() const {
  return std::clamp(static_cast<TimeNs>(command_wait_ms * 1e6), TimeNs{0}, CommandWaitLimitNs());
}

Expected<AlterAdapter> AlterAdapter::Create(const AdapterConfig& config) {
  HPT_TRY(config.Validate());
  return AlterAdapter(config);
}

AlterAdapter::AlterAdapter(const AdapterConfig& config) : config_(config), wait_budget_ns_(config.CommandWaitNs()) {
  const auto& t = config.tool_f_t;
  X_F_T_ = ToPose(StateVector{t[0], t[1], t[2], t[3], t[4], t[5]});
}

std::optional<CommandProblem> AlterAdapter::CheckSource(const CommandSource& source,
                                                        const std::optional<CommandSource>& latch) const {
  if (!LatchEnabled() || !latch || *latch == source) return std::nullopt;
  CommandProblem p{CommandRefusal::kOtherWriter, "writer", 0};
  p.latched = *latch;
  return p;
}

std::optional<CommandProblem> AlterAdapter::CheckStamp(TimeNs stamp_ns, TimeNs received_ns, const char* field) const {
  if (stamp_ns == 0) return std::nullopt;  // not tied to an image or a robot state
  const double ahead_ms = static_cast<double>(stamp_ns - received_ns) * 1e-6;
  if (ahead_ms > config_.max_future_stamp_ms) {
    CommandProblem p{CommandRefusal::kFutureStamp, field, ahead_ms};
    p.bound = config_.max_future_stamp_ms;
    return p;
  }
  if (-ahead_ms > config_.max_stamp_age_ms) {
    CommandProblem p{CommandRefusal::kStaleStamp, field, ahead_ms};
    p.bound = config_.max_stamp_age_ms;
    return p;
  }
  return std::nullopt;
}

std::optional<CommandProblem> AlterAdapter::Refuse(CommandProblem problem, const CommandSource& source) {
  problem.writer = source;
  switch (problem.reason) {
    case CommandRefusal::kOtherWriter: ++counts_.other_writer; break;
    case CommandRefusal::kNonFinite: ++counts_.non_finite; break;
    case CommandRefusal::kNotARotation: ++counts_.not_a_rotation; break;
    case CommandRefusal::kFutureStamp: ++counts_.future_stamp; break;
    case CommandRefusal::kStaleStamp: ++counts_.stale_stamp; break;
  }
  return problem;
}

std::optional<CommandProblem> AlterAdapter::SetScrew(const ScrewCommand& cmd) {
  std::optional<CommandProblem> p = CheckSource(cmd.source, screw_writer_);
  if (!p) p = CheckScrewValues(cmd);
  if (!p) p = CheckStamp(cmd.capture_ns, cmd.received_ns, "capture_ns");
  if (p) return Refuse(*p, cmd.source);
  ++counts_.accepted;
  NoteArrival(cmd.capture_ns, cmd.received_ns);
  if (LatchEnabled() && !screw_writer_) screw_writer_ = cmd.source;
  screw_ = cmd;
  set_point_.reset();
  return std::nullopt;
}

std::optional<CommandProblem> AlterAdapter::SetSetPoint(const SetPointCommand& cmd) {
  std::optional<CommandProblem> p = CheckSource(cmd.source, set_point_writer_);
  if (!p) p = CheckSetPointValues(cmd);
  if (!p) p = CheckStamp(cmd.status_ns, cmd.received_ns, "status_ns");
  if (p) return Refuse(*p, cmd.source);
  ++counts_.accepted;
  NoteArrival(cmd.status_ns, cmd.received_ns);
  if (LatchEnabled() && !set_point_writer_) set_point_writer_ = cmd.source;
  set_point_ = cmd;
  screw_.reset();
  return std::nullopt;
}

void AlterAdapter::NoteArrival(TimeNs stamp_ns, TimeNs received_ns) {
  // Only the first command for the open cycle counts (a repeat or a second writer adds nothing).
  // A command is for the open cycle when stamped at or after its robot state's stamp (an image
  // taken after the arm was sampled, or a set point computed for this state).
  if (!have_cycle_ || stamp_ns == 0 || stamp_ns < state_.stamp_ns || noted_seq_ == state_.seq + 1) return;
  noted_seq_ = state_.seq + 1;
  if (cycle_decided_) ++late_commands_;
  delays_[delay_next_] = received_ns - status_end_estimate_ns_;
  delay_next_ = (delay_next_ + 1) % kDelayWindow;
  delay_count_ = std::min(delay_count_ + 1, kDelayWindow);
}

void AlterAdapter::WriterGone(const CommandSource& source) {
  if (screw_writer_ == source) screw_writer_.reset();
  if (set_point_writer_ == source) set_point_writer_.reset();
  if (screw_ && screw_->source == source) screw_.reset();
  if (set_point_ && set_point_->source == source) set_point_.reset();
}

void AlterAdapter::Reset() {
  screw_.reset();
  set_point_.reset();
  nominal_.reset();
  last_target_.reset();
  // A new link session: the controller's program enters ALTER again (controller_enters_on_link_up),
  // so the first STATUS in ALTER shows the nominal location.
  if (config_.controller_enters_on_link_up) seen_out_of_alter_ = true;
  have_cycle_ = false;
  last_missed_ = 0;
  phase_count_ = 0;
  phase_next_ = 0;
  delay_count_ = 0;
  delay_next_ = 0;
  noted_seq_ = 0;
  cycle_decided_ = false;
  wait_budget_ns_ = config_.CommandWaitNs();
}

AdapterCycle AlterAdapter::OnStatus(const AlterStatus& s, TimeNs received_ns, bool link_up) {
  BeginCycle(s, received_ns, link_up);
  return FinishCycle(received_ns);
}

RobotStateSample AlterAdapter::BeginCycle(const AlterStatus& s, TimeNs received_ns, bool link_up) {
  if (!have_cycle_) {
    cycle32_ = s.cycle;
    have_cycle_ = true;
  } else {
    cycle32_ += static_cast<std::uint16_t>(s.cycle - last_cycle16_);
  }
  last_cycle16_ = s.cycle;
  // The nominal location: the pose of the first STATUS in ALTER after one out of it (no motion
  // is sent before the adapter sees ALTER). Unknown when the adapter starts in the middle of ALTER.
  if (!s.flags.in_alter) {
    nominal_.reset();
    last_target_.reset();
    seen_out_of_alter_ = true;
    // ALTER left (or not entered yet): the next commander may be another writer.
    screw_writer_.reset();
    set_point_writer_.reset();
  } else if (!nominal_ && seen_out_of_alter_) {
    nominal_ = ToPose(s.w_f);
    seen_out_of_alter_ = false;
  }
  // The cycle's phase: the earliest reception of the window, relative to the cycle count.
  const TimeNs cycle_offset_ns = static_cast<TimeNs>(cycle32_) * config_.profile.CycleNs();
  phases_[phase_next_] = received_ns - cycle_offset_ns;
  phase_next_ = (phase_next_ + 1) % kPhaseWindow;
  phase_count_ = std::min(phase_count_ + 1, kPhaseWindow);
  status_end_estimate_ns_ = *std::min_element(phases_.begin(), phases_.begin() + static_cast<std::ptrdiff_t>(phase_count_)) +
                            cycle_offset_ns;
  // Misses: the controller reports the consecutive count; add each rise to the total.
  if (s.flags.missed > last_missed_) total_missed_ += static_cast<std::uint32_t>(s.flags.missed - last_missed_);
  last_missed_ = s.flags.missed;

  // The wait of this cycle: the configured one, or what the recent arrivals ask for.
  wait_budget_ns_ = config_.CommandWaitNs();
  if (config_.adaptive_wait && delay_count_ >= 2) {
    std::array<TimeNs, kDelayWindow> d = delays_;
    const auto end = d.begin() + static_cast<std::ptrdiff_t>(delay_count_);
    std::nth_element(d.begin(), end - 2, end);  // the second latest
    const TimeNs asked = *(end - 2) + static_cast<TimeNs>(config_.command_wait_margin_ms * 1e6);
    wait_budget_ns_ = std::clamp(asked, wait_budget_ns_, config_.CommandWaitLimitNs());
  }
  cycle_decided_ = false;

  status_ = s;
  received_ns_ = received_ns;
  RobotStateSample& st = state_;
  // The sampling instant: the phase estimate of the end of STATUS less its line time and the
  // controller's lead (file comment, "Robot state stamps").
  st.stamp_ns = config_.stamp_at_sampling ? status_end_estimate_ns_ - config_.SamplingBeforeEndNs() : received_ns;
  st.seq = seq_++;
  st.cycle = cycle32_;
  st.flags = (s.flags.in_alter ? kStateInAlter : 0u) | (s.flags.arm_power ? kStateArmPower : 0u) |
             (s.flags.error ? kStateError : 0u) | (s.flags.limit_hit ? kStateLimitHit : 0u) | (link_up ? kStateLinkUp : 0u);
  st.missed_cycles = s.flags.missed;
  st.total_missed = total_missed_;
  st.joints_deg = s.joints_deg;
  st.w_f = s.w_f;
  // Out of ALTER the count starts again (the sample above still reports the last total).
  if (!s.flags.in_alter && !leave_requested_) total_missed_ = 0;
  return st;
}

bool AlterAdapter::AwaitsFreshCommand() const {
  if (!status_.flags.in_alter || leave_requested_) return false;
  if (screw_) return screw_->capture_ns > 0 && screw_->capture_ns < state_.stamp_ns;
  return set_point_ && set_point_->status_ns > 0 && set_point_->status_ns < state_.stamp_ns;
}

AdapterCycle AlterAdapter::FinishCycle(TimeNs now_ns) {
  cycle_decided_ = true;
  AdapterCycle out;
  out.state = state_;
  const AlterStatus& s = status_;
  const TimeNs status_ns = state_.stamp_ns;
  const TimeNs rx_ns = received_ns_;
  AlterCorrection& c = out.correction;
  c.cycle = s.cycle;
  if (leave_requested_) {
    c.leave = s.flags.in_alter;
    return out;
  }
  if (!s.flags.in_alter) {
    c.enter = config_.auto_enter;
    return out;
  }
  const TimeNs max_age = static_cast<TimeNs>(config_.max_command_age_ms * 1e6);
  const auto usable = [&](TimeNs received_ns) { return received_ns <= now_ns && rx_ns - received_ns <= max_age; };
  const double dt = config_.profile.cycle_ms * 1e-3;
  const double max_mm = config_.profile.MaxStepMm() * config_.step_margin;
  const double max_deg = config_.profile.MaxStepDeg() * config_.step_margin;
  if (screw_) {
    if (usable(screw_->received_ns)) {
      c.tool_frame = !screw_->world_frame;
      c.d_mm = screw_->v_mm_s * dt;
      c.r_deg = screw_->w_deg_s * dt;
      out.command_used = true;
      out.command_capture_ns = screw_->capture_ns;
      out.command_received_ns = screw_->received_ns;
      out.same_cycle = screw_->capture_ns >= status_ns;
    } else {
      out.stale_command = true;
    }
  } else if (set_point_) {
    if (usable(set_point_->received_ns)) {
      const Pose X_W_F_target = set_point_->is_tool ? set_point_->X_W_target * X_F_T_.inverse() : set_point_->X_W_target;
      if (nominal_) {
        // Cumulative: the step from where the arm is headed (the last target, else the STATUS
        // pose) is limited, and the CORRECTION carries the whole offset from the nominal location.
        const Pose from = last_target_ ? *last_target_ : ToPose(s.w_f);
        AlterCorrection step = CorrectionBetween(from, X_W_F_target, /*tool_frame=*/false);
        ClampCorrection(&step, max_mm, max_deg);
        const Pose reached = ComposeCorrection(from, step);
        const AlterCorrection offset = CorrectionBetween(*nominal_, reached, /*tool_frame=*/false);
        c.cumulative = true;
        c.d_mm = offset.d_mm;
        c.r_deg = offset.r_deg;
        last_target_ = reached;
      } else {
        const AlterCorrection to = CorrectionBetween(ToPose(s.w_f), X_W_F_target, /*tool_frame=*/false);
        c.d_mm = to.d_mm;
        c.r_deg = to.r_deg;
      }
      out.command_used = true;
      out.set_point = true;
      out.command_received_ns = set_point_->received_ns;
      out.same_cycle = set_point_->status_ns >= status_ns;
    } else {
      out.stale_command = true;
    }
  }
  if (!c.cumulative) {
    ClampCorrection(&c, max_mm, max_deg);
    // Any other motion than a cumulative set point moves the arm away from the last target.
    if (!c.IsZero()) last_target_.reset();
  }
  c = QuantizeCorrection(c);
  return out;
}

}  // namespace hpt::puma_alter
