#pragma once
/// @file
/// Clock exchanges over DDS between two hosts (docs/architecture.md section 10, "Time across
/// hosts"): a ClockSyncServer answers requests with its host's CLOCK_MONOTONIC; a
/// ClockSyncClient asks every `period_ms` and keeps the offset of the server's clock from its
/// own (hpt::ClockOffsetEstimator), with an uncertainty that holds whatever the split of the
/// round trip between the two directions.
///
/// Topics: topics::kClockRequest (msg::ClockRequest) and topics::kClockReply (msg::ClockReply),
/// best effort. Threads: the server answers on a Fast DDS reception thread; the client sends from
/// a thread of its own and takes replies on a reception thread; Estimate() and
/// WaitForEstimate() may be called from any thread.
///
/// The rule for stamps across hosts (docs/architecture.md section 10): every stamp on the wire is
/// on the clock of the host that took it, and only the vision client maps. The robot side (the
/// ALTER adapter, server id kAdapterClockServerId) hosts a ClockSyncServer and never maps; the
/// client puts each robot-state stamp on its own clock where it enters a comparison with its own
/// times (ClockMapping::RemoteToLocal) and each stamp of its own that the adapter checks (a
/// screw's image stamp) on the server's clock when it is published (ClockMapping::LocalToRemote).
/// A stamp that only echoes a robot state (a set point's) goes back unchanged.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "hpt/core/clock_offset.h"
#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"  // and its endpoints

namespace hpt::msg {
struct ClockRequest;
struct ClockReply;
}  // namespace hpt::msg

namespace hpt::framework {

/// The server id of the clock server the ALTER adapter (hpt_alter_adapter) hosts, and the one
/// the vision client asks for by default.
constexpr std::uint32_t kAdapterClockServerId = 1;

/// The offset of another host's clock from this one (remote - local, ns), shared between threads:
/// lock-free reads, so that a stage may map every sample. Offset 0 (the identity) until Set().
class ClockMapping {
 public:
  ClockMapping() = default;
  /// A fixed offset, remote - local, ns.
  explicit ClockMapping(TimeNs offset_ns) : offset_ns_(offset_ns) {}
  /// Replaces the offset (remote - local, ns).
  void Set(TimeNs offset_ns) { offset_ns_.store(offset_ns, std::memory_order_relaxed); }
  /// The offset now, remote - local, ns.
  TimeNs offset_ns() const { return offset_ns_.load(std::memory_order_relaxed); }
  /// A remote stamp on this host's clock, ns.
  TimeNs RemoteToLocal(TimeNs remote_ns) const { return remote_ns - offset_ns(); }
  /// A stamp of this host on the remote clock, ns.
  TimeNs LocalToRemote(TimeNs local_ns) const { return local_ns + offset_ns(); }

 private:
  std::atomic<TimeNs> offset_ns_{0};
};

/// Answers clock requests with this host's CLOCK_MONOTONIC.
class ClockSyncServer {
 public:
  /// `server_id` (> 0) names this server in its replies (msg::ClockReply header.source_id);
  /// `topic_suffix` is appended to both topics (tests). Errors: the endpoints could not be made.
  static Expected<std::unique_ptr<ClockSyncServer>> Create(std::shared_ptr<Participant> participant,
                                                           std::uint32_t server_id, const std::string& topic_suffix = "");
  ~ClockSyncServer();
  /// Requests answered so far.
  std::uint64_t answered() const { return answered_.load(); }

 private:
  ClockSyncServer() = default;
  std::uint32_t server_id_ = 0;
  std::atomic<std::uint64_t> answered_{0};
  std::uint64_t seq_ = 0;  // on the reception thread only
  std::unique_ptr<Publisher<msg::ClockReply>> reply_pub_;
  std::unique_ptr<Subscriber<msg::ClockRequest>> request_sub_;
};

/// Settings of a ClockSyncClient.
struct ClockSyncClientConfig {
  /// Time between requests, ms, [10, 60000].
  int period_ms = 200;
  /// Names this client in its requests (> 0); 0: derived from the process id.
  std::uint32_t client_id = 0;
  /// Only replies of this server count (> 0); 0: the first server that answers, kept.
  std::uint32_t server_id = 0;
  /// The estimator's window, drift bound and largest round trip.
  ClockOffsetConfig estimator;

  /// kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// Measures the offset of a server's CLOCK_MONOTONIC from this host's.
class ClockSyncClient {
 public:
  /// Starts asking at once. Errors: an invalid config, or the endpoints could not be made.
  static Expected<std::unique_ptr<ClockSyncClient>> Create(std::shared_ptr<Participant> participant,
                                                           const ClockSyncClientConfig& config,
                                                           const std::string& topic_suffix = "");
  /// Stops asking (joins the sending thread).
  ~ClockSyncClient();

  /// The offset now (server minus this host, with its uncertainty); empty before the first
  /// reply. ClockOffset::RemoteToLocal puts a server stamp on this host's clock.
  std::optional<ClockOffset> Estimate() const;
  /// Waits until the estimate's uncertainty is at most `max_uncertainty_ns`. kTimeout after
  /// `timeout_ns`, naming the bound, the best uncertainty reached and the replies counted.
  Expected<ClockOffset> WaitForEstimate(TimeNs max_uncertainty_ns, TimeNs timeout_ns) const;
  /// The server answering (0 until the first reply).
  std::uint32_t server_id() const;
  /// The offset as a mapping that this client keeps fresh: set to the estimate's offset at
  /// every reply it uses (identity before the first). Never null; shared with the stages that
  /// map stamps, and valid as long as any of them holds it.
  std::shared_ptr<const ClockMapping> mapping() const { return mapping_; }
  /// Replies used, and replies refused (another server or client, an impossible exchange).
  std::uint64_t replies() const { return replies_.load(); }
  std::uint64_t refused() const { return refused_.load(); }

 private:
  ClockSyncClient(const ClockSyncClientConfig& config) : config_(config), estimator_(config.estimator) {}
  void OnReply(const msg::ClockReply& reply);
  void Run();

  ClockSyncClientConfig config_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  ClockOffsetEstimator estimator_;  // under mutex_
  std::uint32_t server_id_ = 0;     // under mutex_
  bool stop_ = false;               // under mutex_
  std::atomic<std::uint64_t> replies_{0};
  std::atomic<std::uint64_t> refused_{0};
  std::shared_ptr<ClockMapping> mapping_ = std::make_shared<ClockMapping>();
  std::unique_ptr<Publisher<msg::ClockRequest>> request_pub_;
  std::unique_ptr<Subscriber<msg::ClockReply>> reply_sub_;
  std::thread thread_;
};

}  // namespace hpt::framework
