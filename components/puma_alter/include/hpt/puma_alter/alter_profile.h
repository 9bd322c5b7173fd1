#pragma once
/// @file
/// The numbers of this project's ALTER profile (`docs/alter-link.md` section 2), shared by
/// the controller emulator and the adapter, and the line-time arithmetic that shows which baud
/// rates can carry one exchange per cycle.
///
/// Timing model (the reference: "every 28 ms the controller sends a STATUS data message; the host
/// answers with one CORRECTION before the controller's cycle deadline, default 20 ms after
/// STATUS"): cycle k starts at t_k = t_0 + k * cycle_ms, when the controller starts sending
/// STATUS k. The CORRECTION answering it counts when its last byte has arrived by
///   deadline_k = (end of STATUS k on the line) + correction_deadline_ms,
/// and is applied at deadline_k (the emulator's apply_at, emulator.h); otherwise cycle k is a
/// miss. On an 8N1 line one byte takes 10 bit times; STATUS is 10 + 52 = 62 bytes, CORRECTION
/// 10 + 28 = 38 bytes:
///   38 400 bps: STATUS 16.15 ms, CORRECTION 9.90 ms, the full exchange 26.04 ms < 28 ms: one
///               STATUS per cycle fits, and the CORRECTION leaves 10.1 ms of its 20 ms deadline
///               for the host;
///   19 200 bps: STATUS alone 32.29 ms > 28 ms (the line cannot carry one STATUS per cycle, so
///               STATUS messages are skipped) and the CORRECTION 19.79 ms leaves 0.21 ms of the
///               deadline; the full exchange is 52.08 ms: it does not fit.
#include "hpt/core/config.h"
#include "hpt/core/time.h"

namespace hpt::puma_alter {

/// The default SCHED_FIFO priority of the link loops (hpt/core/realtime.h): above every normal
/// process and the vision chain's processes, below the kernel's own real-time threads (threaded
/// interrupts run at 50, migration and watchdog at 99).
constexpr int kDefaultRealtimePriority = 20;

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
