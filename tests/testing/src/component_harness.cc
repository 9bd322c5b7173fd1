#include "hpt/testing/component_harness.h"

#include <thread>

#include "hpt/testing/env.h"

namespace hpt::testing {

ComponentHarness::ComponentHarness(const std::string& name)
    : rig(MakeTestParticipant(name + "_rig")), node(MakeTestParticipant(name + "_node")), suffix(UniqueTopicSuffix()) {}

ComponentHarness::~ComponentHarness() { ShutdownComponents(); }

bool ComponentHarness::Run(framework::Component& c) {
  if (Status s = c.Configure(); !s) {
    ADD_FAILURE() << c.name() << ": Configure: " << s.error().ToString();
    return false;
  }
  if (Status s = c.Activate(); !s) {
    ADD_FAILURE() << c.name() << ": Activate: " << s.error().ToString();
    return false;
  }
  return true;
}

void ComponentHarness::Keep(std::unique_ptr<framework::Component> c) {
  running_.push_back(c.get());
  components_.push_back(std::move(c));
}

void ComponentHarness::ShutdownComponents() {
  for (auto it = running_.rbegin(); it != running_.rend(); ++it) (*it)->Shutdown();
  running_.clear();
}

bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

bool SendUntil(const std::function<bool()>& send, const std::function<bool()>& arrived) {
  for (int attempt = 0; attempt < 20; ++attempt) {
    if (!send()) return false;
    if (WaitUntil(arrived, std::chrono::milliseconds(500))) return true;
  }
  return false;
}

}  // namespace hpt::testing
