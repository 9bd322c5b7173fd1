// hpt_link_fault as a process in a wire namespace between two host namespaces:
//
//   host a (10.77.0.1/24) if_a <-veth-> if_w0 [wire: hpt_link_fault] if_w1 <-veth-> if_b (10.77.0.2/24) host b
//
// Each test builds its own three namespaces and two veth pairs (names carry the pid), sends UDP
// datagrams with sequence numbers from sockets opened inside the host namespaces (a thread that
// joins the namespace opens the socket, which stays in it), and deletes everything on the way out,
// failures included. Everything lives inside the namespaces: no interface is created in the
// test's own namespace, the hosts route 10.77.0.0/24 only, and nothing else is addressed. IPv6 is
// off and the neighbours are static, so the datagrams are the only frames on the wire and the
// forwarder's counters can be compared with what the sockets saw. Assertions on time are lower
// bounds only (a frame cannot arrive before the faults allow it), never upper ones.
// Root and `ip netns` are needed; without them the tests skip.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::AppPath;
using testing::Process;
using testing::ProcessResult;
using testing::RunProcess;

constexpr const char* kAddressA = "10.77.0.1";
constexpr const char* kAddressB = "10.77.0.2";
constexpr uint16_t kPort = 47700;
constexpr uint32_t kMagic = 0x48504c46;  // "HPLF"
constexpr int kReceiveBufferBytes = 8 * 1024 * 1024;
// The frame of a UDP datagram on the wire: Ethernet 14 + IPv4 20 + UDP 8 bytes of headers.
constexpr std::size_t kFrameOverheadBytes = 42;
// A binomial count is asserted within this many standard deviations of its mean.
constexpr double kSigmas = 5.0;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string FindIp() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (::access(p, X_OK) == 0) return p;
  }
  return {};
}

std::map<std::string, double> ParseStatsJson(const std::string& text) {
  std::map<std::string, double> out;
  static const std::regex kField("\"([a-z_.]+)\": (-?[0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), kField); it != std::sregex_iterator(); ++it) {
    out[(*it)[1].str()] = std::stod((*it)[2].str());
  }
  return out;
}

// One datagram's payload: who sent it when, padded to the datagram's size.
struct Payload {
  uint32_t magic;
  uint32_t seq;
  int64_t send_ns;  // CLOCK_MONOTONIC, the same clock in every namespace
};

struct Received {
  uint32_t seq = 0;
  int64_t send_ns = 0;
  int64_t receive_ns = 0;
  std::size_t bytes = 0;
};

// A UDP socket opened inside network namespace `ns` and bound to address:port. The socket stays
// in that namespace whichever thread uses it. -1 with `error` set on failure.
int UdpSocketIn(const std::string& ns, const char* address, uint16_t port, std::string* error) {
  int result = -1;
  std::thread joiner([&] {
    const int ns_fd = ::open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
    if (ns_fd < 0 || ::setns(ns_fd, CLONE_NEWNET) != 0) {
      *error = "join namespace " + ns + ": " + std::strerror(errno);
      if (ns_fd >= 0) ::close(ns_fd);
      return;
    }
    ::close(ns_fd);
    const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    ::inet_pton(AF_INET, address, &a.sin_addr);
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &kReceiveBufferBytes, sizeof kReceiveBufferBytes);
    if (fd < 0 || ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      *error = std::string("UDP socket on ") + address + " in " + ns + ": " + std::strerror(errno);
      if (fd >= 0) ::close(fd);
      return;
    }
    result = fd;
  });
  joiner.join();
  return result;
}

// Writes `value` to a /proc/sys file as seen from namespace `ns` (the net sysctls follow the
// namespace of the thread that opens them).
bool WriteSysctlIn(const std::string& ns, const std::string& path, const std::string& value) {
  bool ok = false;
  std::thread joiner([&] {
    const int ns_fd = ::open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
    if (ns_fd < 0) return;
    const bool joined = ::setns(ns_fd, CLONE_NEWNET) == 0;
    ::close(ns_fd);
    if (!joined) return;
    std::ofstream out(path);
    out << value;
    out.close();
    ok = static_cast<bool>(out);
  });
  joiner.join();
  return ok;
}

// Sends one datagram to address:kPort; returns its send time (CLOCK_MONOTONIC, ns).
int64_t SendTo(int fd, const char* address, uint32_t seq, std::size_t payload_bytes) {
  std::vector<uint8_t> buffer(std::max(payload_bytes, sizeof(Payload)), 0);
  const Payload p{kMagic, seq, NowNs()};
  std::memcpy(buffer.data(), &p, sizeof p);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(kPort);
  ::inet_pton(AF_INET, address, &to.sin_addr);
  ::sendto(fd, buffer.data(), buffer.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  return p.send_ns;
}

// Sends `count` datagrams 0..count-1 of `payload_bytes`, one every `spacing` (at least).
void SendSequence(int fd, const char* address, int count, std::size_t payload_bytes,
                  std::chrono::microseconds spacing) {
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < count; ++i) {
    std::this_thread::sleep_until(next);
    SendTo(fd, address, static_cast<uint32_t>(i), payload_bytes);
    next += spacing;
  }
}

