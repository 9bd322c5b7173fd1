// Round-trip latency of a small message, plain vs DDS Security, on the `loopback` profile, in
// one run on this machine. A client writes a flange screw (hpt/robot/screw); a server answers
// each with a robot state (hpt/robot/state) carrying the screw's stamp; the client's handler
// takes the round trip on one monotonic clock. One message in flight at a time. Secured: the
// keystore of tools/hpt_keys (governance: discovery, liveliness, RTPS messages, metadata and
// data all AES-GCM encrypted), made in a temporary folder and removed afterwards.
// Usage: hpt_secure_round_trip_bench [samples] [path/to/tools/hpt_keys]
//   (the tool defaults to $HPT_SOURCE_DIR/tools/hpt_keys, else ./tools/hpt_keys)
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hpt/framework/domain_lease.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"

namespace hpt {
namespace {

namespace fs = std::filesystem;

struct Result {
  double p50_us = 0, p99_us = 0;
  int received = 0, sent = 0;
};

framework::ParticipantConfig Config(const std::string& name, int domain, const std::string& keystore) {
  framework::ParticipantConfig c;
  c.domain_id = domain;
  c.name = name;
  c.transport = framework::TransportProfile::kLoopback;
  c.intraprocess = false;
  c.security = framework::SecurityConfig::FromKeystore(keystore, name);
  return c;
}

Result Measure(int samples, int domain, const std::string& keystore) {
  auto client = framework::Participant::Create(Config("hpt_client", domain, keystore));
  auto server = framework::Participant::Create(Config("hpt_server", domain, keystore));
  if (!client || !server) {
    std::fprintf(stderr, "participant: %s\n", (!client ? client.error() : server.error()).ToString().c_str());
    std::exit(1);
  }
  std::unique_ptr<framework::Publisher<msg::RobotState>> answer;
  std::mutex answer_mutex;
  auto screw_sub = (*server)->CreateSubscriber<msg::FlangeScrew>(
      framework::topics::kFlangeScrew, [&](const msg::FlangeScrew& s, const framework::SampleMeta&) {
        msg::RobotState state;
        state.header() = s.header();
        std::lock_guard<std::mutex> lock(answer_mutex);
        if (answer) (void)answer->Publish(state);
      });
  auto state_pub = (*server)->CreatePublisher<msg::RobotState>(framework::topics::kRobotState);

  std::mutex mutex;
  std::condition_variable cv;
  std::vector<double> rtt_us;
  std::uint64_t last_seq = 0;
  auto state_sub = (*client)->CreateSubscriber<msg::RobotState>(
      framework::topics::kRobotState, [&](const msg::RobotState& s, const framework::SampleMeta&) {
        const TimeNs now = MonotonicNowNs();
        std::lock_guard<std::mutex> lock(mutex);
        rtt_us.push_back(static_cast<double>(now - s.header().stamp_ns()) * 1e-3);
        last_seq = s.header().seq();
        cv.notify_all();
      });
  auto screw_pub = (*client)->CreatePublisher<msg::FlangeScrew>(framework::topics::kFlangeScrew);
  if (!screw_sub || !state_pub || !state_sub || !screw_pub) {
    std::fprintf(stderr, "an endpoint was refused\n");
    std::exit(1);
  }
  {
    std::lock_guard<std::mutex> lock(answer_mutex);
    answer = std::move(*state_pub);
  }
  const TimeNs match_timeout = 10 * kNsPerSecond;
  if (!(*screw_pub)->WaitForMatch(1, match_timeout) || !answer->WaitForMatch(1, match_timeout) ||
      !(*state_sub)->WaitForMatch(1, match_timeout)) {
    std::fprintf(stderr, "writers and readers did not match within 10 s\n");
    std::exit(1);
  }
  Result r;
  msg::FlangeScrew screw;
  for (int i = 1; i <= samples; ++i) {
    screw.header().seq() = static_cast<std::uint64_t>(i);
    screw.header().stamp_ns() = MonotonicNowNs();
    (void)(*screw_pub)->Publish(screw);
    ++r.sent;
    std::unique_lock<std::mutex> lock(mutex);
    cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return last_seq >= static_cast<std::uint64_t>(i); });
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  {
    std::lock_guard<std::mutex> lock(answer_mutex);
    answer.reset();
  }
  std::lock_guard<std::mutex> lock(mutex);
  r.received = static_cast<int>(rtt_us.size());
  if (!rtt_us.empty()) {
    std::sort(rtt_us.begin(), rtt_us.end());
    r.p50_us = rtt_us[rtt_us.size() / 2];
    r.p99_us = rtt_us[std::min(rtt_us.size() - 1, rtt_us.size() * 99 / 100)];
  }
  return r;
}

bool Run(const std::string& command) {
  if (std::system(command.c_str()) == 0) return true;
  std::fprintf(stderr, "failed: %s\n", command.c_str());
  return false;
}

}  // namespace
}  // namespace hpt

int main(int argc, char** argv) {
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  const int samples = argc > 1 ? std::atoi(argv[1]) : 1000;
  std::string tool = argc > 2 ? argv[2] : "";
  if (tool.empty()) {
    const char* source = std::getenv("HPT_SOURCE_DIR");
    tool = std::string(source != nullptr ? source : ".") + "/tools/hpt_keys";
  }
  const auto dir = hpt::fs::temp_directory_path() / ("hpt_secure_bench." + std::to_string(getpid()));
  const std::string keystore = (dir / "keystore").string();
  const std::string quiet = " >/dev/null";
  if (!hpt::Run(tool + " create-keystore " + keystore + quiet) ||
      !hpt::Run(tool + " create-enclave " + keystore + " hpt_client client" + quiet) ||
      !hpt::Run(tool + " create-enclave " + keystore + " hpt_server server" + quiet)) {
    hpt::fs::remove_all(dir);
    return 1;
  }
  const int domain =
      hpt::framework::LeaseDomainOrPreferred({160, 40, 160 + static_cast<int>(getpid() % 40)}, "secure_round_trip_bench");
  std::printf("Round trip screw -> robot state on loopback, %d samples per case, one in flight (us)\n\n", samples);
  std::printf("| %-8s | %9s | %9s | %9s |\n", "case", "p50 us", "p99 us", "recv/sent");
  std::printf("|----------|-----------|-----------|-----------|\n");
  const hpt::Result plain = hpt::Measure(samples, domain, "");
  std::printf("| %-8s | %9.1f | %9.1f | %4d/%-4d |\n", "plain", plain.p50_us, plain.p99_us, plain.received, plain.sent);
  std::fflush(stdout);
  const hpt::Result secured = hpt::Measure(samples, domain, keystore);
  std::printf("| %-8s | %9.1f | %9.1f | %4d/%-4d |\n", "secured", secured.p50_us, secured.p99_us, secured.received,
              secured.sent);
  if (plain.p50_us > 0 && plain.p99_us > 0) {
    std::printf("\nsecured / plain: p50 x%.2f, p99 x%.2f\n", secured.p50_us / plain.p50_us, secured.p99_us / plain.p99_us);
  }
  hpt::fs::remove_all(dir);
  return 0;
}
