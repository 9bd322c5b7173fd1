#pragma once
/// @file
/// The component life cycle (rclcpp_lifecycle's steps) and the executor that runs one or several
/// components in a process (rclcpp composition).
///
/// A component is built from exactly one validated config struct plus the participant, through a
/// static factory returning Expected (never a half-built object). Then:
///   Configure()  - create publishers/subscribers, open devices;
///   Activate()   - start producing (a camera streams, an adapter enters ALTER);
///   Deactivate() - stop producing, devices stay open;
///   Shutdown()   - release everything; called once, also after a failed step.
/// Tick() runs periodically on the executor's thread when period_ns() > 0.

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt::framework {

/// Life-cycle states.
enum class LifecycleState { kUnconfigured, kInactive, kActive, kFinalized };

/// Base class of every component.
class Component {
 public:
  virtual ~Component() = default;
  /// A short name for logs ("blob_extractor").
  virtual std::string name() const = 0;
  virtual Status Configure() { return Ok(); }
  virtual Status Activate() { return Ok(); }
  virtual Status Deactivate() { return Ok(); }
  virtual void Shutdown() {}
  /// Periodic work; `now_ns` is the executor clock's time. An error stops the executor.
  virtual Status Tick(TimeNs /*now_ns*/) { return Ok(); }
  /// Tick period, ns; 0 = never ticked (purely event driven).
  virtual TimeNs period_ns() const { return 0; }
  /// True once the component has finished its work (the executor stops when all are done).
  virtual bool done() const { return false; }
};

/// Runs components: configures and activates them in order, ticks them, and on stop deactivates
/// and shuts them down in reverse order.
class Executor {
 public:
  explicit Executor(const Clock& clock = SteadyClock::Instance()) : clock_(clock) {}
  ~Executor();

  /// Adds a component (before Start).
  void Add(std::unique_ptr<Component> component);

  /// Configures every component in order, then activates every one in order. On the first
  /// error, those already configured are deactivated (if active) and shut down in reverse order,
  /// and the error names the component.
  Status Start();

  /// Ticks components until `stop` becomes true, every component reports done(), or a Tick
  /// fails (its error is returned, naming the component). Sleeps between ticks.
  Status Spin(const std::atomic<bool>& stop);

  /// Deactivate + Shutdown in reverse order (idempotent).
  void Stop();

  LifecycleState state() const { return state_; }
  const std::vector<std::unique_ptr<Component>>& components() const { return components_; }

 private:
  const Clock& clock_;
  std::vector<std::unique_ptr<Component>> components_;
  std::vector<TimeNs> next_tick_ns_;
  LifecycleState state_ = LifecycleState::kUnconfigured;
};

/// Installs SIGINT/SIGTERM handlers that set the returned flag (for apps).
const std::atomic<bool>& InstallStopSignalHandlers();

}  // namespace hpt::framework