// Collects datagrams on `fd` in a thread until `max_count` arrived, or the sender said it is done
// and nothing came for `quiet` since then, or `deadline` passed.
class Receiver {
 public:
  Receiver(int fd, std::size_t max_count, milliseconds quiet = milliseconds(600))
      : fd_(fd), max_count_(max_count), quiet_(quiet), thread_([this] { Loop(); }) {}
  ~Receiver() {
    SenderDone();
    if (thread_.joinable()) thread_.join();
  }
  void SenderDone() {
    if (!sender_done_) done_ns_ = NowNs();
    sender_done_ = true;
  }
  std::vector<Received> Wait() {
    SenderDone();
    thread_.join();
    return received_;
  }

 private:
  void Loop() {
    const int64_t deadline_ns = NowNs() + 30'000'000'000;
    int64_t last_ns = 0;
    std::vector<uint8_t> buffer(65536);
    while (received_.size() < max_count_ && NowNs() < deadline_ns) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) > 0) {
        const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
        if (n >= static_cast<ssize_t>(sizeof(Payload))) {
          Payload payload;
          std::memcpy(&payload, buffer.data(), sizeof payload);
          if (payload.magic == kMagic) {
            last_ns = NowNs();
            received_.push_back({payload.seq, payload.send_ns, last_ns, static_cast<std::size_t>(n)});
          }
        }
        continue;
      }
      const int64_t quiet_ns = static_cast<int64_t>(quiet_.count()) * 1'000'000;
      if (sender_done_ && NowNs() - std::max(last_ns, done_ns_.load()) > quiet_ns) break;
    }
  }

  int fd_;
  std::size_t max_count_;
  milliseconds quiet_;
  std::atomic<bool> sender_done_{false};
  std::atomic<int64_t> done_ns_{0};
  std::vector<Received> received_;
  std::thread thread_;
};

// Datagrams that arrived after one with a higher sequence number.
int CountInversions(const std::vector<Received>& received) {
  int inversions = 0;
  int64_t highest = -1;
  for (const auto& r : received) {
    if (static_cast<int64_t>(r.seq) < highest) ++inversions;
    highest = std::max<int64_t>(highest, r.seq);
  }
  return inversions;
}

std::map<uint32_t, int> CountPerSeq(const std::vector<Received>& received) {
  std::map<uint32_t, int> n;
  for (const auto& r : received) ++n[r.seq];
  return n;
}

// The three namespaces and two veth pairs of one test, and the forwarder between them. The
// destructor stops the forwarder and deletes the namespaces (their veths go with them).
class WireTopology {
 public:
  // Builds the topology; nullptr with `why` set when it could not, and `skip` set when that is
  // because this machine cannot (not root, no ip, no `ip netns`) rather than a failure.
  static std::unique_ptr<WireTopology> Create(std::string* why, bool* skip) {
    *skip = true;
    if (::geteuid() != 0) {
      *why = "needs root (network namespaces, veth pairs, raw sockets)";
      return nullptr;
    }
    const std::string ip = FindIp();
    if (ip.empty()) {
      *why = "needs iproute2's ip (none in /usr/sbin, /sbin, /usr/bin, /bin)";
      return nullptr;
    }
    RemoveStaleNamespaces(ip);
    static int counter = 0;
    auto t = std::unique_ptr<WireTopology>(new WireTopology(ip, counter++));
    if (!t->Build(why, skip)) return nullptr;
    return t;
  }

  WireTopology(const WireTopology&) = delete;
  WireTopology& operator=(const WireTopology&) = delete;
  ~WireTopology() {
    for (int fd : sockets_) ::close(fd);
    StopForwarder();
    for (const auto& ns : {ns_a_, ns_w_, ns_b_}) RunProcess({ip_, "netns", "del", ns}, seconds(10));
  }

  // Starts hpt_link_fault in the wire namespace with `faults` and waits until its sockets are
  // bound (its stats file appears). Returns the forwarder's start on CLOCK_MONOTONIC, ns.
  int64_t StartForwarder(const std::vector<std::string>& faults) {
    StopForwarder();
    stats_file_ = testing::MakeTempDir() / ("stats." + std::to_string(forwarder_runs_++) + ".json");
    std::vector<std::string> argv{ip_, "netns", "exec", ns_w_, AppPath("link_fault"), "--a", if_w0_, "--b", if_w1_,
                                  "--seed", "7", "--stats-file", stats_file_.string(),
                                  // A backstop: a forwarder orphaned by a killed test ends by itself.
                                  "--duration-s", "120"};
    argv.insert(argv.end(), faults.begin(), faults.end());
    forwarder_.emplace(Process::Start(argv));
    const auto deadline = std::chrono::steady_clock::now() + seconds(20);
    while (!std::filesystem::exists(stats_file_) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(milliseconds(5));
    }
    if (!std::filesystem::exists(stats_file_)) {
      ADD_FAILURE() << "hpt_link_fault did not start: " << StopForwarder().output;
      return 0;
    }
    std::ifstream in(stats_file_);
    std::stringstream text;
    text << in.rdbuf();
    return static_cast<int64_t>(ParseStatsJson(text.str())["start_monotonic_ns"]);
  }

