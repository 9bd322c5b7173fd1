#pragma once
/// @file
/// The numbers of this project's ALTER profile (`reference/puma-alter.md` section 2), shared by
/// the controller emulator and the adapter, and the line-time arithmetic that shows which baud
/// rates can carry one exchange per cycle.
///
/// Timing model: cycle k starts at t_k = t_0 + k * cycle_ms, when the controller starts sending
/// STATUS k. The CORRECTION answering it counts when its last byte has arrived by
///   deadline_k = min(t_k + cycle_ms, end of STATUS k + correction_deadline_ms)
/// (it is applied at the next cycle boundary, so it cannot arrive after it). On an 8N1 line one
/// byte takes 10 bit times. With the profile's frame sizes (STATUS 10 + 52 = 62 bytes,
/// CORRECTION 10 + 28 = 38 bytes) one exchange is 100 bytes = 1000 bit times:
///   38 400 bps: 26.04 ms (STATUS 16.15 ms + CORRECTION 9.90 ms) < 28 ms: fits, 1.96 ms to spare;
///   19 200 bps: 52.08 ms (STATUS alone 32.29 ms > 28 ms): cannot fit, every cycle is missed.

#include "hpt/core/config.h"
#include "hpt/core/time.h"

namespace hpt::puma_alter {

/// DDCMP overhead of a data message: 8 header bytes (with CRC) + 2 data CRC bytes.
constexpr int kDdcmpDataOverheadBytes = 10;
/// STATUS frame on the wire, bytes.
constexpr int kStatusFrameBytes = kDdcmpDataOverheadBytes + 52;
/// CORRECTION frame on the wire, bytes.
constexpr int kCorrectionFrameBytes = kDdcmpDataOverheadBytes + 28;

/// Line time of `bytes` 8N1 characters at `baud_bps`, ns.
constexpr TimeNs LineTimeNs(int bytes, int baud_bps) { return static_cast<TimeNs>(bytes) * 10LL * kNsPerSecond / baud_bps; }

/// Time of one STATUS + CORRECTION exchange at `baud_bps`, ns (no processing).
constexpr TimeNs ExchangeTimeNs(int baud_bps) { return LineTimeNs(kStatusFrameBytes + kCorrectionFrameBytes, baud_bps); }

/// The profile. Every number has the reference's default.
struct AlterProfileConfig {
  double cycle_ms = 28.0;                 ///< ALTER cycle, ms, > 0
  double correction_deadline_ms = 20.0;   ///< after the end of STATUS, ms, > 0
  double max_translation_mm_s = 100.0;    ///< per-cycle translation limit, mm/s, > 0
  double max_rotation_deg_s = 60.0;       ///< per-cycle rotation limit, deg/s, > 0
  int max_consecutive_misses = 5;         ///< leave ALTER and hold after this many, >= 1
  int baud_bps = 38400;                   ///< line rate, 19200 or 38400

  /// Translation allowed per cycle, mm (2.8 at the defaults).
  double MaxStepMm() const { return max_translation_mm_s * cycle_ms * 1e-3; }
  /// Rotation allowed per cycle, deg (1.68 at the defaults).
  double MaxStepDeg() const { return max_rotation_deg_s * cycle_ms * 1e-3; }
  TimeNs CycleNs() const { return static_cast<TimeNs>(cycle_ms * 1e6 + 0.5); }
  TimeNs DeadlineNs() const { return static_cast<TimeNs>(correction_deadline_ms * 1e6 + 0.5); }

  template <typename A>
  void Serialize(A* a) {
    a->Visit("cycle_ms", &cycle_ms);
    a->Visit("correction_deadline_ms", &correction_deadline_ms);
    a->Visit("max_translation_mm_s", &max_translation_mm_s);
    a->Visit("max_rotation_deg_s", &max_rotation_deg_s);
    a->Visit("max_consecutive_misses", &max_consecutive_misses);
    a->Visit("baud_bps", &baud_bps);
  }
  Status Validate() const;
};

}  // namespace hpt::puma_alter
