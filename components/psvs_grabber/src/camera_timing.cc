#include "hpt/psvs_grabber/camera_timing.h"

#include <cmath>

namespace hpt::psvs_grabber {

std::span<const EnumName<CameraTrigger>> EnumNames(CameraTrigger) {
  static constexpr EnumName<CameraTrigger> kNames[] = {{CameraTrigger::kStatus, "status"},
                                                       {CameraTrigger::kFreeRun, "free_run"}};
  return kNames;
}

Status CameraTimingConfig::Validate() const {
  ConfigProblems p;
  const auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  p.Check(in(trigger_delay_ms, 0.0, 100.0), "trigger_delay_ms", ValueToString(trigger_delay_ms) + " is outside [0, 100]");
  p.Check(std::isfinite(frame_rate_hz) && frame_rate_hz > 0.0 && frame_rate_hz <= 1000.0, "frame_rate_hz",
          ValueToString(frame_rate_hz) + " is outside (0, 1000]");
  p.Check(std::isfinite(free_run_phase_ms) && free_run_phase_ms >= 0.0, "free_run_phase_ms",
          ValueToString(free_run_phase_ms) + " must be >= 0");
  p.Check(in(exposure_ms, 0.0, 20.0), "exposure_ms", ValueToString(exposure_ms) + " is outside [0, 20]");
  p.Check(in(transfer_ms, 0.0, 100.0), "transfer_ms", ValueToString(transfer_ms) + " is outside [0, 100]");
  p.Check(in(stamp_jitter_ms, 0.0, 10.0), "stamp_jitter_ms", ValueToString(stamp_jitter_ms) + " is outside [0, 10]");
  p.Check(blur_samples >= 1 && blur_samples <= 32, "blur_samples", ValueToString(blur_samples) + " is outside [1, 32]");
  return p.ToStatus("camera timing");
}

std::vector<TimeNs> SubExposureOffsetsNs(const CameraTimingConfig& config) {
  const int n = config.exposure_ms > 0.0 ? config.blur_samples : 1;
  std::vector<TimeNs> out;
  out.reserve(static_cast<std::size_t>(n));
  const double e_s = config.exposure_ms * 1e-3;
  for (int i = 0; i < n; ++i) out.push_back(SecondsToNs(e_s * ((i + 0.5) / n - 0.5)));
  return out;
}

}  // namespace hpt::psvs_grabber