  // Stops the forwarder (SIGTERM) and returns how it ended; its stdout holds the counters.
  ProcessResult StopForwarder() {
    if (!forwarder_) return {};
    forwarder_->Signal(SIGTERM);
    ProcessResult r = forwarder_->Wait(seconds(20));
    forwarder_.reset();
    return r;
  }

  // Stops the forwarder and returns its final counters (a failure if it did not end cleanly).
  std::map<std::string, double> StopForwarderAndCount() {
    const ProcessResult r = StopForwarder();
    EXPECT_EQ(r.exit_code, 0) << r.output;
    auto stats = ParseStatsJson(r.output);
    EXPECT_EQ(stats["final"], 1.0) << r.output;
    return stats;
  }

  // A UDP socket on host a (10.77.0.1) or b (10.77.0.2), port kPort.
  int SocketA() { return Socket(ns_a_, kAddressA); }
  int SocketB() { return Socket(ns_b_, kAddressB); }

  std::string Ip(const std::vector<std::string>& args) {
    std::vector<std::string> argv{ip_};
    argv.insert(argv.end(), args.begin(), args.end());
    const ProcessResult r = RunProcess(argv, seconds(10));
    EXPECT_EQ(r.exit_code, 0) << "ip " << ::testing::PrintToString(args) << ": " << r.output;
    return r.output;
  }

  // Writes `frame` (a whole Ethernet frame) out of the wire's interface w0 (`side` 0, towards a)
  // or w1 (1, towards b) from a packet socket of the test's own, as the wire namespace's stack or
  // another program would. False with `error` set on failure.
  bool SendFrameOutOfWire(int side, const std::vector<uint8_t>& frame, std::string* error) {
    bool ok = false;
    const std::string interface = side == 0 ? if_w0_ : if_w1_;
    std::thread joiner([&] {
      const int ns_fd = ::open(("/run/netns/" + ns_w_).c_str(), O_RDONLY | O_CLOEXEC);
      if (ns_fd < 0 || ::setns(ns_fd, CLONE_NEWNET) != 0) {
        *error = "join " + ns_w_ + ": " + std::strerror(errno);
        if (ns_fd >= 0) ::close(ns_fd);
        return;
      }
      ::close(ns_fd);
      const int fd = ::socket(AF_PACKET, SOCK_RAW | SOCK_CLOEXEC, 0);
      sockaddr_ll to{};
      to.sll_family = AF_PACKET;
      to.sll_ifindex = static_cast<int>(::if_nametoindex(interface.c_str()));
      to.sll_halen = ETH_ALEN;
      std::memcpy(to.sll_addr, frame.data(), ETH_ALEN);
      ok = fd >= 0 && ::sendto(fd, frame.data(), frame.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) ==
                          static_cast<ssize_t>(frame.size());
      if (!ok) *error = "send on " + interface + ": " + std::strerror(errno);
      if (fd >= 0) ::close(fd);
    });
    joiner.join();
    return ok;
  }

  std::string MacOfB() { return MacOf(ns_b_, if_b_); }
  const std::string& ns_a() const { return ns_a_; }
  const std::string& ns_b() const { return ns_b_; }
  std::vector<std::string> namespaces() const { return {ns_a_, ns_w_, ns_b_}; }
  std::vector<std::string> interfaces() const { return {if_a_, if_w0_, if_w1_, if_b_}; }

 private:
  WireTopology(std::string ip, int index) : ip_(std::move(ip)) {
    const std::string id = std::to_string(::getpid()) + "-" + std::to_string(index);
    ns_a_ = "hpt-lf-" + id + "-a";
    ns_w_ = "hpt-lf-" + id + "-w";
    ns_b_ = "hpt-lf-" + id + "-b";
    // Interface names hold at most 15 characters: "lf" + pid (<= 7 digits) + index + 2.
    const std::string short_id = "lf" + std::to_string(::getpid()) + std::to_string(index % 10);
    if_a_ = short_id + "a";
    if_w0_ = short_id + "w0";
    if_w1_ = short_id + "w1";
    if_b_ = short_id + "b";
  }

