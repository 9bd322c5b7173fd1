#include "hpt/puma_alter/alter_controller.h"

#include <algorithm>
#include <cmath>

namespace hpt::puma_alter {
namespace {
// Wire resolution: a correction quantised by the sender may exceed the limit by this much
// without counting as clamped.
constexpr double kStepToleranceMm = 0.006;
constexpr double kStepToleranceDeg = 0.0006;
}  // namespace

Status ControllerConfig::Validate() const {
  ConfigProblems p;
  p.Merge("profile", profile.Validate());
  const Status arm_ok = arm.Validate();
  p.Merge("arm", arm_ok);
  if (arm_ok) {
    auto m = models::Puma761::Create(arm);
    const models::PumaJoints q = models::Puma761::FromDegrees(initial_joints_deg);
    Status lim = m->CheckLimits(q);
    p.Check(static_cast<bool>(lim), "initial_joints_deg", lim ? std::string() : lim.error().message);
    const auto s = m->Singularities(q);
    p.Check(!s.any(), "initial_joints_deg", "singular: " + s.ToString());
  }
  return p.ToStatus("ALTER controller");
}

Expected<AlterController> AlterController::Create(const ControllerConfig& config) {
  HPT_TRY(config.Validate());
  HPT_ASSIGN_OR_RETURN(models::Puma761 arm, models::Puma761::Create(config.arm));
  return AlterController(config, arm);
}

AlterController::AlterController(const ControllerConfig& config, models::Puma761 arm)
    : config_(config), arm_(std::move(arm)) {
  q_ = models::Puma761::FromDegrees(config.initial_joints_deg);
  X_W_F_ = arm_.ForwardKinematics(q_);
  X_nominal_ = X_W_F_;
  in_alter_ = config.start_in_alter;
}

AlterStatus AlterController::MakeStatus(std::uint16_t cycle) const {
  AlterStatus s;
  s.cycle = cycle;
  s.flags.in_alter = in_alter_;
  s.flags.arm_power = config_.arm_power;
  s.flags.error = error_;
  s.flags.limit_hit = limit_hit_;
  s.flags.missed = static_cast<std::uint8_t>(std::min(consecutive_missed_, 255));
  s.joints_deg = models::Puma761::ToDegrees(q_);
  s.w_f = ToStateVector(X_W_F_);
  return s;
}

void AlterController::Hold() {
  if (in_alter_) error_ = true;
  in_alter_ = false;
}

bool AlterController::Enter() {
  if (!config_.arm_power) return false;
  in_alter_ = true;
  error_ = false;
  consecutive_missed_ = 0;
  total_missed_ = 0;
  X_nominal_ = X_W_F_;
  return true;
}

bool AlterController::Leave() {
  const bool was = in_alter_;
  in_alter_ = false;
  return was;
}

CycleReport AlterController::EndCycle(const std::optional<AlterCorrection>& correction) {
  CycleReport r;
  limit_hit_ = false;
  r.had_correction = correction.has_value();
  if (!in_alter_) {
    if (correction && correction->enter && config_.accept_enter && Enter()) {
      r.entered = true;
    } else {
      return r;
    }
  }
  if (!correction) {
    r.missed = true;
    ++consecutive_missed_;
    ++total_missed_;
    if (consecutive_missed_ >= config_.profile.max_consecutive_misses) {
      in_alter_ = false;
      error_ = true;
      r.left = r.held = true;
    }
    return r;
  }
  consecutive_missed_ = 0;
  const AlterCorrection& c = *correction;
  // The wanted location, then the step from the current one limited per cycle.
  const Pose target = ComposeCorrection(c.cumulative ? X_nominal_ : X_W_F_, c);
  AlterCorrection step = CorrectionBetween(X_W_F_, target, /*tool_frame=*/false);
  const double max_mm = config_.profile.MaxStepMm(), max_deg = config_.profile.MaxStepDeg();
  if (step.d_mm.norm() > max_mm + kStepToleranceMm || step.r_deg.norm() > max_deg + kStepToleranceDeg) {
    ClampCorrection(&step, max_mm, max_deg);
    r.clamped = true;
    limit_hit_ = true;
  }
  if (!step.IsZero()) {
    const Pose next = ComposeCorrection(X_W_F_, step);
    auto q = arm_.InverseKinematics(next, arm_.ConfigurationOf(q_), &q_);
    std::string why;
    if (!q) {
      why = q.error().message;
    } else if (Status lim = arm_.CheckLimits(*q); !lim) {
      why = lim.error().message;
    } else if (const auto sing = arm_.Singularities(*q); sing.any()) {
      why = "singularity ahead: " + sing.ToString();
    } else {
      const double dt = config_.profile.cycle_ms * 1e-3;
      for (int i = 0; i < 6 && why.empty(); ++i) {
        const double rate = RadToDeg(std::abs((*q)[i] - q_[i])) / dt;
        const double lim_rate = config_.arm.joint_speed_deg_s[static_cast<std::size_t>(i)];
        if (rate > lim_rate) {
          why = "joint speed: J" + std::to_string(i + 1) + " would move at " + std::to_string(rate) + " deg/s > " +
                std::to_string(lim_rate);
        }
      }
    }
    if (why.empty()) {
      q_ = *q;
      X_W_F_ = arm_.ForwardKinematics(q_);
      r.moved = true;
      ++applied_;
    } else {
      r.refused = true;
      r.refusal = why;
      last_refusal_ = why;
      limit_hit_ = true;
      ++refusals_;
    }
  }
  if (c.leave && config_.accept_enter) {
    in_alter_ = false;
    r.left = true;
  }
  return r;
}

}  // namespace hpt::puma_alter
