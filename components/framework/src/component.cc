#include "hpt/framework/component.h"

#include <csignal>
#include <thread>

namespace hpt::framework {

Executor::~Executor() { Stop(); }

void Executor::Add(std::unique_ptr<Component> component) {
  HPT_DEMAND(state_ == LifecycleState::kUnconfigured, "components are added before Start()");
  components_.push_back(std::move(component));
}

Status Executor::Start() {
  // Configure every component first, then activate them: a producer that waits in Activate()
  // for its reader finds the reader already configured.
  std::size_t configured = 0;
  std::size_t activated = 0;
  auto fail = [&](const Component& c, const Status& s) -> Status {
    for (std::size_t j = configured; j-- > 0;) {
      if (j < activated) (void)components_[j]->Deactivate();
      components_[j]->Shutdown();
    }
    state_ = LifecycleState::kFinalized;
    return MakeError(s.error().code, c.name() + ": " + s.error().message);
  };
  for (; configured < components_.size(); ++configured) {
    Component& c = *components_[configured];
    if (Status s = c.Configure(); !s) {
      c.Shutdown();
      return fail(c, s);
    }
  }
  for (; activated < components_.size(); ++activated) {
    Component& c = *components_[activated];
    if (Status s = c.Activate(); !s) return fail(c, s);
  }
  const TimeNs now = clock_.NowNs();
  next_tick_ns_.assign(components_.size(), now);
  state_ = LifecycleState::kActive;
  return Ok();
}

Status Executor::Spin(const std::atomic<bool>& stop) {
  HPT_DEMAND(state_ == LifecycleState::kActive, "Spin() needs a started executor");
  while (!stop.load()) {
    bool all_done = !components_.empty();
    TimeNs next = clock_.NowNs() + 10 * kNsPerMs;  // wake at least every 10 ms to check `stop`
    for (std::size_t i = 0; i < components_.size(); ++i) {
      Component& c = *components_[i];
      all_done = all_done && c.done();
      if (c.period_ns() <= 0) continue;
      const TimeNs now = clock_.NowNs();
      if (now >= next_tick_ns_[i]) {
        if (Status s = c.Tick(now); !s) return MakeError(s.error().code, c.name() + ": " + s.error().message);
        next_tick_ns_[i] += c.period_ns();
        if (next_tick_ns_[i] < now) next_tick_ns_[i] = now + c.period_ns();  // overrun: no burst
      }
      next = std::min(next, next_tick_ns_[i]);
    }
    if (all_done) break;
    const TimeNs wait = next - clock_.NowNs();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
  }
  return Ok();
}

void Executor::Stop() {
  if (state_ != LifecycleState::kActive) return;
  for (auto it = components_.rbegin(); it != components_.rend(); ++it) {
    (void)(*it)->Deactivate();
    (*it)->Shutdown();
  }
  state_ = LifecycleState::kFinalized;
}

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop.store(true); }
}  // namespace

const std::atomic<bool>& InstallStopSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

}  // namespace hpt::framework