  // Namespaces left by a test process that was killed (a timeout): this test's prefix, a dead pid.
  static void RemoveStaleNamespaces(const std::string& ip) {
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator("/run/netns", ec)) {
      const std::string name = entry.path().filename().string();
      static const std::regex kOurs("hpt-lf-([0-9]+)-[0-9]+-[awb]");
      std::smatch m;
      if (!std::regex_match(name, m, kOurs)) continue;
      const pid_t pid = static_cast<pid_t>(std::stol(m[1].str()));
      if (pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH) RunProcess({ip, "netns", "del", name}, seconds(10));
    }
  }

  bool Run(const std::vector<std::string>& args, std::string* why) {
    std::vector<std::string> argv{ip_};
    argv.insert(argv.end(), args.begin(), args.end());
    const ProcessResult r = RunProcess(argv, seconds(10));
    if (r.exit_code != 0) *why = "ip " + ::testing::PrintToString(args) + " failed: " + r.output;
    return r.exit_code == 0;
  }

  std::string MacOf(const std::string& ns, const std::string& interface) {
    const std::string out = Ip({"-n", ns, "-o", "link", "show", "dev", interface});
    std::smatch m;
    static const std::regex kMac("link/ether ([0-9a-f:]{17})");
    return std::regex_search(out, m, kMac) ? m[1].str() : std::string();
  }

  bool Build(std::string* why, bool* skip) {
    if (!Run({"netns", "add", ns_a_}, why)) {
      *why = "`ip netns add` is unavailable here: " + *why;
      return false;
    }
    *skip = false;  // from here on, a step that fails is a failure of the test
    for (const auto& ns : {ns_w_, ns_b_}) {
      if (!Run({"netns", "add", ns}, why)) return false;
    }
    // IPv6 off before the veths exist (they inherit "default"): no router solicitations, no DAD.
    for (const auto& ns : {ns_a_, ns_w_, ns_b_}) {
      WriteSysctlIn(ns, "/proc/sys/net/ipv6/conf/default/disable_ipv6", "1");
      WriteSysctlIn(ns, "/proc/sys/net/ipv6/conf/all/disable_ipv6", "1");
      if (!Run({"-n", ns, "link", "set", "lo", "up"}, why)) return false;
    }
    // The veths are created inside their namespaces: none ever exists in the test's own.
    if (!Run({"link", "add", if_a_, "netns", ns_a_, "type", "veth", "peer", "name", if_w0_, "netns", ns_w_}, why) ||
        !Run({"link", "add", if_b_, "netns", ns_b_, "type", "veth", "peer", "name", if_w1_, "netns", ns_w_}, why) ||
        !Run({"-n", ns_a_, "addr", "add", std::string(kAddressA) + "/24", "dev", if_a_}, why) ||
        !Run({"-n", ns_b_, "addr", "add", std::string(kAddressB) + "/24", "dev", if_b_}, why)) {
      return false;
    }
    for (const auto& [ns, interface] : std::vector<std::pair<std::string, std::string>>{
             {ns_a_, if_a_}, {ns_w_, if_w0_}, {ns_w_, if_w1_}, {ns_b_, if_b_}}) {
      if (!Run({"-n", ns, "link", "set", interface, "up"}, why)) return false;
    }
    // Static neighbours: no ARP on the wire, so the datagrams are the only frames it carries.
    const std::string mac_a = MacOf(ns_a_, if_a_);
    const std::string mac_b = MacOf(ns_b_, if_b_);
    if (mac_a.empty() || mac_b.empty()) {
      *why = "no MAC address on " + if_a_ + " or " + if_b_;
      return false;
    }
    return Run({"-n", ns_a_, "neigh", "replace", kAddressB, "lladdr", mac_b, "dev", if_a_, "nud", "permanent"}, why) &&
           Run({"-n", ns_b_, "neigh", "replace", kAddressA, "lladdr", mac_a, "dev", if_b_, "nud", "permanent"}, why);
  }

  int Socket(const std::string& ns, const char* address) {
    std::string error;
    const int fd = UdpSocketIn(ns, address, kPort, &error);
    EXPECT_GE(fd, 0) << error;
    if (fd >= 0) sockets_.push_back(fd);
    return fd;
  }

 private:
  std::string ip_;
  std::string ns_a_, ns_w_, ns_b_;
  std::string if_a_, if_w0_, if_w1_, if_b_;
  std::optional<Process> forwarder_;
  std::filesystem::path stats_file_;
  int forwarder_runs_ = 0;
  std::vector<int> sockets_;
};

