#pragma once
/// @file
/// The fault model of one direction of the link fault injector (hpt_link_fault): what happens to
/// an Ethernet frame between the moment the forwarder reads it on one interface and the moment it
/// writes it on the other. A plain class, no sockets and no clock: the caller passes each frame's
/// arrival time, and the model answers with the frame's fate and release time, so that tests drive
/// it with made-up times.
///
/// Per direction, a frame meets the faults in this order (netem's order, with its one queue made
/// explicit):
///  1. outage: arriving inside a scripted outage window, it is dropped (`dropped_outage`);
///  2. loss: with probability `loss_probability` it is dropped (`dropped_loss`);
///  3. bandwidth: with a cap, it waits behind the frames before it and takes
///     `frame_bytes * 8 / rate_bps` seconds to serialise; if `queue_frames` frames are already
///     queued (the one being serialised included) it is dropped (`dropped_queue`);
///  4. delay and jitter: it leaves `delay_ms` + a jitter sample after its serialisation ends
///     (never before that end); unless `jitter_reorders`, never before the frame ahead of it;
///  5. reordering: with probability `reorder_probability` it is held `reorder_hold_ms` longer, so
///     that the frames behind it overtake it (`reordered` counts the frames held, overtaken or not);
///  6. duplication: with probability `duplicate_probability` a second copy leaves right after it
///     (`duplicated`); the copy takes no bandwidth and meets no other fault.
/// Times are ns since the forwarder's start (its sockets bound); outage windows are measured on
/// that clock at the frame's arrival. Each fault draws from its own generator, seeded from the
/// run's seed and the direction, so one seed gives the same verdicts on every run, and changing
/// one fault's setting leaves the others' draws as they were.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::link_fault {

/// How the jitter sample is drawn.
enum class JitterDistribution {
  kUniform,  ///< uniform on [-jitter_ms, +jitter_ms]
  kNormal,   ///< normal with mean 0 and standard deviation jitter_ms
};

/// A scripted outage: frames arriving in [start_ms, start_ms + duration_ms) are dropped.
struct Outage {
  double start_ms = 0.0;     ///< from the forwarder's start, ms, >= 0
  double duration_ms = 0.0;  ///< ms, > 0; +infinity: the direction is down for good from start_ms
};

/// Parses an outage as written on the command line: "START_MS:DURATION_MS" ("2000:500"), or
/// "START_MS:" / "START_MS:inf" for down for good from START_MS. Errors (kInvalidArgument) quote
/// the text and say what was expected.
Expected<Outage> ParseOutage(const std::string& text);

/// The faults of one direction. The defaults forward every frame at once, unchanged.
struct DirectionConfig {
  double delay_ms = 0.0;                ///< fixed one-way delay, ms, >= 0
  double jitter_ms = 0.0;               ///< uniform half-width or normal std dev, ms, >= 0
  JitterDistribution jitter_distribution = JitterDistribution::kUniform;  ///< see JitterDistribution
  bool jitter_reorders = false;         ///< false: jitter keeps the frames' order; true: it may reorder
  double loss_probability = 0.0;        ///< probability a frame is dropped, [0, 1]
  double duplicate_probability = 0.0;   ///< probability a frame is sent twice, [0, 1]
  double reorder_probability = 0.0;     ///< probability a frame is held back, [0, 1]
  double reorder_hold_ms = 10.0;        ///< extra hold of a reordered frame, ms, > 0
  double rate_bps = 0.0;                ///< bandwidth cap on Ethernet frame bits (header + payload,
                                        ///< no preamble, FCS or gap), bit/s, >= 0; 0 = no cap
  int queue_frames = 100;               ///< bandwidth queue length, frames (serialising one
                                        ///< included), >= 1; arrivals beyond it are dropped
  std::vector<Outage> outages;          ///< scripted outages, in any order, may overlap

  /// Every problem at once, each "<prefix><field>: <value> <what is wrong>"; empty when valid.
  std::vector<std::string> Problems(const std::string& prefix = "") const;
};

/// What becomes of one frame.
enum class Fate {
  kForward,     ///< written to the other side at `release_ns` (twice if `duplicate`)
  kDropOutage,  ///< arrived inside an outage window
  kDropLoss,    ///< lost at random
  kDropQueue,   ///< the bandwidth queue was full
};

/// The model's answer for one frame.
struct Verdict {
  Fate fate = Fate::kForward;
  int64_t release_ns = 0;   ///< when it leaves, ns since start (kForward only), >= its arrival
  bool duplicate = false;   ///< a second copy leaves right after it
  bool reordered = false;   ///< it was held reorder_hold_ms longer
};

/// The faults of one direction, with their state (the bandwidth queue, the last release time, the
/// generators). Not thread-safe; one instance per direction.
class DirectionModel {
 public:
  /// Builds the model. Precondition: `config.Problems()` is empty (aborts otherwise).
  /// `seed` and `direction_index` (0 for a->b, 1 for b->a) seed the generators.
  DirectionModel(const DirectionConfig& config, uint64_t seed, int direction_index);

  /// Decides the fate of a frame of `frame_bytes` bytes (the Ethernet frame, header included)
  /// arriving at `arrival_ns` (ns since start). Arrival times must not decrease between calls.
  Verdict Admit(int64_t arrival_ns, std::size_t frame_bytes);

  /// Whether `t_ns` (ns since start) lies inside one of the outage windows.
  bool InOutage(int64_t t_ns) const;

 private:
  // A small seeded generator (SplitMix64): portable, so a seed means the same on every build.
  struct Rng {
    uint64_t state;
    uint64_t Next();
    double Uniform01();  // [0, 1)
  };
  double JitterSampleMs();

  DirectionConfig config_;
  Rng loss_rng_;
  Rng jitter_rng_;
  Rng reorder_rng_;
  Rng duplicate_rng_;
  int64_t link_free_ns_ = 0;                 // when the serialiser finishes the last queued frame
  std::vector<int64_t> serialised_end_ns_;   // end times of the queued frames, ascending (a ring)
  std::size_t queue_head_ = 0;               // first still-queued entry of serialised_end_ns_
  int64_t last_release_ns_ = std::numeric_limits<int64_t>::min();  // for keeping order
  int64_t last_arrival_ns_ = std::numeric_limits<int64_t>::min();
};

/// Counters of one direction, as the forwarder reports them.
struct DirectionCounters {
  uint64_t frames_in = 0;        ///< frames read on the input side
  uint64_t bytes_in = 0;         ///< their bytes (Ethernet header + payload)
  uint64_t forwarded = 0;        ///< frames written on the output side, duplicates included
  uint64_t bytes_forwarded = 0;  ///< their bytes
  uint64_t dropped_outage = 0;   ///< fate kDropOutage
  uint64_t dropped_loss = 0;     ///< fate kDropLoss
  uint64_t dropped_queue = 0;    ///< fate kDropQueue
  uint64_t dropped_backlog = 0;  ///< dropped because the forwarder's delay line was full
  uint64_t duplicated = 0;       ///< second copies scheduled
  uint64_t reordered = 0;        ///< frames held back for reordering
  uint64_t send_errors = 0;      ///< writes the kernel refused (each copy counted)
  uint64_t kernel_drops = 0;     ///< frames the kernel dropped before the forwarder read them
                                 ///< (the input socket's PACKET_STATISTICS)
};

/// The counters of both directions as "<prefix>name": value pairs of a flat JSON object (without
/// the braces), e.g. `"a_to_b.frames_in": 12, "a_to_b.forwarded": 12, ...`.
std::string CountersJsonFields(const DirectionCounters& counters, const std::string& prefix);

}  // namespace hpt::link_fault
