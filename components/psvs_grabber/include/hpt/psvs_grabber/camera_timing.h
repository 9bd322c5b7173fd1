#pragma once
/// @file
/// The camera's timing, as configuration of the twin (docs/architecture.md section 3, "Camera
/// timing"): when an exposure starts (triggered at the arrival of a robot state's STATUS, or
/// free-running at the camera's own frame rate, unsynchronised with the controller), how long
/// it lasts (the TOB and the camera move during it: motion blur, rendered by averaging the
/// coverage of `blur_samples` sub-exposure instants), when the frame reaches the host (the
/// transfer time after the end of the exposure), and the error of the capture stamp.
///
/// Every image is stamped with its capture time: the middle of its exposure, on the host's
/// clock, plus a zero-mean Gaussian stamp error of `stamp_jitter_ms` (a camera's timestamp
/// mapped onto the host clock). Times in ms unless the name says otherwise.
///
/// Default rig: a GigE Vision camera at the paper's 640x480 mono8 (307 kB), 1 ms exposure, the
/// frame on the host 3 ms after the exposure ends (307 kB at ~1 Gbit/s plus the driver's
/// latency), a 0.05 ms stamp error, 30 frames/s when free-running, a trigger 0.1 ms after the
/// STATUS is received.

#include <cstdint>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt::psvs_grabber {

/// What starts an exposure.
enum class CameraTrigger {
  kStatus,   ///< each robot state's STATUS arrival triggers one exposure (after trigger_delay_ms)
  kFreeRun,  ///< the camera's own clock: one exposure every 1 / frame_rate_hz, any phase
};
std::span<const EnumName<CameraTrigger>> EnumNames(CameraTrigger);

/// The timing of the simulated camera.
struct CameraTimingConfig {
  CameraTrigger trigger = CameraTrigger::kStatus;  ///< status | free_run
  double trigger_delay_ms = 0.1;   ///< trigger to exposure start, ms, [0, 100]
  double frame_rate_hz = 30.0;     ///< free-running frame rate, Hz, (0, 1000]
  double free_run_phase_ms = 7.0;  ///< free-running: start of the first exposure after the first STATUS, ms, >= 0
  double exposure_ms = 1.0;        ///< exposure time, ms, [0, 20]
  double transfer_ms = 3.0;        ///< end of exposure to the frame on the host, ms, [0, 100]
  double stamp_jitter_ms = 0.05;   ///< sigma of the capture stamp's error, ms, [0, 10]
  int blur_samples = 4;            ///< sub-exposure instants averaged, [1, 32] (1 = no motion blur)
  std::uint64_t seed = 7;          ///< stamp-jitter RNG seed

  template <typename A>
  void Serialize(A* a) {
    a->Visit("trigger", &trigger);
    a->Visit("trigger_delay_ms", &trigger_delay_ms);
    a->Visit("frame_rate_hz", &frame_rate_hz);
    a->Visit("free_run_phase_ms", &free_run_phase_ms);
    a->Visit("exposure_ms", &exposure_ms);
    a->Visit("transfer_ms", &transfer_ms);
    a->Visit("stamp_jitter_ms", &stamp_jitter_ms);
    a->Visit("blur_samples", &blur_samples);
    a->Visit("seed", &seed);
  }
  /// Every invalid field at once, naming the field and the value.
  Status Validate() const;

  /// Mid-exposure time after the trigger, ns.
  TimeNs MidAfterTriggerNs() const { return SecondsToNs((trigger_delay_ms + 0.5 * exposure_ms) * 1e-3); }
  /// Mid-exposure to the frame on the host, ns.
  TimeNs ArrivalAfterMidNs() const { return SecondsToNs((0.5 * exposure_ms + transfer_ms) * 1e-3); }
  /// Free-running frame period, ns.
  TimeNs FramePeriodNs() const { return SecondsToNs(1.0 / frame_rate_hz); }
};

/// The sub-exposure instants relative to the middle of the exposure, ns: the midpoints of
/// `blur_samples` equal parts of the exposure (one instant, 0, without blur or exposure).
std::vector<TimeNs> SubExposureOffsetsNs(const CameraTimingConfig& config);

}  // namespace hpt::psvs_grabber
