#pragma once
/// @file
/// The offset between two hosts' monotonic clocks, measured by request-reply exchanges
/// (docs/architecture.md section 10, "Time across hosts").
///
/// Two PCs have two CLOCK_MONOTONIC clocks that share no origin (each starts near its boot). A
/// host that compares its own times with another host's stamps (a camera image against robot
/// states) first puts them on one clock. One exchange gives four times, as in NTP (RFC 5905,
/// section 8):
///   t1  the request leaves the local host    (local clock)
///   t2  the request reaches the remote host   (remote clock)
///   t3  the reply leaves the remote host      (remote clock)
///   t4  the reply reaches the local host      (local clock)
/// offset = remote - local = ((t2 - t1) + (t3 - t4)) / 2, round-trip delay
/// d = (t4 - t1) - (t3 - t2). Whatever the split of d between the two directions, the true
/// offset lies within offset +- d / 2: that half delay is the exchange's uncertainty. The
/// estimator keeps the exchanges of a window and answers with the one whose uncertainty, grown
/// by the clocks' drift since it was measured, is least.

#include <cstddef>
#include <deque>
#include <optional>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt {

/// One request-reply exchange: t1 and t4 on the local clock, t2 and t3 on the remote one, ns.
struct ClockExchange {
  TimeNs t1_local_ns = 0;   ///< request sent
  TimeNs t2_remote_ns = 0;  ///< request received
  TimeNs t3_remote_ns = 0;  ///< reply sent
  TimeNs t4_local_ns = 0;   ///< reply received
};

/// An estimate of remote - local.
struct ClockOffset {
  TimeNs offset_ns = 0;       ///< remote clock minus local clock, ns
  TimeNs uncertainty_ns = 0;  ///< the true offset lies within offset_ns +- this, ns
  TimeNs delay_ns = 0;        ///< round-trip delay of the exchange it comes from, ns
  TimeNs measured_at_ns = 0;  ///< t4 of that exchange, local clock, ns

  /// A remote stamp on the local clock, ns.
  TimeNs RemoteToLocal(TimeNs remote_ns) const { return remote_ns - offset_ns; }
  /// A local stamp on the remote clock, ns.
  TimeNs LocalToRemote(TimeNs local_ns) const { return local_ns + offset_ns; }
};

/// Settings of a ClockOffsetEstimator.
struct ClockOffsetConfig {
  /// Exchanges kept, the newest first, [1, 1024].
  int window = 32;
  /// Bound on the rate at which the two clocks drift apart, parts per million, [0, 1000]: the
  /// uncertainty of an estimate grows by this much of the time since it was measured. Quartz
  /// oscillators keep within about 50 ppm of each other; NTP assumes 15.
  double max_drift_ppm = 100.0;
  /// An exchange whose round trip took longer than this is refused, ns (> 0): a late reply
  /// says nothing useful and may be a reply to an older request.
  TimeNs max_delay_ns = 100 * kNsPerMs;

  /// kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// Estimates remote - local from the exchanges of a window. Not thread-safe.
class ClockOffsetEstimator {
 public:
  /// `config` must be valid (ClockOffsetConfig::Validate).
  explicit ClockOffsetEstimator(const ClockOffsetConfig& config = {});

  /// Adds one exchange. kInvalidArgument when its times are out of order (t4 < t1, t3 < t2),
  /// when the remote host took longer than the round trip (d < 0), or when d exceeds
  /// max_delay_ns; nothing is added then.
  Status Add(const ClockExchange& e);

  /// The estimate at local time `now_ns`: of the exchanges in the window, the one whose bound
  /// d / 2 + max_drift_ppm x (now_ns - t4) is least, with that bound as its uncertainty. Empty
  /// before the first exchange.
  std::optional<ClockOffset> Estimate(TimeNs now_ns) const;

  /// Exchanges in the window.
  std::size_t size() const { return window_.size(); }

 private:
  ClockOffsetConfig config_;
  std::deque<ClockOffset> window_;  // newest first
};

}  // namespace hpt