// Declares `name`, a WireTopology; skips the test where this machine cannot build one, fails it
// where building failed.
#define HPT_TOPOLOGY_OR_SKIP(name)                                                  \
  std::string name##_why;                                                           \
  bool name##_skip = false;                                                         \
  auto name = WireTopology::Create(&name##_why, &name##_skip);                      \
  if (!name && name##_skip) GTEST_SKIP() << "link fault tests: " << name##_why;     \
  ASSERT_TRUE(name) << name##_why


constexpr std::size_t kSmallPayloadBytes = 64;

// Answers every datagram on `fd` with the same bytes, in a thread, until destroyed.
class Echo {
 public:
  explicit Echo(int fd) : fd_(fd), thread_([this] { Loop(); }) {}
  ~Echo() {
    stop_ = true;
    thread_.join();
  }

 private:
  void Loop() {
    std::vector<uint8_t> buffer(65536);
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      sockaddr_in from{};
      socklen_t length = sizeof from;
      const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT,
                                   reinterpret_cast<sockaddr*>(&from), &length);
      if (n > 0) {
        ::sendto(fd_, buffer.data(), static_cast<std::size_t>(n), 0, reinterpret_cast<const sockaddr*>(&from), length);
      }
    }
  }
  int fd_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Round trips a -> b -> a, ms, one at a time (each waits up to 5 s for its echo).
std::vector<double> RoundTripsMs(int fd_a, int count) {
  std::vector<double> rtts;
  std::vector<uint8_t> buffer(65536);
  for (int i = 0; i < count; ++i) {
    const int64_t sent_ns = SendTo(fd_a, kAddressB, static_cast<uint32_t>(i), kSmallPayloadBytes);
    const int64_t deadline_ns = sent_ns + 5'000'000'000;
    while (NowNs() < deadline_ns) {
      pollfd p{fd_a, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::recv(fd_a, buffer.data(), buffer.size(), MSG_DONTWAIT);
      Payload payload{};
      if (n >= static_cast<ssize_t>(sizeof payload)) std::memcpy(&payload, buffer.data(), sizeof payload);
      if (payload.magic == kMagic && payload.seq == static_cast<uint32_t>(i)) {
        rtts.push_back(static_cast<double>(NowNs() - sent_ns) / 1e6);
        break;
      }
    }
  }
  return rtts;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(LinkFaultSystemTest, EverythingLivesInsideTheNamespacesOnTenSeventySeven) {
  std::vector<std::string> namespaces;
  {
    HPT_TOPOLOGY_OR_SKIP(wire);
    namespaces = wire->namespaces();
    // No interface of the topology exists in this (the host's) namespace.
    for (const auto& name : wire->interfaces()) EXPECT_EQ(::if_nametoindex(name.c_str()), 0u) << name;
    // The hosts route 10.77.0.0/24 and nothing else: no default route, nowhere else to send.
    for (const auto& ns : {wire->ns_a(), wire->ns_b()}) {
      std::istringstream routes(wire->Ip({"-n", ns, "-4", "route", "show"}));
      int lines = 0;
      for (std::string line; std::getline(routes, line);) {
        ++lines;
        EXPECT_EQ(line.rfind("10.77.0.0/24 ", 0), 0u) << ns << ": " << line;
      }
      EXPECT_EQ(lines, 1) << ns;
      EXPECT_EQ(wire->Ip({"-n", ns, "-6", "addr", "show"}).find("inet6"), std::string::npos) << ns << ": IPv6 is on";
    }
    // The wire's interfaces have no address.
    for (const auto& interface : {wire->interfaces()[1], wire->interfaces()[2]}) {
      EXPECT_EQ(wire->Ip({"-n", wire->namespaces()[1], "addr", "show", "dev", interface}).find("inet"), std::string::npos)
          << interface;
    }
  }
  // Gone with the topology.
  for (const auto& ns : namespaces) EXPECT_FALSE(std::filesystem::exists("/run/netns/" + ns)) << ns;
}

TEST(LinkFaultSystemTest, WithoutFaultsEveryDatagramArrivesOnceAndInOrderBothWays) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  wire->StartForwarder({});
  constexpr int kDatagrams = 500;
  for (const auto& [from, to, to_address] : {std::tuple{a, b, kAddressB}, std::tuple{b, a, kAddressA}}) {
    Receiver receiver(to, kDatagrams);
    SendSequence(from, to_address, kDatagrams, kSmallPayloadBytes, std::chrono::microseconds(200));
    const auto received = receiver.Wait();
    ASSERT_EQ(received.size(), static_cast<std::size_t>(kDatagrams)) << "to " << to_address;
    for (int i = 0; i < kDatagrams; ++i) EXPECT_EQ(received[static_cast<std::size_t>(i)].seq, static_cast<uint32_t>(i));
  }
  auto stats = wire->StopForwarderAndCount();
  for (const char* direction : {"a_to_b.", "b_to_a."}) {
    const std::string d = direction;
    EXPECT_EQ(stats[d + "frames_in"], kDatagrams) << d;
    EXPECT_EQ(stats[d + "forwarded"], kDatagrams) << d;
    EXPECT_EQ(stats[d + "bytes_forwarded"], kDatagrams * (kSmallPayloadBytes + kFrameOverheadBytes)) << d;
    EXPECT_EQ(stats[d + "send_errors"], 0) << d;
  }
}

TEST(LinkFaultSystemTest, LossDeliversABinomialFraction) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  constexpr int kDatagrams = 2000;
  for (const double loss : {0.05, 0.2}) {
    wire->StartForwarder({"--a-to-b-only", "--loss", std::to_string(loss)});
    Receiver receiver(b, kDatagrams);
    SendSequence(a, kAddressB, kDatagrams, kSmallPayloadBytes, std::chrono::microseconds(100));
    const auto received = receiver.Wait();
    auto stats = wire->StopForwarderAndCount();
    const double fraction = static_cast<double>(received.size()) / kDatagrams;
    const double sigma = std::sqrt(loss * (1.0 - loss) / kDatagrams);
    EXPECT_NEAR(fraction, 1.0 - loss, kSigmas * sigma) << "loss " << loss;
    EXPECT_EQ(stats["a_to_b.frames_in"], kDatagrams);
    EXPECT_EQ(stats["a_to_b.dropped_loss"], static_cast<double>(kDatagrams - static_cast<int>(received.size())));
    EXPECT_EQ(CountPerSeq(received).size(), received.size()) << "a lossy link duplicated";
    EXPECT_EQ(CountInversions(received), 0);
    RecordProperty("delivered_fraction_at_loss_" + std::to_string(loss), std::to_string(fraction));
    std::printf("[ measured ] loss %.2f: %zu of %d delivered (%.4f)\n", loss, received.size(), kDatagrams, fraction);
  }
}

TEST(LinkFaultSystemTest, DuplicationDeliversSecondCopiesAtItsRate) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  constexpr int kDatagrams = 2000;
  constexpr double kDuplicate = 0.1;
  wire->StartForwarder({"--a-to-b-only", "--dup", "0.1"});
  Receiver receiver(b, 2 * kDatagrams);
  SendSequence(a, kAddressB, kDatagrams, kSmallPayloadBytes, std::chrono::microseconds(100));
  const auto received = receiver.Wait();
  auto stats = wire->StopForwarderAndCount();
  const auto per_seq = CountPerSeq(received);
  EXPECT_EQ(per_seq.size(), static_cast<std::size_t>(kDatagrams)) << "every datagram arrives at least once";
  int twice = 0;
  for (const auto& [seq, n] : per_seq) {
    EXPECT_LE(n, 2) << "seq " << seq;
    twice += n == 2 ? 1 : 0;
  }
  EXPECT_NEAR(twice, kDatagrams * kDuplicate, kSigmas * std::sqrt(kDatagrams * kDuplicate * (1 - kDuplicate)));
  EXPECT_EQ(stats["a_to_b.duplicated"], twice);
  EXPECT_EQ(stats["a_to_b.forwarded"], kDatagrams + twice);
  std::printf("[ measured ] dup 0.10: %d of %d datagrams arrived twice\n", twice, kDatagrams);
}

