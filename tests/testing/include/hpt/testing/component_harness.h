#pragma once
/// @file
/// The harness of the component tests: the components under test run on one participant, the
/// test plays the rest of the system on another (both on this process's test domain, intraprocess
/// delivery off, so every sample crosses shared memory), topics carry this process's suffix.
/// Waits poll or block with a timeout; none sleeps a fixed time.

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/testing/dds.h"

namespace hpt::testing {

/// Two participants, the topic suffix and the running components of one test.
class ComponentHarness {
 public:
  /// Participants named "<name>_rig" (the test's side) and "<name>_node" (the components'); a
  /// participant that cannot be made is a test failure and left null (see ok()).
  explicit ComponentHarness(const std::string& name);
  /// Shuts the components down (ShutdownComponents) before the participants go.
  ~ComponentHarness();
  ComponentHarness(const ComponentHarness&) = delete;
  ComponentHarness& operator=(const ComponentHarness&) = delete;

  /// Both participants exist.
  bool ok() const { return rig != nullptr && node != nullptr; }
  /// `t` with this harness's suffix (the name the components use with topic_suffix = suffix).
  framework::Topic T(const framework::Topic& t) const { return t.WithSuffix(suffix); }

  /// A writer of wire type M on the rig (topic suffixed).
  template <typename M>
  Expected<std::unique_ptr<framework::Publisher<M>>> Writer(const framework::Topic& topic) const {
    return rig->CreatePublisher<M>(T(topic));
  }
  /// A reader of wire type M on the rig (topic suffixed) that adds every sample to `into`.
  template <typename M>
  Expected<std::unique_ptr<framework::Subscriber<M>>> Collect(const framework::Topic& topic, Collector<M>& into) const {
    return rig->CreateSubscriber<M>(T(topic), into.Handler());
  }

  /// Creates component C through C::Create(config, participant) with config.topic_suffix set to
  /// this harness's suffix, then configures and activates it, the way an Executor does. The
  /// harness owns it and shuts it down. Null, with a test failure that names the component, the
  /// step and its error, when a step fails. `participant` defaults to `node`.
  template <typename C, typename Config>
  C* Start(Config config, std::shared_ptr<framework::Participant> participant = nullptr) {
    config.topic_suffix = suffix;
    auto c = C::Create(config, participant ? std::move(participant) : node);
    if (!c) {
      ADD_FAILURE() << "creating a component: " << c.error().ToString();
      return nullptr;
    }
    C* raw = c->get();
    Keep(std::move(*c));
    return Run(*raw) ? raw : nullptr;
  }

  /// Shuts down the running components in the reverse order of their start (each once; they
  /// stay owned, so their counters can still be read).
  void ShutdownComponents();

  std::shared_ptr<framework::Participant> rig;
  std::shared_ptr<framework::Participant> node;
  std::string suffix;

 private:
  void Keep(std::unique_ptr<framework::Component> c);
  bool Run(framework::Component& c);
  // Declared after the participants: the components go before them.
  std::vector<std::unique_ptr<framework::Component>> components_;
  std::vector<framework::Component*> running_;
};

/// Passes when every endpoint (an Expected of a Publisher or Subscriber) was created and has
/// matched at least one remote endpoint within kMatchTimeoutNs; otherwise names the first that
/// failed (its position, from 1) and why.
template <typename... Endpoints>
::testing::AssertionResult AllMatched(const Endpoints&... endpoints) {
  int position = 0;
  std::string failure;
  const auto check = [&](const auto& e) {
    ++position;
    if (!failure.empty()) return;
    if (!e) {
      failure = "endpoint " + std::to_string(position) + " was not created: " + e.error().ToString();
    } else if (!(*e)->WaitForMatch(1, kMatchTimeoutNs)) {
      failure = "endpoint " + std::to_string(position) + " matched no remote endpoint within 10 s";
    }
  };
  (check(endpoints), ...);
  if (failure.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << failure;
}

/// Polls `done` every millisecond until it holds (true) or `timeout` passes (false).
bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout = std::chrono::seconds(10));

/// Best-effort streams (sensor QoS) may drop a sample while the shared-memory ports open, and a
/// component's side of a match may complete a moment after ours: calls `send` and waits up to
/// 500 ms for `arrived`, up to 20 times. False when `send` fails or nothing arrived.
bool SendUntil(const std::function<bool()>& send, const std::function<bool()>& arrived);

/// SendUntil publishing `sample` on `pub` each time.
template <typename T>
bool PublishUntil(framework::Publisher<T>& pub, const T& sample, const std::function<bool()>& arrived) {
  return SendUntil([&] { return static_cast<bool>(pub.Publish(sample)); }, arrived);
}

}  // namespace hpt::testing
