#pragma once
/// @file
/// Time. Every sample carries a capture or cycle time in nanoseconds of one monotonic clock per
/// host (CLOCK_MONOTONIC), plus the host's wall-clock offset so that two hosts can be compared.
/// Logic under test takes a `Clock&`, never the system clock directly.

#include <cstdint>
#include <limits>

namespace hpt {

/// Nanoseconds on a monotonic clock.
using TimeNs = std::int64_t;

/// "No such instant": a deadline that is never due.
constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();
constexpr TimeNs kNsPerMs = 1'000'000;
constexpr TimeNs kNsPerSecond = 1'000'000'000;

/// Converts nanoseconds to seconds.
constexpr double NsToSeconds(TimeNs ns) { return static_cast<double>(ns) * 1e-9; }
/// Converts seconds to nanoseconds (rounded to nearest).
constexpr TimeNs SecondsToNs(double s) { return static_cast<TimeNs>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }

/// A source of monotonic time.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Current time, ns.
  virtual TimeNs NowNs() const = 0;
};

/// CLOCK_MONOTONIC.
class SteadyClock final : public Clock {
 public:
  TimeNs NowNs() const override;
  /// The process-wide instance.
  static const SteadyClock& Instance();
};

/// A clock that moves only when told (lockstep simulation, tests).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(TimeNs start_ns = 0) : now_ns_(start_ns) {}
  TimeNs NowNs() const override { return now_ns_; }
  void Set(TimeNs t_ns) { now_ns_ = t_ns; }
  void Advance(TimeNs dt_ns) { now_ns_ += dt_ns; }

 private:
  TimeNs now_ns_;
};

/// CLOCK_MONOTONIC now, ns.
TimeNs MonotonicNowNs();

/// CLOCK_REALTIME minus CLOCK_MONOTONIC, ns: add it to a monotonic stamp to get Unix time.
TimeNs WallClockOffsetNs();

}  // namespace hpt
