#include "hpt/path_store/path_store_component.h"

#include <utility>

#include "hpt/core/state_vector.h"
#include "hpt/core/time.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/msg/settings.h"

namespace hpt::path_store {

using framework::PoseFromMsg;
using framework::ToMsg;

namespace {
// PathPoint.kept_stamps_ns's bound (idl/teach.idl): a vector of more frames publishes none.
constexpr std::size_t kKeptStampsBound = 128;
}  // namespace

Status PathStoreComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("recorder", recorder.Validate());
  p.Merge("playback", playback.Validate());
  return p.ToStatus("path store component config");
}

Expected<std::unique_ptr<PathStoreComponent>> PathStoreComponent::Create(
    const PathStoreComponentConfig& config, std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "path_store: no participant");
  HPT_ASSIGN_OR_RETURN(auto recorder, PathRecorder::Create(config.recorder));
  return std::unique_ptr<PathStoreComponent>(
      new PathStoreComponent(config, std::move(participant), std::move(recorder)));
}

PathStoreComponent::PathStoreComponent(const PathStoreComponentConfig& config,
                                       std::shared_ptr<framework::Participant> p,
                                       std::unique_ptr<PathRecorder> recorder)
    : config_(config), participant_(std::move(p)), recorder_(std::move(recorder)) {}

PathStoreComponent::~PathStoreComponent() { Shutdown(); }

Status PathStoreComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  HPT_TRY(open.Writer(framework::topics::kPathPoint, &point_pub_));
  HPT_TRY(open.Writer(framework::topics::kPathBreak, &break_pub_));
  HPT_TRY(open.Writer(framework::topics::kPathSetPoint, &set_point_pub_));
  HPT_TRY(open.Writer(framework::topics::kControllerSettingsApplied, &applied_pub_));
  HPT_TRY(open.Reader(framework::topics::kTobState, &tob_sub_, this, &PathStoreComponent::OnTob));
  HPT_TRY(open.Reader(framework::topics::kControllerSettings, &settings_sub_, this, &PathStoreComponent::OnSettings));
  HPT_TRY(open.Reader(framework::topics::kRobotState, &robot_sub_, this, &PathStoreComponent::OnRobot));
  return Ok();
}

Status PathStoreComponent::Activate() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (config_.record_on_start) recording_ = true;
    PublishApplied();
  }
  active_ = true;
  return Ok();
}

void PathStoreComponent::PublishApplied() {
  if (!applied_pub_) return;
  msg::ControllerSettings m;
  m.header().stamp_ns(MonotonicNowNs());
  m.header().seq(settings_received_);
  m.header().source_id(msg::kSettingsFromPathStore);
  m.record(recording_);
  m.record_of(config_.recorder.record_of == PathOf::kP ? msg::kPathOfP : msg::kPathOfG);
  m.recording_delay_cycles(static_cast<std::uint32_t>(config_.recorder.recording_delay_cycles));
  (void)applied_pub_->Publish(m);
}

Status PathStoreComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void PathStoreComponent::Shutdown() {
  active_ = false;
  robot_sub_.reset();
  tob_sub_.reset();
  settings_sub_.reset();
  point_pub_.reset();
  break_pub_.reset();
  set_point_pub_.reset();
  applied_pub_.reset();
}

Path PathStoreComponent::path() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return recorder_->path();
}

Status PathStoreComponent::StartPlayback(const Path& path) {
  if (path.points.empty()) return MakeError(ErrorCode::kInvalidArgument, "path_store: the path to play back is empty");
  std::lock_guard<std::mutex> lock(mutex_);
  pending_playback_ = path;
  player_.reset();
  return Ok();
}

bool PathStoreComponent::playing() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_playback_.has_value() || player_ != nullptr;
}

void PathStoreComponent::OnTob(const msg::TobState& s) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++tob_samples_;
  if (!recording_) return;
  std::optional<TobSample> sample;
  // Only a state with world poses is a frame: kTobLost, kTobNoWorldPose (w_g / w_p zero, no
  // flange pose at capture) and unknown statuses are cycles without one.
  const bool has_world_pose = (s.status() == msg::kTobFull || s.status() == msg::kTobPositionOnly) && s.sources_seen() > 0;
  if (has_world_pose) {
    TobSample t;
    t.stamp_ns = s.header().stamp_ns();
    t.X_W_G = PoseFromMsg(s.w_g());
    t.X_W_P = PoseFromMsg(s.w_p());
    t.sources_seen = static_cast<int>(s.sources_seen());
    t.position_only = s.status() != msg::kTobFull;
    t.cov_G_W = framework::CovarianceFromMsg(s.cov_g_w());
    t.p_W_F_mm = PoseFromMsg(s.w_f()).translation();
    t.p_C_G_mm = PoseFromMsg(s.c_g()).translation();
    sample = t;
  }
  (void)recorder_->AddCycle(s.header().stamp_ns(), sample);
  PublishNewPoints(s.header().stamp_ns());
}

namespace {

std::uint32_t ToMsgReason(BreakReason r) {
  switch (r) {
    case BreakReason::kLinkLost: return msg::kBreakLinkLost;
    case BreakReason::kTobLost: return msg::kBreakTobLost;
    case BreakReason::kOperatorStop: return msg::kBreakOperatorStop;
    case BreakReason::kEnd: return msg::kBreakEnd;
    case BreakReason::kReachLimit: return msg::kBreakReachLimit;
  }
  return msg::kBreakEnd;
}

}  // namespace

