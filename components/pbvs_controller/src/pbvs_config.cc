#include "hpt/pbvs_controller/pbvs_config.h"

#include <cmath>

namespace hpt::pbvs_controller {

std::span<const EnumName<RotationError>> EnumNames(RotationError) {
  static constexpr EnumName<RotationError> kNames[] = {{RotationError::kSo3Log, "so3_log"},
                                                       {RotationError::kEulerDifference, "euler_difference"}};
  return kNames;
}

Status PbvsConfig::Validate() const {
  ConfigProblems p;
  p.Check(std::isfinite(zcamera_offset_mm) && zcamera_offset_mm > 0.0, "zcamera_offset_mm",
          ValueToString(zcamera_offset_mm) + " must be > 0");
  p.Check(offset_mm.allFinite(), "offset_mm", "must be finite");
  for (int i = 0; i < 3; ++i) {
    p.Check(std::isfinite(offset_deg[i]) && std::abs(offset_deg[i]) <= 180.0, "offset_deg",
            ValueToString(offset_deg[i]) + " (entry " + ValueToString(i) + ") is outside [-180, 180]");
  }
  p.Check(gain_per_s.allFinite(), "gain_per_s", "must be finite");
  for (int i = 0; i < 6; ++i) {
    p.Check(gain_per_s(i, i) > 0.0, "gain_per_s",
            ValueToString(gain_per_s(i, i)) + " on diagonal entry " + ValueToString(i) + " must be > 0");
  }
  p.Check(linear_limit_mm_s > 0.0, "linear_limit_mm_s", ValueToString(linear_limit_mm_s) + " must be > 0");
  p.Check(angular_limit_deg_s > 0.0, "angular_limit_deg_s", ValueToString(angular_limit_deg_s) + " must be > 0");
  p.Check(return_gain_per_s > 0.0, "return_gain_per_s", ValueToString(return_gain_per_s) + " must be > 0");
  p.Check(return_tolerance_mm > 0.0, "return_tolerance_mm", ValueToString(return_tolerance_mm) + " must be > 0");
  p.Check(return_tolerance_deg > 0.0, "return_tolerance_deg", ValueToString(return_tolerance_deg) + " must be > 0");
  p.Check(max_measurement_age_ms > 0.0, "max_measurement_age_ms",
          ValueToString(max_measurement_age_ms) + " must be > 0");
  p.Check(reacquire_cycles >= 1, "reacquire_cycles", ValueToString(reacquire_cycles) + " must be >= 1");
  p.Check(std::isfinite(cycle_ms) && cycle_ms > 0.0, "cycle_ms", ValueToString(cycle_ms) + " must be > 0");
  p.Check(max_step_gap_cycles >= 1, "max_step_gap_cycles", ValueToString(max_step_gap_cycles) + " must be >= 1");
  p.Check(std::isfinite(resume_accel_mm_s2) && resume_accel_mm_s2 > 0.0, "resume_accel_mm_s2",
          ValueToString(resume_accel_mm_s2) + " must be > 0");
  p.Check(std::isfinite(resume_accel_deg_s2) && resume_accel_deg_s2 > 0.0, "resume_accel_deg_s2",
          ValueToString(resume_accel_deg_s2) + " must be > 0");
  p.Check(std::isfinite(dither_mm) && dither_mm >= 0.0 && dither_mm <= 2.0, "dither_mm",
          ValueToString(dither_mm) + " must be in [0, 2]");
  p.Check(std::isfinite(dither_period_ms) && dither_period_ms > 0.0, "dither_period_ms",
          ValueToString(dither_period_ms) + " must be > 0");
  return p.ToStatus("pbvs controller config");
}

}  // namespace hpt::pbvs_controller