TEST(LinkFaultSystemTest, DelayGivesRoundTripsOfAtLeastTwiceIt) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  Echo echo(b);
  constexpr int kPings = 20;
  for (const double delay_ms : {2.0, 20.0}) {
    wire->StartForwarder({"--delay-ms", std::to_string(delay_ms)});
    const auto rtts = RoundTripsMs(a, kPings);
    ASSERT_EQ(rtts.size(), static_cast<std::size_t>(kPings)) << "echoes lost at delay " << delay_ms << " ms";
    for (const double rtt : rtts) EXPECT_GE(rtt, 2.0 * delay_ms) << "delay " << delay_ms << " ms";
    wire->StopForwarderAndCount();
    std::printf("[ measured ] delay %.0f ms each way: RTT min %.2f median %.2f max %.2f ms over %d pings\n", delay_ms,
                *std::min_element(rtts.begin(), rtts.end()), Median(rtts), *std::max_element(rtts.begin(), rtts.end()),
                kPings);
  }
}

TEST(LinkFaultSystemTest, ReorderingAppearsWhenAskedAndNeverWhenNot) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  constexpr int kDatagrams = 1000;
  struct Case {
    std::vector<std::string> faults;
    bool reorders;
  };
  const Case cases[] = {
      {{"--reorder", "0.1", "--reorder-hold-ms", "5"}, true},
      {{"--delay-ms", "5", "--jitter-ms", "3"}, false},  // jitter keeps the order by default
      {{"--delay-ms", "5", "--jitter-ms", "3", "--jitter-reorders"}, true},
  };
  for (const auto& c : cases) {
    wire->StartForwarder(c.faults);
    Receiver receiver(b, kDatagrams);
    SendSequence(a, kAddressB, kDatagrams, kSmallPayloadBytes, std::chrono::microseconds(500));
    const auto received = receiver.Wait();
    auto stats = wire->StopForwarderAndCount();
    const std::string label = ::testing::PrintToString(c.faults);
    EXPECT_EQ(received.size(), static_cast<std::size_t>(kDatagrams)) << label;
    EXPECT_EQ(CountPerSeq(received).size(), static_cast<std::size_t>(kDatagrams)) << label;
    const int inversions = CountInversions(received);
    if (c.reorders) {
      EXPECT_GT(inversions, 0) << label;
    } else {
      EXPECT_EQ(inversions, 0) << label;
      EXPECT_EQ(stats["a_to_b.reordered"], 0) << label;
    }
    std::printf("[ measured ] %s: %d of %d arrived after a later one\n", label.c_str(), inversions, kDatagrams);
  }
}

TEST(LinkFaultSystemTest, RateCapBoundsDeliveredBitsAndCountsQueueDrops) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  constexpr double kRateBps = 2e6;
  constexpr std::size_t kFrameBytes = 1000;  // 4 ms at 2 Mbit/s
  constexpr int kDatagrams = 500;            // one every 1 ms: 8 Mbit/s offered
  constexpr double kMargin = 0.01;
  wire->StartForwarder({"--a-to-b-only", "--rate-bps", "2000000", "--queue-frames", "20"});
  Receiver receiver(b, kDatagrams);
  const int64_t first_send_ns = NowNs();
  SendSequence(a, kAddressB, kDatagrams, kFrameBytes - kFrameOverheadBytes, std::chrono::microseconds(1000));
  const auto received = receiver.Wait();
  auto stats = wire->StopForwarderAndCount();
  ASSERT_GE(received.size(), 2u);
  // The k-th frame through the cap cannot finish before k serialisation times after the first
  // was sent: the bound holds however late the forwarder ran.
  const double delivered_bits = static_cast<double>(received.size() * kFrameBytes * 8);
  const double window_s = static_cast<double>(received.back().receive_ns - first_send_ns) / 1e9;
  EXPECT_LE(delivered_bits, kRateBps * window_s * (1.0 + kMargin));
  EXPECT_GT(stats["a_to_b.dropped_queue"], 0);
  EXPECT_EQ(stats["a_to_b.frames_in"], kDatagrams);
  EXPECT_EQ(stats["a_to_b.forwarded"] + stats["a_to_b.dropped_queue"], kDatagrams);
  EXPECT_EQ(stats["a_to_b.forwarded"], static_cast<double>(received.size()));
  const double receive_window_s = static_cast<double>(received.back().receive_ns - received.front().receive_ns) / 1e9;
  std::printf("[ measured ] cap 2 Mbit/s, 8 Mbit/s offered: %zu of %d delivered, %.3f Mbit/s between first and "
              "last arrival, %.0f dropped by the queue\n",
              received.size(), kDatagrams,
              static_cast<double>((received.size() - 1) * kFrameBytes * 8) / receive_window_s / 1e6,
              stats["a_to_b.dropped_queue"]);
}

