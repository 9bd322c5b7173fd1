#pragma once
/// @file
/// The link fault injector's forwarder: a userspace wire between two network interfaces (in the
/// project's tests, two veth ends in a "wire" namespace between two host namespaces). Every
/// Ethernet frame read on interface a is written on interface b after the faults of the a->b
/// DirectionModel, and every frame read on b is written on a after those of b->a.
///
/// Sockets: one AF_PACKET SOCK_RAW socket per interface, bound to its ifindex for ETH_P_ALL, in
/// promiscuous membership, with
///  - PACKET_IGNORE_OUTGOING: only frames arriving from the peer are forwarded, never one that the
///    wire namespace's stack or another program sends out of these interfaces. (Nothing the
///    forwarder writes comes back in any case: the kernel never hands a socket its own writes,
///    and the socket bound to a does not see what is written on b.)
///  - PACKET_VNET_HDR: a frame keeps its checksum-offload and segmentation state across the wire.
///    A veth hands the sender's frames over with the UDP/TCP checksum still to be filled in; a
///    plain copy would deliver them with a wrong checksum, and the receiver would drop them all.
/// Root (or CAP_NET_RAW) is needed.
///
/// Scheduling: frames that pass the faults wait in one delay line, a binary heap ordered by
/// release time then arrival order, bounded by `max_pending_frames` (beyond it a frame is dropped
/// and counted as `dropped_backlog`). The loop sleeps in ppoll until a socket is readable, the
/// stop descriptor is readable, or the next release, the next stats write or the end is due:
/// no busy waiting. A frame is written at its release time or, when the process was descheduled,
/// as soon after as it runs again.

#include <cstdint>
#include <memory>
#include <string>

#include "hpt/core/expected.h"
#include "hpt/link_fault/fault_model.h"

namespace hpt::link_fault {

/// Everything the forwarder needs. The defaults forward every frame unchanged until stopped.
struct ForwarderConfig {
  std::string interface_a;          ///< the "a" side's interface name, in this network namespace
  std::string interface_b;          ///< the "b" side's interface name
  DirectionConfig a_to_b;           ///< faults of frames read on a and written on b
  DirectionConfig b_to_a;           ///< faults of frames read on b and written on a
  uint64_t seed = 1;                ///< seeds every fault's generator (see DirectionModel)
  double duration_s = 0.0;          ///< stop after this long, s, >= 0; 0 = until the stop fd
  std::string stats_file;           ///< if not empty: the stats JSON, written atomically (a
                                    ///< temporary file renamed) once the sockets are bound, every
                                    ///< stats_period_s, and at the end
  double stats_period_s = 0.0;      ///< period of the stats file's rewrites, s, >= 0; 0 = start and
                                    ///< end only
  int max_pending_frames = 100000;  ///< bound of the delay line, frames, >= 1

  /// Every problem at once ("interface_a: empty", "a_to_b.loss_probability: 2 is not ..."); empty
  /// when valid.
  std::vector<std::string> Problems() const;
};

/// What a run counted.
struct ForwarderStats {
  DirectionCounters a_to_b;
  DirectionCounters b_to_a;
  int64_t start_monotonic_ns = 0;  ///< CLOCK_MONOTONIC when the sockets were bound (time 0 of the
                                   ///< outage windows); the same clock in every namespace
  int64_t elapsed_ns = 0;          ///< since start
  uint64_t seed = 0;
  bool final = false;              ///< false in the stats file's start and periodic writes

  /// One line of flat JSON: {"final": 1, "seed": 7, "start_monotonic_ns": ..., "elapsed_ms": ...,
  /// "a_to_b.frames_in": ..., ..., "b_to_a.kernel_drops": ...} (the fields of CountersJsonFields).
  std::string ToJson() const;
};

/// The forwarder. Create opens and binds the sockets; Run forwards until stopped.
class Forwarder {
 public:
  /// Validates `config` (kInvalidConfig listing every problem), finds both interfaces (kNotFound
  /// naming the interface), opens and binds the sockets (kPermissionDenied without CAP_NET_RAW,
  /// kIoError otherwise, naming the interface and the call), and writes the first stats file.
  static Expected<std::unique_ptr<Forwarder>> Create(const ForwarderConfig& config);
  ~Forwarder();
  Forwarder(const Forwarder&) = delete;
  Forwarder& operator=(const Forwarder&) = delete;

  /// Forwards until `stop_fd` (e.g. a signalfd; -1 for none) becomes readable or duration_s has
  /// passed; then writes the final stats file. Returns the counters, or kIoError when a socket
  /// failed (naming it) or the stats file could not be written.
  Expected<ForwarderStats> Run(int stop_fd);

  /// The counters so far.
  ForwarderStats stats() const;

 private:
  struct Impl;
  explicit Forwarder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Writes `contents` to `path` atomically (a temporary file beside it, renamed over it).
/// kIoError naming the path and the failed call.
Status WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace hpt::link_fault
