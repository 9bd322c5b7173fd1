#pragma once
/// @file
/// A camera's own clock mapped onto the host's CLOCK_MONOTONIC (docs/architecture.md section 10,
/// "A camera's own clock").
///
/// A GigE Vision camera stamps each frame with its own clock (a free-running counter, or PTP
/// time), and the host sees the frame's first packet a latency later. From pairs (device stamp
/// t_d, host reception time t_h) the offset o = t_h - t_d is the true clock offset plus that
/// latency, which is never negative. Over a window of frames the true offset (plus the least
/// latency) is the lower envelope of the points (t_d, o): the estimate is the straight line
/// o(t_d) = a + k t_d that stays below every point of the window and is highest at the window's
/// mean t_d (it minimises the sum of the points' distances above it: the supporting line of the
/// points' lower convex hull at their mean abscissa). Its slope k is the drift of the device
/// clock against the host's (parts per million x 1e-6). A device stamp maps to t_d + o(t_d).
///
/// What the mapped stamp means: the device's event (for most cameras the start of exposure; the
/// simulator stamps when it fills the frame) on the host clock, late by the least latency seen in
/// the window (the camera's readout and transfer of the first packet of the fastest frame). That
/// constant is the rig's to calibrate (GigeVisionConfig::stamp_offset_us); it is not observable
/// from one-way stamps. Every mapped stamp is at most its own reception time.

#include <cstddef>
#include <cstdint>
#include <deque>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt::psvs_grabber {

/// Settings of a DeviceClockMapper.
struct DeviceClockConfig {
  /// Pairs kept: those of the last `window_s` seconds of device time, at most `max_points`.
  double window_s = 10.0;      ///< s, (0, 3600]
  int max_points = 512;        ///< [2, 65536]
  /// The drift is estimated once the window spans this much device time; before, the offset is
  /// the least one seen and the drift 0.
  double min_drift_span_s = 2.0;  ///< s, [0, window_s]
  /// A slope beyond this is not a clock's drift (quartz keeps within ~50 ppm): the drift is then
  /// taken as 0 and the offset as the least one seen.
  double max_drift_ppm = 1000.0;  ///< ppm, (0, 1e5]
  /// A pair more than this below the current line cannot be latency: the device clock stepped
  /// (reset, PTP step) and the mapper starts again. A device stamp that does not increase also
  /// starts it again.
  double max_step_ms = 50.0;  ///< ms, > 0

  template <typename A>
  void Serialize(A* a) {
    a->Visit("window_s", &window_s);
    a->Visit("max_points", &max_points);
    a->Visit("min_drift_span_s", &min_drift_span_s);
    a->Visit("max_drift_ppm", &max_drift_ppm);
    a->Visit("max_step_ms", &max_step_ms);
  }
  /// kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// The current estimate: host = device + offset_ns + drift * (device - reference_device_ns).
struct DeviceClockEstimate {
  TimeNs reference_device_ns = 0;  ///< device time the offset refers to, ns
  TimeNs offset_ns = 0;            ///< host minus device at the reference, ns
  double drift = 0.0;              ///< d(host - device) / d(device), dimensionless (ppm x 1e-6)
  std::size_t points = 0;          ///< pairs in the window
  bool drift_estimated = false;    ///< false: the least offset with drift 0 (short window)
};

/// Maps device stamps onto the host clock. Not thread-safe.
class DeviceClockMapper {
 public:
  /// `config` must be valid (DeviceClockConfig::Validate).
  explicit DeviceClockMapper(const DeviceClockConfig& config = {});

  /// Adds the pair (device stamp, host reception time, both ns) and returns the device stamp
  /// mapped onto the host clock, ns. The returned stamps strictly increase from one call to the
  /// next (a stamp that would not is moved to the previous one + 1 ns) until Reset.
  TimeNs Map(TimeNs device_ns, TimeNs host_received_ns);
  /// Forgets every pair (a reconnected camera may have restarted its clock).
  void Reset();

  /// The estimate after the last Map; points == 0 before the first.
  DeviceClockEstimate estimate() const { return estimate_; }
  /// How often the window started again because the device clock stepped or went back.
  std::uint64_t steps() const { return steps_; }

 private:
  struct Point {
    double x;  // device time - base_device_ns_, ns
    double y;  // (host - device) - base_offset_ns_, ns
  };
  void Fit();
  double LineAt(double x) const { return line_a_ + line_k_ * (x - line_x0_); }

  DeviceClockConfig config_;
  std::deque<Point> points_;
  TimeNs base_device_ns_ = 0;
  TimeNs base_offset_ns_ = 0;
  TimeNs last_device_ns_ = 0;
  TimeNs last_mapped_ns_ = 0;
  bool have_last_mapped_ = false;
  double line_a_ = 0.0, line_k_ = 0.0, line_x0_ = 0.0;
  DeviceClockEstimate estimate_;
  std::uint64_t steps_ = 0;
};

}  // namespace hpt::psvs_grabber
