#include "hpt/core/off_thread_sink.h"

#include <gtest/gtest.h>

#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace hpt {
namespace {

TEST(OffThreadSinkTest, TheSinkGetsEveryItemInOrderOnItsOwnThread) {
  std::vector<int> got;
  std::thread::id sink_thread;
  {
    OffThreadSink<int, 8> sink([&](const int& v) {
      got.push_back(v);
      sink_thread = std::this_thread::get_id();
    });
    // Far more items than the ring holds: the producer retries a refused one.
    for (int i = 0; i < 10000; ++i) {
      while (!sink.Post(i)) std::this_thread::yield();
    }
    sink.Drain();
    EXPECT_EQ(got.size(), 10000u);
  }
  ASSERT_EQ(got.size(), 10000u);
  for (int i = 0; i < 10000; ++i) ASSERT_EQ(got[static_cast<std::size_t>(i)], i) << "at " << i;
  EXPECT_NE(sink_thread, std::this_thread::get_id());
}

TEST(OffThreadSinkTest, PostNeverWaitsForABlockedSinkAndCountsWhatAFullRingRefuses) {
  // The sink blocks inside its first item until the test releases it: every Post() below must
  // return while it is blocked (a Post() that waited would hang the test).
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> entered;
  std::vector<int> got;
  std::mutex got_mutex;
  OffThreadSink<int, 4> sink([&](const int& v) {
    if (v == 0) {
      entered.set_value();
      released.wait();
    }
    std::lock_guard<std::mutex> lock(got_mutex);
    got.push_back(v);
  });
  ASSERT_TRUE(sink.Post(0));
  entered.get_future().wait();
  // Item 0 still holds its slot while the sink works on it: three more fit.
  EXPECT_TRUE(sink.Post(1));
  EXPECT_TRUE(sink.Post(2));
  EXPECT_TRUE(sink.Post(3));
  EXPECT_FALSE(sink.Post(4));
  EXPECT_FALSE(sink.Post(5));
  EXPECT_EQ(sink.dropped(), 2u);
  {
    std::lock_guard<std::mutex> lock(got_mutex);
    EXPECT_TRUE(got.empty());
  }
  release.set_value();
  sink.Drain();
  std::lock_guard<std::mutex> lock(got_mutex);
  EXPECT_EQ(got, (std::vector<int>{0, 1, 2, 3}));
}

TEST(OffThreadSinkTest, TheDestructorHandsOverWhatWasPostedBeforeIt) {
  std::vector<int> got;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::thread releaser;
  {
    OffThreadSink<int, 16> sink([&](const int& v) {
      if (v == 0) released.wait();
      got.push_back(v);
    });
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(sink.Post(i));
    // Released from another thread, maybe while the destructor already waits: it must still
    // hand over items 1..9.
    releaser = std::thread([&] { release.set_value(); });
  }
  releaser.join();
  EXPECT_EQ(got, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
}

}  // namespace
}  // namespace hpt
