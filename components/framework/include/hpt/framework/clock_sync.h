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
  std::unique_ptr<Publisher<msg::ClockRequest>> request_pub_;
  std::unique_ptr<Subscriber<msg::ClockReply>> reply_sub_;
  std::thread thread_;
};

}  // namespace hpt::framework
