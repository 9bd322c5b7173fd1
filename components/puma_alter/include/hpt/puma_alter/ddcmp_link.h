#pragma once
/// @file
/// The DDCMP link state machine for one end of a point-to-point line: start-up (STRT, STACK,
/// ACK), sequence and acknowledgement numbers, ACK/NAK with reasons, retransmission on NAK, REP on
/// the reply timeout, fatal after too many timeouts or NAKs. Pure: it never touches a device and
/// takes the time as an argument; what it wants sent is appended to a byte vector.
///
/// Numbers (mod 256): R = last good message received in order, N = last message sent,
/// A = last message the peer acknowledged. A data message is accepted only when NUM = R + 1;
/// every RESP acknowledges all messages up to it. ACKs ride on outgoing data messages (RESP); an
/// explicit ACK goes out when nothing was sent within `ack_delay_ms`.

#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/time.h"
#include "hpt/puma_alter/ddcmp.h"

namespace hpt::puma_alter {

/// Link parameters (defaults: the V+ defaults of the reference, start-up faster for ALTER).
struct DdcmpLinkConfig {
  int reply_timeout_ms = 3000;  ///< REP after this long without an ACK for sent data, ms, > 0
  int max_failures = 8;         ///< timeouts or consecutive NAKs before the link fails, > 0
  int strt_interval_ms = 200;   ///< STRT repeat interval during start-up, ms, > 0
  int ack_delay_ms = 20;        ///< explicit ACK when no data went out this long after a receipt, ms, >= 0
  int max_data_bytes = 512;     ///< longest payload accepted and sent, bytes, 1..16383
  /// What a NAK (or a NAK answering a REP) does to the messages it did not acknowledge:
  /// false (DDCMP): retransmit them all; true (latest value, for ALTER): forget them and reuse
  /// their numbers for the next messages, whose content is newer anyway. The receiver sees a
  /// correct DDCMP sequence either way; only stale STATUS/CORRECTION payloads are not resent.
  bool drop_unacked_on_nak = false;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("reply_timeout_ms", &reply_timeout_ms);
    a->Visit("max_failures", &max_failures);
    a->Visit("strt_interval_ms", &strt_interval_ms);
    a->Visit("ack_delay_ms", &ack_delay_ms);
    a->Visit("max_data_bytes", &max_data_bytes);
    a->Visit("drop_unacked_on_nak", &drop_unacked_on_nak);
  }
  Status Validate() const;
};

/// The link settings ALTER uses on both ends: the V+ timers, latest-value resending.
inline DdcmpLinkConfig AlterDdcmpDefaults() {
  DdcmpLinkConfig c;
  c.drop_unacked_on_nak = true;
  return c;
}

/// Link states (DDCMP's HALTED, ISTRT, ASTRT, RUNNING, plus FAILED after max_failures).
enum class DdcmpState { kHalted, kIStrt, kAStrt, kRunning, kFailed };
const char* ToString(DdcmpState s);

/// Counters for tests and status pages.
struct DdcmpCounters {
  std::uint64_t data_sent = 0;
  std::uint64_t data_received = 0;       ///< accepted in sequence
  std::uint64_t out_of_sequence = 0;     ///< data discarded for a wrong NUM
  std::uint64_t naks_sent = 0;
  std::uint64_t naks_received = 0;
  std::uint64_t reps_sent = 0;
  std::uint64_t reps_received = 0;
  std::uint64_t retransmissions = 0;
  std::uint64_t dropped_unacked = 0;     ///< messages forgotten on NAK (drop_unacked_on_nak)
  std::uint64_t timeouts = 0;
  std::uint64_t restarts = 0;            ///< STRT received while running (peer restarted)
  /// Start-ups completed (entries into RUNNING): a new link session each; the emulated
  /// controller's program enters ALTER on each (emulator.h).
  std::uint64_t starts_completed = 0;
};

/// One end of a DDCMP link.
class DdcmpLink {
 public:
  /// `config` must be valid (HPT_DEMAND).
  explicit DdcmpLink(const DdcmpLinkConfig& config = {});

  /// Starts (or restarts) the link: resets numbers, sends STRT, enters ISTRT.
  void Start(TimeNs now_ns, std::vector<std::uint8_t>* out);
  /// Forgets everything and goes to HALTED (line lost).
  void Halt();

  /// Feeds one decoder event. Accepted payloads are appended to `delivered`.
  void OnEvent(const DecodeEvent& event, TimeNs now_ns, std::vector<std::uint8_t>* out,
               std::vector<std::vector<std::uint8_t>>* delivered);

  /// Sends a data message (NUM = N + 1, RESP = R). Errors: kUnavailable unless RUNNING,
  /// kInvalidArgument for a payload above max_data_bytes.
  Status SendData(std::span<const std::uint8_t> payload, TimeNs now_ns, std::vector<std::uint8_t>* out);

  /// Sends a REP for the last message sent now (used by the ALTER layer when a STATUS shows the
  /// previous message unacknowledged, instead of waiting for the reply timer).
  void SendRep(TimeNs now_ns, std::vector<std::uint8_t>* out);

  /// Runs the timers: STRT repeat, delayed ACK, REP on reply timeout, failure count.
  void Poll(TimeNs now_ns, std::vector<std::uint8_t>* out);

  /// The earliest time Poll() has something to do (or a large value).
  TimeNs NextTimerNs() const;

  DdcmpState state() const { return state_; }
  bool running() const { return state_ == DdcmpState::kRunning; }
  std::uint8_t last_received() const { return r_; }
  std::uint8_t last_sent() const { return n_; }
  std::uint8_t last_acked() const { return a_; }
  /// Messages sent and not yet acknowledged.
  std::size_t unacked() const { return unacked_.size(); }
  const DdcmpCounters& counters() const { return counters_; }

 private:
  struct Pending {
    std::uint8_t num;
    std::vector<std::uint8_t> payload;
  };
  void EnterRunning();  // state RUNNING, one start-up completed
  void SendControl(const ControlMessage& m, std::vector<std::uint8_t>* out);
  void ProcessResp(std::uint8_t resp);
  void Retransmit(TimeNs now_ns, std::vector<std::uint8_t>* out);
  void Fail();

  DdcmpLinkConfig config_;
  DdcmpState state_ = DdcmpState::kHalted;
  std::uint8_t r_ = 0, n_ = 0, a_ = 0;
  std::deque<Pending> unacked_;
  TimeNs last_strt_ns_ = 0;
  TimeNs last_tx_data_ns_ = 0;   // last data (re)transmission or REP, for the reply timer
  bool ack_pending_ = false;
  TimeNs ack_pending_since_ns_ = 0;
  int failures_ = 0;
  DdcmpCounters counters_;
};

}  // namespace hpt::puma_alter
