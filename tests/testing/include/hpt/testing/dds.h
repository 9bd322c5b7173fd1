#pragma once
/// @file
/// DDS test helpers (Fast DDS blackbox style): participants on a per-process domain, topics with
/// a per-process suffix, and a collector that waits on data with a timeout instead of sleeping.

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/testing/env.h"

namespace hpt::testing {

/// A participant on `domain` (this process's test domain by default); intraprocess delivery
/// off, so samples cross the chosen transport (shared memory by default) even between
/// participants of one process.
inline std::shared_ptr<framework::Participant> MakeTestParticipant(
    const std::string& name, framework::TransportProfile transport = framework::TransportProfile::kShm,
    int domain = UniqueDomainId()) {
  framework::ParticipantConfig c;
  c.domain_id = domain;
  c.name = name;
  c.transport = transport;
  c.intraprocess = false;
  auto p = framework::Participant::Create(c);
  if (!p) {
    ADD_FAILURE() << p.error().ToString();
    return nullptr;
  }
  return *p;
}

/// A topic of topics.h made unique to this test process.
inline framework::Topic TestTopic(const framework::Topic& t) { return t.WithSuffix(UniqueTopicSuffix()); }

/// Collects samples from a subscriber's handler; WaitFor blocks until `n` have arrived.
template <typename T>
class Collector {
 public:
  void Add(const T& sample) {
    std::lock_guard<std::mutex> lock(mutex_);
    samples_.push_back(sample);
    cv_.notify_all();
  }
  bool WaitFor(std::size_t n, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return samples_.size() >= n; });
  }
  /// Samples collected so far.
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_.size();
  }
  std::vector<T> samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  auto Handler() {
    return [this](const T& s, const framework::SampleMeta&) { Add(s); };
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<T> samples_;
};

/// Ten seconds, the default wait for matching and data.
constexpr TimeNs kMatchTimeoutNs = 10 * kNsPerSecond;

/// Sends one robot state from `from` to `to` on a test topic; a fatal failure unless the two
/// discover each other and it arrives (call it inside ASSERT_NO_FATAL_FAILURE). `profile` names
/// the transport setting in the failure messages.
inline void ExpectOneSampleDelivered(framework::Participant& from, framework::Participant& to,
                                     const std::string& profile) {
  const auto t = TestTopic(framework::topics::kRobotState);
  Collector<msg::RobotState> got;
  auto sub = to.CreateSubscriber<msg::RobotState>(t, got.Handler());
  auto pub = from.CreatePublisher<msg::RobotState>(t);
  ASSERT_TRUE(sub && pub);
  ASSERT_TRUE((*pub)->WaitForMatch(1, kMatchTimeoutNs)) << "no discovery with " << profile;
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs)) << "no discovery with " << profile;
  ASSERT_TRUE((*pub)->Publish(msg::RobotState{}));
  ASSERT_TRUE(got.WaitFor(1)) << "no delivery with " << profile;
}

}  // namespace hpt::testing
