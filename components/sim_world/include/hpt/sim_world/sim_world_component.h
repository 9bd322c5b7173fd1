#pragma once
/// @file
/// The DDS shell of the simulated world, for the live demo (docs/architecture.md section 4).
///
/// @system SimWorldComponent
///   input  hpt/robot/state (msg::RobotState, kRobotState): the emulated arm's X_W_F, copied
///          into the truth as w_f (optional, `subscribe_robot_state`)
///   output hpt/sim/truth (msg::SimTruth, kSimTruth): the true X_W_G and X_W_P every tick
///          (period_ms), stamp = the tick's clock time; frame_id 1 (W); `segment` the script
///          segment, `done` once the operator has finished.
/// Before the first tick nothing is published; before the first robot state w_f is zero.
/// Simulated time starts at the first tick after Activate(); done() turns true `linger_s`
/// after the script's end so that the executor stops.

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "hpt/core/expected.h"
#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/sim_world/sim_world.h"

namespace hpt::sim_world {

/// The shell's configuration.
struct SimWorldComponentConfig {
  SimWorldConfig world;                ///< the operator and the script
  double period_ms = 28.0;             ///< truth publication period, ms > 0 (the ALTER cycle)
  bool subscribe_robot_state = true;   ///< fill w_f from hpt/robot/state
  double linger_s = 1.0;               ///< keep publishing after the script's end, s >= 0
  std::uint32_t source_id = 0;         ///< Header.source_id of the samples
  std::string topic_suffix;            ///< appended to every topic name (tests)

  template <typename A>
  void Serialize(A* a) {
    a->Visit("world", &world);
    a->Visit("period_ms", &period_ms);
    a->Visit("subscribe_robot_state", &subscribe_robot_state);
    a->Visit("linger_s", &linger_s);
    a->Visit("source_id", &source_id);
    a->Visit("topic_suffix", &topic_suffix);
  }
  /// Every problem at once, each naming its field and value.
  Status Validate() const;
};

/// Publishes the world's truth on the executor's clock.
class SimWorldComponent final : public framework::Component {
 public:
  /// Validates the config and builds the world (kInvalidConfig, kNotFound for a missing CSV).
  static Expected<std::unique_ptr<SimWorldComponent>> Create(const SimWorldComponentConfig& config,
                                                             std::shared_ptr<framework::Participant> participant);

  std::string name() const override { return "sim_world"; }
  /// Creates the truth publisher and the robot-state subscriber.
  Status Configure() override;
  /// The next tick starts the script's clock.
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;
  /// Publishes the truth at the tick's simulated time.
  Status Tick(TimeNs now_ns) override;
  TimeNs period_ns() const override { return SecondsToNs(config_.period_ms * 1e-3); }
  bool done() const override { return done_; }

  const SimWorld& world() const { return world_; }

 private:
  SimWorldComponent(const SimWorldComponentConfig& config, SimWorld world,
                    std::shared_ptr<framework::Participant> participant)
      : config_(config), world_(std::move(world)), participant_(std::move(participant)) {}

  SimWorldComponentConfig config_;
  SimWorld world_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<framework::Publisher<msg::SimTruth>> truth_pub_;
  std::unique_ptr<framework::Subscriber<msg::RobotState>> robot_sub_;
  std::mutex mutex_;
  std::optional<msg::StateVector> latest_w_f_;  // guarded by mutex_
  std::optional<TimeNs> t0_ns_;
  std::uint64_t seq_ = 0;
  bool active_ = false;
  bool done_ = false;
};

}  // namespace hpt::sim_world