TEST(LinkFaultSystemTest, OutageDropsEveryDatagramSentInsideItAndTrafficResumesAfter) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  constexpr double kStartMs = 600.0;
  constexpr double kEndMs = 1400.0;
  constexpr double kRunMs = 1800.0;
  // A datagram sent before the end may reach the forwarder after it when the machine is busy;
  // one sent at or after the start cannot reach it before.
  constexpr double kEndMarginMs = 150.0;
  const int64_t start_ns = wire->StartForwarder({"--a-to-b-only", "--outage", "600:800"});
  ASSERT_GT(start_ns, 0);
  Receiver receiver(b, 100000);
  std::vector<double> sent_ms;  // per seq, since the forwarder's start
  while (true) {
    const double t_ms = static_cast<double>(NowNs() - start_ns) / 1e6;
    if (t_ms >= kRunMs) break;
    sent_ms.push_back(static_cast<double>(SendTo(a, kAddressB, static_cast<uint32_t>(sent_ms.size()), kSmallPayloadBytes) - start_ns) / 1e6);
    std::this_thread::sleep_for(milliseconds(5));
  }
  const auto per_seq = CountPerSeq(receiver.Wait());
  auto stats = wire->StopForwarderAndCount();
  int before = 0;
  int inside = 0;
  int after = 0;
  for (std::size_t seq = 0; seq < sent_ms.size(); ++seq) {
    const bool arrived = per_seq.count(static_cast<uint32_t>(seq)) > 0;
    const double t = sent_ms[seq];
    if (t < kStartMs) {
      before += arrived ? 1 : 0;
    } else if (t < kEndMs - kEndMarginMs) {
      EXPECT_FALSE(arrived) << "seq " << seq << " sent at " << t << " ms, inside the outage";
      ++inside;
    } else if (t >= kEndMs) {
      EXPECT_TRUE(arrived) << "seq " << seq << " sent at " << t << " ms, after the outage";
      ++after;
    }
  }
  EXPECT_GT(before, 0) << "nothing arrived before the outage";
  EXPECT_GT(inside, 0);
  EXPECT_GT(after, 0);
  EXPECT_GE(stats["a_to_b.dropped_outage"], inside);
  std::printf("[ measured ] outage 600:800: %d delivered before, %d sent inside (none delivered), %d after (all "
              "delivered), %.0f dropped by the outage\n", before, inside, after, stats["a_to_b.dropped_outage"]);
}

TEST(LinkFaultSystemTest, DirectionDownForGoodDropsEverythingAfterItsStartAndLeavesTheOtherUp) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int a = wire->SocketA();
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  constexpr double kDownMs = 300.0;
  constexpr double kRunMs = 800.0;
  const int64_t start_ns = wire->StartForwarder({"--a-to-b-outage", "300:"});
  ASSERT_GT(start_ns, 0);
  Receiver at_b(b, 100000);
  Receiver at_a(a, 100000);
  std::vector<double> sent_ms;
  while (static_cast<double>(NowNs() - start_ns) / 1e6 < kRunMs) {
    const auto seq = static_cast<uint32_t>(sent_ms.size());
    sent_ms.push_back(static_cast<double>(SendTo(a, kAddressB, seq, kSmallPayloadBytes) - start_ns) / 1e6);
    SendTo(b, kAddressA, seq, kSmallPayloadBytes);
    std::this_thread::sleep_for(milliseconds(5));
  }
  const auto a_to_b = CountPerSeq(at_b.Wait());
  const auto b_to_a = CountPerSeq(at_a.Wait());
  wire->StopForwarderAndCount();
  int before = 0;
  for (std::size_t seq = 0; seq < sent_ms.size(); ++seq) {
    const bool arrived = a_to_b.count(static_cast<uint32_t>(seq)) > 0;
    if (sent_ms[seq] >= kDownMs) {
      EXPECT_FALSE(arrived) << "a->b seq " << seq << " sent at " << sent_ms[seq] << " ms";
    }
    before += sent_ms[seq] < kDownMs && arrived ? 1 : 0;
  }
  EXPECT_GT(before, 0);
  EXPECT_EQ(b_to_a.size(), sent_ms.size()) << "b->a must stay up";
}

