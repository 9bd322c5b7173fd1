// One-way latency of the framework's transports, measured in one run on this machine:
// a state-sized message and 640x480 / 1280x1024 mono8 images, over
//   - SHM copy: shared-memory transport, data sharing off (serialize, copy, deserialize);
//   - zero-copy: data sharing with loaned samples (the reader gets a pointer into the pool);
//   - UDP loopback: UDPv4 on 127.0.0.1 (fragmented for images).
// Latency = reader's handler time - writer's stamp just before publishing, one monotonic clock.
// Prints p50/p99 per case and the ratio to SHM copy. Usage: hpt_latency_bench [samples]
#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"

namespace hpt {
namespace {

using framework::DataSharing;
using framework::TransportProfile;

enum class Mode { kShmCopy, kZeroCopy, kUdpLoopback };
const char* ModeName(Mode m) {
  switch (m) {
    case Mode::kShmCopy: return "SHM copy";
    case Mode::kZeroCopy: return "zero-copy loan";
    case Mode::kUdpLoopback: return "UDP loopback";
  }
  return "?";
}

struct Result {
  double p50_us = 0, p99_us = 0;
  int received = 0, sent = 0;
};

template <typename T>
constexpr bool kIsImage = !std::is_same_v<T, msg::RobotState>;

template <typename T>
Result Measure(Mode mode, int samples, int domain) {
  framework::ParticipantConfig pc;
  pc.domain_id = domain;
  pc.intraprocess = false;
  pc.transport = mode == Mode::kUdpLoopback ? TransportProfile::kLoopback : TransportProfile::kShm;
  pc.shm_segment_mib = 64;
  auto a = framework::Participant::Create(pc);
  auto b = framework::Participant::Create(pc);
  if (!a || !b) {
    std::fprintf(stderr, "participant: %s\n", (!a ? a.error() : b.error()).ToString().c_str());
    std::exit(1);
  }
  framework::EndpointOptions opt;
  opt.data_sharing = mode == Mode::kZeroCopy ? DataSharing::kAuto : DataSharing::kOff;
  // Images as sensor data (best effort); the state as robot state (reliable).
  const framework::Topic topic{"hpt/bench/latency", kIsImage<T> ? framework::QosKind::kSensor : framework::QosKind::kState};

  std::mutex mutex;
  std::condition_variable cv;
  std::vector<double> latencies_us;
  latencies_us.reserve(static_cast<std::size_t>(samples));
  std::uint64_t last_seq = 0;
  auto sub = (*b)->CreateSubscriber<T>(topic, [&](const T& s, const framework::SampleMeta&) {
    const TimeNs now = MonotonicNowNs();
    std::lock_guard<std::mutex> lock(mutex);
    latencies_us.push_back(static_cast<double>(now - s.header().stamp_ns()) * 1e-3);
    last_seq = s.header().seq();
    cv.notify_all();
  }, opt);
  auto pub = (*a)->CreatePublisher<T>(topic, opt);
  if (!sub || !pub) std::exit(1);
  if (!(*pub)->WaitForMatch(1, 10 * kNsPerSecond) || !(*sub)->WaitForMatch(1, 10 * kNsPerSecond)) {
    std::fprintf(stderr, "%s: writer and reader did not match within 10 s\n", ModeName(mode));
    return Result{};
  }

  auto copy_sample = std::make_unique<T>();
  Result r;
  for (int i = 1; i <= samples; ++i) {
    if (mode == Mode::kZeroCopy && kIsImage<T>) {
      auto loan = (*pub)->Borrow();
      if (!loan) continue;
      (*loan)->header().seq() = static_cast<std::uint64_t>(i);
      (*loan)->header().stamp_ns() = MonotonicNowNs();
      (void)(*pub)->Publish(std::move(*loan));
    } else {
      copy_sample->header().seq() = static_cast<std::uint64_t>(i);
      copy_sample->header().stamp_ns() = MonotonicNowNs();
      (void)(*pub)->Publish(*copy_sample);
    }
    ++r.sent;
    // One sample in flight at a time: measures latency, not queueing. Give up on a lost one.
    std::unique_lock<std::mutex> lock(mutex);
    cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return last_seq >= static_cast<std::uint64_t>(i); });
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  std::lock_guard<std::mutex> lock(mutex);
  r.received = static_cast<int>(latencies_us.size());
  if (!latencies_us.empty()) {
    std::sort(latencies_us.begin(), latencies_us.end());
    r.p50_us = latencies_us[latencies_us.size() / 2];
    r.p99_us = latencies_us[std::min(latencies_us.size() - 1, latencies_us.size() * 99 / 100)];
  }
  return r;
}

template <typename T>
void Row(const char* payload, int samples, int* domain) {
  Result base{};
  for (Mode m : {Mode::kShmCopy, Mode::kZeroCopy, Mode::kUdpLoopback}) {
    if (m == Mode::kZeroCopy && !kIsImage<T>) {
      std::printf("| %-26s | %-15s | %9s | %9s | %8s | %8s | %9s |\n", payload, ModeName(m), "-", "-", "-", "-", "n/a");
      continue;
    }
    const Result r = Measure<T>(m, samples, (*domain)++);
    if (m == Mode::kShmCopy) base = r;
    std::printf("| %-26s | %-15s | %9.1f | %9.1f | %8.2f | %8.2f | %4d/%-4d |\n", payload, ModeName(m), r.p50_us, r.p99_us,
                base.p50_us > 0 ? r.p50_us / base.p50_us : 0.0, base.p99_us > 0 ? r.p99_us / base.p99_us : 0.0,
                r.received, r.sent);
    std::fflush(stdout);
  }
}

}  // namespace
}  // namespace hpt

int main(int argc, char** argv) {
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  const int samples = argc > 1 ? std::atoi(argv[1]) : 500;
  int domain = 150;
  std::printf("One-way latency, %d samples per case, one sample in flight (us; ratio to SHM copy)\n\n", samples);
  std::printf("| %-26s | %-15s | %9s | %9s | %8s | %8s | %9s |\n", "payload", "transport", "p50 us", "p99 us", "p50 x", "p99 x", "recv/sent");
  std::printf("|%s|%s|%s|%s|%s|%s|%s|\n", std::string(28, '-').c_str(), std::string(17, '-').c_str(), std::string(11, '-').c_str(),
              std::string(11, '-').c_str(), std::string(10, '-').c_str(), std::string(10, '-').c_str(), std::string(11, '-').c_str());
  hpt::Row<hpt::msg::RobotState>("robot state (~100 B)", samples, &domain);
  hpt::Row<hpt::msg::ComplexImageVga>("image 640x480 (300 KiB)", samples, &domain);
  hpt::Row<hpt::msg::ComplexImageSxga>("image 1280x1024 (1.25 MiB)", samples, &domain);
  return 0;
}
