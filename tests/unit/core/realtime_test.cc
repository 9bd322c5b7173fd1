#include "hpt/core/realtime.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <future>
#include <thread>

namespace hpt {
namespace {

int PolicyOf(pthread_t t, int* priority) {
  int policy = -1;
  sched_param p{};
  if (::pthread_getschedparam(t, &policy, &p) != 0) return -1;
  *priority = p.sched_priority;
  return policy;
}

TEST(RealtimeTest, AProcessEntersRealTimeWithTheThreadsItAlreadyHasAndKeepsThoseAbove) {
  // A normal worker, a real-time one at 7, and the calling thread.
  std::promise<void> stop;
  std::shared_future<void> stopped = stop.get_future().share();
  std::thread normal([&] { stopped.wait(); });
  std::promise<Status> high_ready;
  std::thread high([&] {
    high_ready.set_value(MakeThreadRealtime(7));
    stopped.wait();
  });
  const Status high_status = high_ready.get_future().get();
  if (!high_status) {
    stop.set_value();
    normal.join();
    high.join();
    GTEST_SKIP() << "no CAP_SYS_NICE here: " << high_status.error().message;
  }
  const Status s = MakeProcessRealtime(3);
  int prio = 0;
  EXPECT_TRUE(s) << (s ? "" : s.error().message);
  EXPECT_EQ(PolicyOf(normal.native_handle(), &prio), SCHED_FIFO);
  EXPECT_EQ(prio, 3);
  EXPECT_EQ(PolicyOf(high.native_handle(), &prio), SCHED_FIFO);
  EXPECT_EQ(prio, 7) << "a thread already real time keeps its priority";
  EXPECT_EQ(PolicyOf(::pthread_self(), &prio), SCHED_FIFO);
  EXPECT_EQ(prio, 3);
  // A thread created afterwards inherits its creator's policy.
  std::promise<int> child_policy;
  std::thread child([&] {
    int p = 0;
    child_policy.set_value(PolicyOf(::pthread_self(), &p));
  });
  EXPECT_EQ(child_policy.get_future().get(), SCHED_FIFO);
  child.join();
  stop.set_value();
  normal.join();
  high.join();
  // Back to normal scheduling for the rest of the test binary.
  sched_param p{};
  EXPECT_EQ(::pthread_setschedparam(::pthread_self(), SCHED_OTHER, &p), 0);
}

TEST(RealtimeTest, APriorityOutsideOneToNinetyNineIsRefusedNamingIt) {
  for (int bad : {0, 100, -4}) {
    const Status s = MakeProcessRealtime(bad);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(s.error().message.find(std::to_string(bad)), std::string::npos) << s.error().message;
  }
}

}  // namespace
}  // namespace hpt