// An Ethernet + IPv4 + UDP frame from 10.77.0.1:kPort to 10.77.0.2:kPort (destination MAC
// `mac_b`) carrying a Payload with `seq`; UDP checksum 0 (none, allowed on IPv4).
std::vector<uint8_t> UdpFrameToB(const std::string& mac_b, uint32_t seq) {
  std::vector<uint8_t> f(kFrameOverheadBytes + sizeof(Payload), 0);
  for (int i = 0; i < 6; ++i) f[static_cast<std::size_t>(i)] = static_cast<uint8_t>(std::stoul(mac_b.substr(static_cast<std::size_t>(3 * i), 2), nullptr, 16));
  const uint8_t source_mac[6] = {0x02, 0, 0, 0x77, 0, 0x01};  // locally administered
  std::memcpy(&f[6], source_mac, 6);
  f[12] = 0x08;  // IPv4
  uint8_t* ip = &f[14];
  const auto ip_bytes = static_cast<uint16_t>(20 + 8 + sizeof(Payload));
  ip[0] = 0x45;
  ip[2] = static_cast<uint8_t>(ip_bytes >> 8);
  ip[3] = static_cast<uint8_t>(ip_bytes);
  ip[8] = 64;  // TTL
  ip[9] = 17;  // UDP
  ::inet_pton(AF_INET, kAddressA, &ip[12]);
  ::inet_pton(AF_INET, kAddressB, &ip[16]);
  uint32_t sum = 0;
  for (int i = 0; i < 20; i += 2) sum += static_cast<uint32_t>(ip[i] << 8 | ip[i + 1]);
  while (sum >> 16) sum = (sum & 0xffff) + (sum >> 16);
  ip[10] = static_cast<uint8_t>(~sum >> 8);
  ip[11] = static_cast<uint8_t>(~sum);
  uint8_t* udp = ip + 20;
  const auto udp_bytes = static_cast<uint16_t>(8 + sizeof(Payload));
  udp[0] = udp[2] = static_cast<uint8_t>(kPort >> 8);
  udp[1] = udp[3] = static_cast<uint8_t>(kPort & 0xff);
  udp[4] = static_cast<uint8_t>(udp_bytes >> 8);
  udp[5] = static_cast<uint8_t>(udp_bytes);
  const Payload p{kMagic, seq, NowNs()};
  std::memcpy(udp + 8, &p, sizeof p);
  return f;
}

TEST(LinkFaultSystemTest, FramesSentOutOfTheWireItselfAreNeverForwarded) {
  HPT_TOPOLOGY_OR_SKIP(wire);
  const int b = wire->SocketB();
  ASSERT_GE(b, 0);
  wire->StartForwarder({});
  const std::string mac_b = wire->MacOfB();
  ASSERT_FALSE(mac_b.empty());
  constexpr uint32_t kDirect = 1;     // written out of w1: reaches b straight (a well-formed frame)
  constexpr uint32_t kTowardsA = 2;   // written out of w0: goes to a, and must not come back to b
  Receiver receiver(b, 2);
  std::string error;
  ASSERT_TRUE(wire->SendFrameOutOfWire(0, UdpFrameToB(mac_b, kTowardsA), &error)) << error;
  ASSERT_TRUE(wire->SendFrameOutOfWire(1, UdpFrameToB(mac_b, kDirect), &error)) << error;
  const auto per_seq = CountPerSeq(receiver.Wait());
  auto stats = wire->StopForwarderAndCount();
  EXPECT_EQ(per_seq.count(kDirect), 1u) << "the control frame did not reach b: the frame is malformed";
  EXPECT_EQ(per_seq.count(kTowardsA), 0u) << "a frame the wire sent towards a was forwarded to b";
  EXPECT_EQ(stats["a_to_b.frames_in"], 0);
  EXPECT_EQ(stats["b_to_a.frames_in"], 0);
}

TEST(LinkFaultSystemTest, BadOptionsExitTwoNamingTheOptionAndTheValue) {
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> named;
  };
  const Case cases[] = {
      {{"--a", "x0", "--b", "x1", "--loss", "1.5"}, {"--loss", "1.5"}},
      {{"--a", "x0", "--b", "x1", "--a-to-b-dup", "-0.1"}, {"--a-to-b-dup", "-0.1"}},
      {{"--a", "x0", "--b", "x1", "--delay-ms", "soon"}, {"--delay-ms", "soon"}},
      {{"--a", "x0", "--b", "x1", "--outage", "12x"}, {"--outage", "12x"}},
      {{"--a", "x0", "--b", "x1", "--b-to-a-outage", "100:0"}, {"--b-to-a-outage", "100:0"}},
      {{"--a", "x0", "--b", "x1", "--jitter-distribution", "gauss"}, {"--jitter-distribution", "gauss"}},
      {{"--a", "x0", "--b", "x1", "--a-to-b-only", "--b-to-a-only"}, {"--a-to-b-only", "--b-to-a-only"}},
      {{"--b", "x1"}, {"--a"}},
      {{"--a", "hptnosuch0", "--b", "hptnosuch1"}, {"interface hptnosuch0 does not exist"}},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv{AppPath("link_fault")};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const ProcessResult r = RunProcess(argv, seconds(30));
    EXPECT_EQ(r.exit_code, 2) << ::testing::PrintToString(c.args) << ": " << r.output;
    for (const auto& word : c.named) {
      EXPECT_NE(r.output.find(word), std::string::npos) << ::testing::PrintToString(c.args) << ": " << r.output;
    }
  }
}

}  // namespace
}  // namespace hpt