void PathStoreComponent::PublishChangedBreaks(TimeNs stamp_ns) {
  const Path& path = recorder_->path();
  if (published_breaks_.size() > path.breaks.size()) published_breaks_.clear();  // a new path
  for (std::size_t i = 0; i < path.breaks.size(); ++i) {
    const PathBreak& b = path.breaks[i];
    const bool open = recorder_->open_break() == static_cast<int>(i);
    if (i < published_breaks_.size()) {
      const PublishedBreak& was = published_breaks_[i];
      if (was.open == open && was.b.before_index == b.before_index && was.b.reason == b.reason &&
          was.b.start_time_s == b.start_time_s && was.b.end_time_s == b.end_time_s) {
        continue;
      }
      published_breaks_[i] = {b, open};
    } else {
      published_breaks_.push_back({b, open});
    }
    if (!break_pub_) continue;
    msg::PathBreak m;
    m.header().stamp_ns(stamp_ns);
    m.header().seq(static_cast<std::uint64_t>(i));
    m.header().frame_id(1);  // W
    m.number(static_cast<std::uint32_t>(i));
    m.before_index(static_cast<std::uint32_t>(b.before_index));
    m.reason(ToMsgReason(b.reason));
    m.open(open);
    m.origin_ns(path.origin_ns);
    m.start_time_s(b.start_time_s);
    m.end_time_s(b.end_time_s);
    (void)break_pub_->Publish(m);
  }
}

void PathStoreComponent::PublishNewPoints(TimeNs stamp_ns) {
  const Path& path = recorder_->path();
  if (published_points_ > path.points.size()) published_points_ = 0;  // a new path
  for (; published_points_ < path.points.size(); ++published_points_) {
    const PathPoint& p = path.points[published_points_];
    if (!point_pub_) continue;
    msg::PathPoint m;
    m.header().stamp_ns(p.last_cycle_ns != 0 ? p.last_cycle_ns : stamp_ns);  // its window's last image
    m.header().seq(static_cast<std::uint64_t>(p.index));
    m.header().frame_id(1);  // W
    m.index(static_cast<std::uint32_t>(p.index));
    m.of(config_.recorder.record_of == PathOf::kG ? msg::kPathOfG : msg::kPathOfP);
    m.sources_seen(static_cast<std::uint32_t>(p.sources_seen));
    m.frames_used(static_cast<std::uint32_t>(p.frames_used));
    m.w(ToMsg(p.w));
    m.segment(static_cast<std::uint32_t>(p.segment));
    m.cov_w(framework::CovarianceToMsg(p.cov));
    if (const auto kept = recorder_->kept_frame_stamps(published_points_); kept.size() <= kKeptStampsBound) {
      m.kept_stamps_ns().assign(kept.begin(), kept.end());
    }
    (void)point_pub_->Publish(m);
  }
  PublishChangedBreaks(stamp_ns);
}

void PathStoreComponent::BeginBreak(BreakReason reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  recorder_->BeginBreak(reason);
  PublishNewPoints(MonotonicNowNs());
}

void PathStoreComponent::EndBreak(BreakReason reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  recorder_->EndBreak(reason);
}

void PathStoreComponent::FinishPath(BreakReason reason, double open_for_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  recorder_->Finish(reason, open_for_s);
  PublishNewPoints(MonotonicNowNs());
}

void PathStoreComponent::OnSettings(const msg::ControllerSettings& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const PathOf of = s.record_of() == msg::kPathOfP ? PathOf::kP : PathOf::kG;
  const int delay = static_cast<int>(s.recording_delay_cycles());
  if (of != config_.recorder.record_of || (delay > 0 && delay != config_.recorder.recording_delay_cycles)) {
    PathRecorderConfig rc = config_.recorder;
    rc.record_of = of;
    if (delay > 0) rc.recording_delay_cycles = delay;
    if (auto r = PathRecorder::Create(rc)) {
      recorder_ = std::move(*r);
      config_.recorder = rc;
      published_points_ = 0;
      published_breaks_.clear();
    }
  }
  // Switched off while recording: the gap until it is switched on again is a break.
  if (recording_ && !s.record()) {
    recorder_->BeginBreak(BreakReason::kOperatorStop);
    PublishNewPoints(s.header().stamp_ns());
  } else if (!recording_ && s.record()) {
    recorder_->EndBreak(BreakReason::kOperatorStop);
  }
  recording_ = s.record();
  ++settings_received_;
  PublishApplied();
}

void PathStoreComponent::OnRobot(const msg::RobotState& s) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  struct Count {
    std::atomic<std::uint64_t>* n;
    ~Count() { ++*n; }  // counted once handled
  } count{&robot_samples_};
  if (recording_) {
    recorder_->RobotLimit((s.flags() & msg::kRobotLimitHit) != 0);
    PublishNewPoints(s.header().stamp_ns());  // a reach_limit break closes the window so far
  }
  if (pending_playback_) {
    // Start from the tool's pose of this cycle.
    const Pose X_W_T = PoseFromMsg(s.w_f()) * config_.playback.X_F_T();
    auto player = PathPlayer::Create(*pending_playback_, config_.playback, X_W_T);
    pending_playback_.reset();
    if (player) player_ = std::move(*player);
  }
  if (!player_) return;
  const auto sp = player_->Next();
  if (!sp) {
    player_.reset();
    return;
  }
  msg::PathSetPoint m;
  m.header().stamp_ns(s.header().stamp_ns());
  m.header().seq(set_point_seq_++);
  m.header().frame_id(1);  // W
  m.index(static_cast<std::uint32_t>(std::max(sp->index, 0)));
  m.w_t(ToMsg(ToStateVector(sp->X_W_T)));
  m.segment(static_cast<std::uint32_t>(std::max(sp->segment, 0)));
  m.move(sp->move == Move::kWeld ? msg::kMoveWeld : sp->move == Move::kTransit ? msg::kMoveTransit : msg::kMoveHold);
  if (set_point_pub_) (void)set_point_pub_->Publish(m);
}

}  // namespace hpt::path_store
