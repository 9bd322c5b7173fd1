#pragma once
/// @file
/// The thin DDS shell of the ALTER adapter: it converts messages and calls the link driver.
///
/// Inputs: hpt::msg::FlangeScrew on topics::kFlangeScrew (v in mm/s, w in deg/s, frame F or W)
/// and hpt::msg::PathSetPoint on topics::kPathSetPoint (X_W_T). Each is stamped with the time it
/// was received here, on this host's monotonic clock: the adapter uses a command only up to one
/// cycle after its reception, and refuses on arrival one whose header stamp (on this host's clock)
/// is too old or in the future (alter_adapter.h, "Command checks"). A screw's header stamp is the
/// capture time of the image it came from, put on this host's clock by the vision client
/// (docs/architecture.md section 10, "Time across hosts"); a set point's echoes a robot state's.
/// The adapter waits for the screw of each cycle's image (alter_adapter.h, "Same-cycle answers").
/// Each command carries the GUID of its DDS writer (SampleMeta::writer_guid) as its source, and
/// a writer that unmatches a command reader releases its latch (AdapterLink::WriterGone;
/// alter_adapter.h, "Command checks"). A refused command is counted in AdapterLink::Stats() and
/// logged: one line naming the topic, the writer, the field and the value, then at most one line
/// per kRefusalLogIntervalNs per topic, saying how many refusals were not logged in between.
/// Outputs: hpt::msg::RobotState on topics::kRobotState, one per STATUS answered, stamped at the
/// STATUS reception (frame_id 1 = W), published before the CORRECTION is written; and
/// hpt::msg::CorrectionReport on topics::kRobotCorrection after each CORRECTION. Nothing is
/// published before the first STATUS.
///
/// The link loop never writes to DDS itself: it posts each state and each correction report to
/// the shell's publishing thread (hpt/core/off_thread_sink.h), which writes them in that order.
/// A DataWriter's write can wait hundreds of milliseconds behind the middleware's own threads
/// while a reader joins; the loop then still answers every STATUS in its cycle. The publishing
/// thread runs at the priority of the thread that creates the shell (`--process-rt-priority`).

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <variant>

#include "hpt/core/off_thread_sink.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/puma_alter/adapter_link.h"

namespace hpt::puma_alter {

/// Converts a state sample to the wire type.
msg::RobotState ToMessage(const RobotStateSample& s, std::uint32_t source_id);
/// Converts a state sample and its correction to the report.
msg::CorrectionReport ToMessage(const CorrectionSample& c, std::uint32_t source_id);
/// Converts a wire screw (received now, `received_ns`; capture_ns from its header stamp) sent
/// by `source`. No checks here: the adapter checks every command (alter_adapter.h).
ScrewCommand FromMessage(const msg::FlangeScrew& m, TimeNs received_ns, const CommandSource& source = {});
/// Converts a wire set point (a torch tip target X_W_T; status_ns from its header stamp).
SetPointCommand FromMessage(const msg::PathSetPoint& m, TimeNs received_ns, const CommandSource& source = {});

/// Shortest interval between two refusal log lines of one topic, ns.
constexpr TimeNs kRefusalLogIntervalNs = kNsPerSecond;
/// Where refusal lines go (one line, no newline); the default writes them to stderr.
using LogSink = std::function<void(const std::string& line)>;

/// The shell. Owns its endpoints; `link` must outlive it, and its Run() must have returned (or
/// not begun) when the shell is destroyed.
class AlterDdsShell {
 public:
  /// Creates the endpoints (topic names get `topic_suffix`) and installs the state callback on
  /// `link`. Errors: those of the participant's endpoint creation.
  /// Refusal lines go to `log` (empty: stderr).
  static Expected<std::unique_ptr<AlterDdsShell>> Create(std::shared_ptr<framework::Participant> participant,
                                                         AdapterLink* link, const std::string& topic_suffix = "",
                                                         std::uint32_t source_id = 1, LogSink log = {});

  /// Publishes the samples already posted, then removes its callbacks from the link.
  ~AlterDdsShell();

  /// Blocks until every sample the link posted so far is published.
  void Flush();

  /// Robot states published so far.
  std::uint64_t published() const { return published_; }
  /// Samples not published because the publishing thread was kOutboxCapacity behind.
  std::uint64_t dropped() const;

  /// Samples the publishing thread may be behind the link loop: 64 cycles of a state and a
  /// report, 0.9 s at 28 ms.
  static constexpr std::uint32_t kOutboxCapacity = 128;

 private:
  AlterDdsShell() = default;
  // Logs a refusal of a command on `topic`, rate limited per topic.
  void LogRefusal(const std::string& topic, const char* kind, const CommandProblem& problem);
  std::shared_ptr<framework::Participant> participant_;
  LogSink log_;
  std::mutex log_mutex_;  // the two readers' threads log
  struct TopicLog {
    TimeNs last_ns = 0;
    bool logged = false;
    std::uint64_t suppressed = 0;
  };
  TopicLog screw_log_, set_point_log_;
  std::string screw_topic_, set_point_topic_;
  std::unique_ptr<framework::Publisher<msg::RobotState>> state_pub_;
  std::unique_ptr<framework::Publisher<msg::CorrectionReport>> correction_pub_;
  std::unique_ptr<framework::Subscriber<msg::FlangeScrew>> screw_sub_;
  std::unique_ptr<framework::Subscriber<msg::PathSetPoint>> set_point_sub_;
  std::atomic<std::uint64_t> published_{0};
  // What the link loop posts: a state, or a CORRECTION's report.
  using Outgoing = std::variant<RobotStateSample, CorrectionSample>;
  std::unique_ptr<OffThreadSink<Outgoing, kOutboxCapacity>> outbox_;
  AdapterLink* link_ = nullptr;
};

}  // namespace hpt::puma_alter
