#pragma once
/// @file
/// Hands items from one real-time thread to a sink that runs on its own thread.
///
/// A cycle loop that must answer within its deadline (the ALTER adapter's link loop) must not
/// call anything that can block: a DDS DataWriter's write takes the writer's mutex, which the
/// middleware's discovery and event threads also take while they match a new reader or resend
/// history, and those threads run below the loop's priority, so the loop can wait behind every
/// thread that preempts them (a priority inversion; measured 310-324 ms inside one write while
/// the vision client joined on a loaded machine, so that the controller left ALTER after five
/// missed cycles). The loop posts instead: Post() copies the item into a bounded single-producer,
/// single-consumer ring and wakes the sink's thread, and never blocks, allocates or takes a lock
/// (a futex wake when the sink's thread sleeps). The sink's thread takes the items in the order
/// posted. When the ring is full, Post() refuses the item and counts it: the loop keeps its
/// cycle, and the sink misses the newest items rather than the loop a deadline.
///
/// The sink's thread is created by the constructor and inherits the creating thread's
/// scheduling (a process that entered real time at the top of main gives it the middleware's
/// priority, hpt/core/realtime.h). The destructor hands the sink every item posted before it
/// and joins the thread.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>
#include <type_traits>
#include <utility>

namespace hpt {

/// A sink on its own thread for items of type T (copyable) posted by one thread, with room for
/// `Capacity` items (a power of two, >= 2) in flight.
template <typename T, std::uint32_t Capacity>
class OffThreadSink {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "Capacity must be a power of two");
  static_assert(std::is_copy_assignable_v<T> && std::is_default_constructible_v<T>);

 public:
  using Sink = std::function<void(const T&)>;

  /// Starts the sink's thread; `sink` is called on it for each item, one at a time.
  explicit OffThreadSink(Sink sink) : sink_(std::move(sink)), thread_([this] { Run(); }) {}

  OffThreadSink(const OffThreadSink&) = delete;
  OffThreadSink& operator=(const OffThreadSink&) = delete;

  /// Hands the sink every item posted so far, then joins its thread.
  ~OffThreadSink() {
    stop_.store(true, std::memory_order_release);
    Wake();
    thread_.join();
  }

  /// Posts a copy of `item` (one producer thread only). Never blocks. Returns false, and counts
  /// the item in dropped(), when `Capacity` items are still waiting for the sink.
  bool Post(const T& item) {
    const std::uint32_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == Capacity) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    ring_[head & (Capacity - 1)] = item;
    head_.store(head + 1, std::memory_order_release);
    Wake();
    return true;
  }

  /// Blocks until the sink has returned for every item posted before this call (from the
  /// producer thread, or from any thread once the producer has stopped).
  void Drain() {
    const std::uint32_t target = head_.load(std::memory_order_acquire);
    for (std::uint32_t done = tail_.load(std::memory_order_acquire); done != target;
         done = tail_.load(std::memory_order_acquire)) {
      tail_.wait(done, std::memory_order_acquire);
    }
  }

  /// Items refused because the ring was full.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  void Wake() {
    signal_.fetch_add(1, std::memory_order_release);
    signal_.notify_one();
  }

  void Run() {
    while (true) {
      const std::uint32_t seen = signal_.load(std::memory_order_acquire);
      std::uint32_t tail = tail_.load(std::memory_order_relaxed);
      while (tail != head_.load(std::memory_order_acquire)) {
        sink_(ring_[tail & (Capacity - 1)]);
        tail_.store(++tail, std::memory_order_release);
        tail_.notify_all();
      }
      if (stop_.load(std::memory_order_acquire) && tail == head_.load(std::memory_order_acquire)) return;
      signal_.wait(seen, std::memory_order_acquire);
    }
  }

  Sink sink_;
  std::array<T, Capacity> ring_{};
  // Free-running counts of items posted (head, by the producer) and sunk (tail, by the sink's
  // thread); their difference modulo 2^32 is the fill, as Capacity divides 2^32.
  std::atomic<std::uint32_t> head_{0};
  std::atomic<std::uint32_t> tail_{0};
  std::atomic<std::uint32_t> signal_{0};  // bumped by every Post() and by the destructor
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0};
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace hpt
