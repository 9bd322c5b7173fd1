#include "hpt/sim_world/sim_world_component.h"

#include <cmath>

#include "hpt/core/state_vector.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/topics.h"

namespace hpt::sim_world {

using framework::ToMsg;

Status SimWorldComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("world", world.Validate());
  p.Check(std::isfinite(period_ms) && period_ms > 0, "period_ms", ValueToString(period_ms) + " must be > 0");
  p.Check(std::isfinite(linger_s) && linger_s >= 0, "linger_s", ValueToString(linger_s) + " must be >= 0");
  return p.ToStatus("sim_world component");
}

Expected<std::unique_ptr<SimWorldComponent>> SimWorldComponent::Create(
    const SimWorldComponentConfig& config, std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "sim_world: no participant");
  HPT_ASSIGN_OR_RETURN(SimWorld world, SimWorld::Create(config.world));
  return std::unique_ptr<SimWorldComponent>(new SimWorldComponent(config, std::move(world), std::move(participant)));
}

Status SimWorldComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  // For late observers (topics.h, kSimTruthHistory).
  HPT_TRY(open.Writer(framework::topics::kSimTruth, &truth_pub_,
                      framework::LateReaderHistory(framework::topics::kSimTruthHistory)));
  if (config_.subscribe_robot_state) {
    HPT_TRY(open.Reader(framework::topics::kRobotState, &robot_sub_,
                        [this](const msg::RobotState& s, const framework::SampleMeta&) {
                          std::lock_guard<std::mutex> lock(mutex_);
                          latest_w_f_ = s.w_f();
                        }));
  }
  return Ok();
}

Status SimWorldComponent::Activate() {
  active_ = true;
  t0_ns_.reset();
  return Ok();
}

Status SimWorldComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void SimWorldComponent::Shutdown() {
  robot_sub_.reset();
  truth_pub_.reset();
}

Status SimWorldComponent::Tick(TimeNs now_ns) {
  if (!active_ || !truth_pub_) return Ok();
  if (!t0_ns_) t0_ns_ = now_ns;
  const TimeNs t = now_ns - *t0_ns_;
  const TruthSample truth = world_.At(t);
  msg::SimTruth m;
  m.header().stamp_ns(now_ns);
  m.header().seq(seq_++);
  m.header().source_id(config_.source_id);
  m.header().frame_id(1);
  m.w_g(ToMsg(ToStateVector(truth.X_W_G)));
  m.w_p(ToMsg(ToStateVector(truth.X_W_P)));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (latest_w_f_) m.w_f(*latest_w_f_);
  }
  m.segment(static_cast<std::uint32_t>(truth.segment));
  m.done(truth.done);
  HPT_TRY(truth_pub_->Publish(m));
  done_ = NsToSeconds(t) >= world_.duration_s() + config_.linger_s;
  return Ok();
}

}  // namespace hpt::sim_world
