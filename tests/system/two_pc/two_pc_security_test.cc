// DDS Security on two PCs, as root in network namespaces (without root or `ip netns` those
// tests say why and skip).
//
// The secured split session: hpt_demo --two-pc (secured by default: a keystore of its own, one
// enclave per participant) teaches a short path as accurately as the one-host run, deletes its
// namespaces, and its server PC sends and receives only 10.77.0.0/24 (an AF_PACKET capture of
// every interface of the server namespace during the session).
//
// Intruders: three namespaces of this test, "hpt-sec-<pid>-client" (10.77.0.1),
// "-server" (10.77.0.2) and "-intruder" (10.77.0.3). The server namespace holds a bridge with
// the server's address; a veth pair joins each of the other two to it (the bridge's ports), so
// the intruder reaches the server as a third PC on the same LAN segment would (no multicast
// snooping, no IPv6: the kernel itself sends nothing but ARP there). The server PC runs
// the emulated PUMA (its true flange pose printed every second) and the secured adapter; on the
// same DDS domain, the intruder publishes screws and set points at the adapter (intruder_main.cc)
//   1. with no certificate (a plain participant),
//   2. with a certificate of another CA (a keystore of its own),
//   3. with a valid identity of the project's CA whose permissions lack the screw topic (a
//      `viewer`): its own Fast DDS refuses the writer; and the same identity with permissions it
//      made itself (signed by its own CA) that grant the screws.
// For each the emulator's flange pose after the burst equals the pose before it, the intruder's
// screw writer matched no reader, and the adapter logs the refused participant by name. The
// control, the project's client identity on the client PC, moves the arm with the same burst.
// Afterwards only lo and the test's links exist in the namespaces and only they sent packets
// (`ip -s link`), every IPv4 packet the server namespace saw lay inside 10.77.0.0/24 (no
// multicast, no broadcast, no other address), and the namespaces are gone.
//
// Without root, on 127.0.0.1: a secured participant reports each refused participant (plain,
// another CA, permissions of another CA) once and by name, and not the project's client.
//
// Without root: config/two_pc/server.yaml and client.yaml (secured, keystore /etc/hpt/keystore)
// on a machine without that keystore are refused by the apps, naming the file, the field and
// the path; hpt_demo --two-pc --discovery server asks for --insecure.
//
// Waits are on conditions with timeouts (a log line appears, a pose line is printed after a
// burst); nothing is timed.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <netinet/ip.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"
#include "hpt/testing/env.h"
#include "hpt/testing/netns.h"
#include "hpt/testing/process.h"

#ifndef HPT_INTRUDER_PATH
#error "HPT_INTRUDER_PATH must name the intruder program"
#endif

namespace hpt {
namespace {

namespace fs = std::filesystem;
using std::chrono::seconds;
using testing::AppPath;
using testing::FindIp;
using testing::RunProcess;

constexpr double kTargetMaeMm = 0.1;
constexpr double kTargetMaxEMm = 0.5;
constexpr const char* kLengthMm = "40";

std::string CannotSplit() { return testing::CannotMakeNamespaces("network namespaces, veth pairs, a bridge"); }

#define HPT_SPLIT_OR_SKIP()                                        \
  if (const std::string why = CannotSplit(); !why.empty()) {       \
    GTEST_SKIP() << "two-PC security tests: " << why;              \
  }

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Polls `done` every 20 ms until it holds or `timeout` passes.
bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// Counts the IPv4 packets of every interface of a network namespace (an AF_PACKET socket made
// inside it) and keeps those whose source or destination is outside 10.77.0.0/24, or is its
// network or broadcast address, or multicast.
class NamespaceCapture {
 public:
  // nullptr with `why` set when the socket cannot be made in `ns`.
  static std::unique_ptr<NamespaceCapture> Open(const std::string& ns, std::string* why) {
    const int home = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
    const int target = open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
    int fd = -1;
    if (home >= 0 && target >= 0 && setns(target, CLONE_NEWNET) == 0) {
      fd = socket(AF_PACKET, SOCK_DGRAM | SOCK_CLOEXEC, htons(ETH_P_ALL));
      if (fd < 0) *why = std::string("AF_PACKET socket in ") + ns + ": " + std::strerror(errno);
      if (setns(home, CLONE_NEWNET) != 0) *why = std::string("cannot return to the test's namespace: ") + std::strerror(errno);
    } else {
      *why = "cannot join " + ns + ": " + std::strerror(errno);
    }
    if (home >= 0) close(home);
    if (target >= 0) close(target);
    if (fd < 0) return nullptr;
    timeval timeout{0, 100000};
    const int buffer = 8 << 20;
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof(buffer));
    return std::unique_ptr<NamespaceCapture>(new NamespaceCapture(fd));
  }
  ~NamespaceCapture() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  long ipv4_packets() const { return ipv4_.load(); }
  std::vector<std::string> violations() {
    std::lock_guard<std::mutex> lock(mutex_);
    return violations_;
  }

 private:
  explicit NamespaceCapture(int fd) : fd_(fd), thread_([this] { Run(); }) {}

  static bool Inside(std::uint32_t a) {  // host order
    return (a & 0xffffff00u) == 0x0a4d0000u && (a & 0xffu) != 0 && (a & 0xffu) != 255;
  }

  void Run() {
    std::vector<std::uint8_t> buf(65536);
    while (!stop_) {
      sockaddr_ll from{};
      socklen_t len = sizeof(from);
      const ssize_t n = recvfrom(fd_, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n < static_cast<ssize_t>(sizeof(iphdr)) || ntohs(from.sll_protocol) != ETH_P_IP) continue;
      iphdr h;
      std::memcpy(&h, buf.data(), sizeof(h));
      ++ipv4_;
      const std::uint32_t src = ntohl(h.saddr), dst = ntohl(h.daddr);
      if (Inside(src) && Inside(dst)) continue;
      char s[INET_ADDRSTRLEN], d[INET_ADDRSTRLEN];
      inet_ntop(AF_INET, &h.saddr, s, sizeof(s));
      inet_ntop(AF_INET, &h.daddr, d, sizeof(d));
      std::lock_guard<std::mutex> lock(mutex_);
      if (violations_.size() < 20) violations_.push_back(std::string(s) + " -> " + d);
    }
  }

  int fd_;
  std::atomic<bool> stop_{false};
  std::atomic<long> ipv4_{0};
  std::mutex mutex_;
  std::vector<std::string> violations_;
  std::thread thread_;
};

// Every interface of `ns` (`ip -s link`): name -> packets sent.
std::map<std::string, long long> TxPackets(const std::string& ns) {
  const auto r = RunProcess({FindIp(), "-j", "-s", "-n", ns, "link", "show"}, seconds(10));
  std::map<std::string, long long> out;
  static const std::regex kIf("\"ifname\":\"([^\"]+)\"");
  static const std::regex kTx("\"tx\":\\{\"bytes\":[0-9]+,\"packets\":([0-9]+)");
  // One JSON object per interface: split at each "ifname".
  std::vector<std::pair<std::size_t, std::string>> names;
  for (auto it = std::sregex_iterator(r.output.begin(), r.output.end(), kIf); it != std::sregex_iterator(); ++it) {
    names.emplace_back(static_cast<std::size_t>(it->position()), (*it)[1].str());
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::size_t end = i + 1 < names.size() ? names[i + 1].first : r.output.size();
    const std::string part = r.output.substr(names[i].first, end - names[i].first);
    std::smatch m;
    out[names[i].second] = std::regex_search(part, m, kTx) ? std::stoll(m[1].str()) : -1;
  }
  return out;
}

// The test's three namespaces and links (see the header); the destructor deletes them.
class ThreePcs {
 public:
  ThreePcs() : ip_(FindIp()) {
    const std::string pid = std::to_string(getpid());
    client_ = "hpt-sec-" + pid + "-client";
    server_ = "hpt-sec-" + pid + "-server";
    intruder_ = "hpt-sec-" + pid + "-intruder";
    bridge_ = "hs" + pid + "br";
    client_link_ = "hs" + pid + "c";
    client_port_ = "hs" + pid + "cp";
    intruder_link_ = "hs" + pid + "i";
    intruder_port_ = "hs" + pid + "ip";
  }
  ~ThreePcs() {
    for (const auto& ns : created_) RunProcess({ip_, "netns", "del", ns}, seconds(10));
  }
  ThreePcs(const ThreePcs&) = delete;
  ThreePcs& operator=(const ThreePcs&) = delete;

  ::testing::AssertionResult Build() {
    for (const auto& ns : {client_, server_, intruder_}) {
      if (auto r = Ip({"netns", "add", ns}); !r) return r;
      created_.push_back(ns);
      // No IPv6 (its link-local router solicitations would be traffic of no DDS use).
      if (auto r = Run({ip_, "netns", "exec", ns, "sysctl", "-q", "-w", "net.ipv6.conf.all.disable_ipv6=1"}); !r) return r;
      if (auto r = Run({ip_, "netns", "exec", ns, "sysctl", "-q", "-w", "net.ipv6.conf.default.disable_ipv6=1"}); !r) return r;
    }
    const std::vector<std::vector<std::string>> steps{
        // Without multicast snooping: a snooping bridge joins 224.0.0.106 (multicast router
        // discovery) and reports it, the only multicast the kernel itself would send here.
        {"-n", server_, "link", "add", bridge_, "type", "bridge", "mcast_snooping", "0"},
        {"link", "add", client_link_, "netns", client_, "type", "veth", "peer", "name", client_port_, "netns", server_},
        {"link", "add", intruder_link_, "netns", intruder_, "type", "veth", "peer", "name", intruder_port_, "netns", server_},
        {"-n", server_, "link", "set", client_port_, "master", bridge_},
        {"-n", server_, "link", "set", intruder_port_, "master", bridge_},
        {"-n", server_, "addr", "add", "10.77.0.2/24", "dev", bridge_},
        {"-n", client_, "addr", "add", "10.77.0.1/24", "dev", client_link_},
        {"-n", intruder_, "addr", "add", "10.77.0.3/24", "dev", intruder_link_},
        {"-n", client_, "link", "set", "lo", "up"},
        {"-n", server_, "link", "set", "lo", "up"},
        {"-n", intruder_, "link", "set", "lo", "up"},
        {"-n", server_, "link", "set", bridge_, "up"},
        {"-n", server_, "link", "set", client_port_, "up"},
        {"-n", server_, "link", "set", intruder_port_, "up"},
        {"-n", client_, "link", "set", client_link_, "up"},
        {"-n", intruder_, "link", "set", intruder_link_, "up"},
    };
    for (const auto& s : steps) {
      if (auto r = Ip(s); !r) return r;
    }
    // Until both ends are up (carrier) their addresses are not offered to programs.
    const bool up = WaitUntil(
        [&] {
          for (const auto& [ns, dev] : {std::pair{client_, client_link_}, std::pair{intruder_, intruder_link_},
                                        std::pair{server_, bridge_}}) {
            const auto r = RunProcess({ip_, "-j", "-n", ns, "link", "show", "dev", dev}, seconds(10));
            if (r.output.find("\"operstate\":\"UP\"") == std::string::npos) return false;
          }
          return true;
        },
        std::chrono::milliseconds(15000));
    if (!up) return ::testing::AssertionFailure() << "the links did not come up within 15 s";
    return ::testing::AssertionSuccess();
  }

  // The interfaces each namespace may have.
  std::map<std::string, std::set<std::string>> Links() const {
    return {{client_, {"lo", client_link_}},
            {server_, {"lo", bridge_, client_port_, intruder_port_}},
            {intruder_, {"lo", intruder_link_}}};
  }
  std::vector<std::string> LinkNames() const {
    return {bridge_, client_link_, client_port_, intruder_link_, intruder_port_};
  }

  const std::string& ip() const { return ip_; }
  const std::string& client() const { return client_; }
  const std::string& server() const { return server_; }
  const std::string& intruder() const { return intruder_; }
  std::vector<std::string> names() const { return {client_, server_, intruder_}; }

 private:
  ::testing::AssertionResult Run(const std::vector<std::string>& argv) {
    const auto r = RunProcess(argv, seconds(10));
    if (r.exit_code == 0) return ::testing::AssertionSuccess();
    std::string cmd;
    for (const auto& a : argv) cmd += " " + a;
    return ::testing::AssertionFailure() << cmd << " failed (" << r.exit_code << "): " << r.output;
  }
  ::testing::AssertionResult Ip(const std::vector<std::string>& args) {
    std::vector<std::string> argv{ip_};
    argv.insert(argv.end(), args.begin(), args.end());
    return Run(argv);
  }

  std::string ip_;
  std::string client_, server_, intruder_, bridge_, client_link_, client_port_, intruder_link_, intruder_port_;
  std::vector<std::string> created_;
};

// Runs tools/hpt_keys; fails the test (with its output) unless it exits 0.
void Keys(const std::vector<std::string>& args) {
  std::vector<std::string> argv{(testing::SourceDir() / "tools" / "hpt_keys").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  const auto r = RunProcess(argv, seconds(60));
  ASSERT_EQ(r.exit_code, 0) << "hpt_keys " << args[0] << ":\n" << r.output;
}

// The project's keystore `ks` (server, client and a viewer) and a foreign one of another CA
// (`intruder_foreign`, and `intruder_viewer` with permissions of its own making).
void MakeKeystores(const std::string& ks, const std::string& foreign) {
  Keys({"create-keystore", ks});
  Keys({"create-keystore", foreign});
  Keys({"create-enclave", ks, "hpt_server", "server"});
  Keys({"create-enclave", ks, "hpt_client", "client"});
  Keys({"create-enclave", ks, "intruder_viewer", "viewer"});
  Keys({"create-enclave", foreign, "intruder_foreign", "client"});
  Keys({"create-enclave", foreign, "intruder_viewer", "client"});
}

std::string WriteFile(const fs::path& path, const std::string& body) {
  std::ofstream(path) << body;
  return path.string();
}

// A participant file on the lan profile of `own` on `domain`; peers: itself and the server (the
// server: itself and the client, as config/two_pc/server.yaml; it does not list the intruder).
std::string LanParticipant(const fs::path& dir, const std::string& name, int domain, const std::string& own,
                           const std::string& security) {
  const std::string other = own == "10.77.0.2" ? "10.77.0.1" : "10.77.0.2";
  std::string body = "domain_id: " + std::to_string(domain) + "\nname: " + name +
                     "\ntransport: lan\nlan: {interfaces: [" + own + "], peers: [" + own + ", " + other + "]}\n" + security;
  return WriteFile(dir / (name + ".yaml"), body);
}

// A child whose output goes to a file that the test reads while it runs.
struct Logged {
  testing::Process process;
  fs::path log;
};
Logged StartLogged(const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<std::string> sh{"/bin/sh", "-c", "exec \"$0\" \"$@\" >" + log.string() + " 2>&1"};
  sh.insert(sh.end(), argv.begin(), argv.end());
  return Logged{testing::Process::Start(sh), log};
}

// The emulator's summary lines in ALTER ("... alter in ... flange x=... roll=..."): their flange
// poses, oldest first.
std::vector<std::string> FlangePoses(const fs::path& log) {
  std::vector<std::string> out;
  std::istringstream in(ReadFile(log));
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find(" flange ");
    if (line.rfind("puma_sim: cycle", 0) == 0 && line.find(" alter in") != std::string::npos && at != std::string::npos) {
      out.push_back(line.substr(at + 8));
    }
  }
  return out;
}

// The flange pose of the next summary line printed from now on (empty if none within 10 s).
std::string NextPose(const fs::path& log) {
  const std::size_t known = FlangePoses(log).size();
  std::string pose;
  WaitUntil(
      [&] {
        const auto poses = FlangePoses(log);
        if (poses.size() <= known + 1) return false;  // the line after the next: wholly after now
        pose = poses.back();
        return true;
      },
      std::chrono::milliseconds(10000));
  return pose;
}

// Needs no root: the shipped secured files, on a machine without their keystore, are refused
// before Fast DDS starts, naming the file, the field and the path; and the discovery-server
// variant of the demo, which runs plain only, asks for --insecure.
TEST(TwoPcSecurityTest, TheShippedSecuredFilesNameAMissingKeystore) {
  const auto r = RunProcess({AppPath("demo"), "--two-pc", "--discovery", "server"}, seconds(30));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--discovery server runs without DDS Security"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("add --insecure"), std::string::npos) << r.output;
  if (fs::exists("/etc/hpt/keystore")) GTEST_SKIP() << "/etc/hpt/keystore exists here: the files would find it";
  const std::string server = (testing::SourceDir() / "config" / "two_pc" / "server.yaml").string();
  const std::string client = (testing::SourceDir() / "config" / "two_pc" / "client.yaml").string();
  for (const auto& [argv, file, enclave] :
       {std::tuple{std::vector<std::string>{AppPath("puma_sim"), "--duration-s", "1", "--participant", server},
                   server, "hpt_server"},
        std::tuple{std::vector<std::string>{AppPath("world"), "--config",
                                            (testing::SourceDir() / "config" / "deploy" / "teach_demo_session.yaml").string(),
                                            "--participant", client},
                   client, "hpt_client"}}) {
    const auto run = RunProcess(argv, seconds(30));
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find(file + ": participant config:"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("security.keystore: directory '/etc/hpt/keystore' does not exist"), std::string::npos)
        << run.output;
    EXPECT_NE(run.output.find(std::string("security.certificate: file '/etc/hpt/keystore/enclaves/") + enclave +
                              "/cert.pem' does not exist"),
              std::string::npos)
        << run.output;
  }
}

// Needs no root: on 127.0.0.1 (the loopback profile) a secured participant reports, through
// Participant::SetRefusalObserver (what the adapter logs), a plain participant, one of another
// CA and one whose permissions come from another CA, each once and by name; the project's own
// client, which matches it (the control), is not reported.
TEST(TwoPcSecurityTest, ASecuredParticipantReportsEachRefusedParticipantByName) {
  const fs::path dir = testing::MakeTempDir();
  const std::string ks = (dir / "keystore").string(), foreign = (dir / "foreign_keystore").string();
  MakeKeystores(ks, foreign);
  if (HasFatalFailure()) return;
  const int domain = testing::UniqueDomainId();
  auto make = [&](const std::string& name, const std::string& keystore, const std::string& enclave) {
    framework::ParticipantConfig c;
    c.domain_id = domain;
    c.name = name;
    c.transport = framework::TransportProfile::kLoopback;
    c.intraprocess = false;
    c.security = framework::SecurityConfig::FromKeystore(keystore, enclave);
    return c;
  };
  auto server = framework::Participant::Create(make("hpt_server", ks, "hpt_server"));
  ASSERT_TRUE(server) << server.error().ToString();
  std::mutex mutex;
  std::vector<framework::RefusedParticipant> refused;
  (*server)->SetRefusalObserver([&](const framework::RefusedParticipant& r) {
    std::lock_guard<std::mutex> lock(mutex);
    refused.push_back(r);
  });
  auto client = framework::Participant::Create(make("hpt_client", ks, "hpt_client"));
  ASSERT_TRUE(client) << client.error().ToString();
  auto forged_config = make("intruder_forged", "", "");
  forged_config.security.enabled = true;
  forged_config.security.identity_ca = ks + "/ca.cert.pem";
  forged_config.security.certificate = ks + "/enclaves/intruder_viewer/cert.pem";
  forged_config.security.private_key = ks + "/enclaves/intruder_viewer/key.pem";
  forged_config.security.permissions_ca = foreign + "/ca.cert.pem";
  forged_config.security.governance = foreign + "/governance.p7s";
  forged_config.security.permissions = foreign + "/enclaves/intruder_viewer/permissions.p7s";
  std::vector<std::shared_ptr<framework::Participant>> intruders;
  for (const auto& c : {make("intruder_plain", "", ""), make("intruder_foreign", foreign, "intruder_foreign"), forged_config}) {
    auto p = framework::Participant::Create(c);
    ASSERT_TRUE(p) << c.name << ": " << p.error().ToString();
    intruders.push_back(*p);
  }
  // Control: the client's screws reach the server.
  std::atomic<int> screws{0};
  auto sub = (*server)->CreateSubscriber<msg::FlangeScrew>(
      framework::topics::kFlangeScrew, [&](const msg::FlangeScrew&, const framework::SampleMeta&) { ++screws; });
  auto pub = (*client)->CreatePublisher<msg::FlangeScrew>(framework::topics::kFlangeScrew);
  ASSERT_TRUE(sub && pub);
  ASSERT_TRUE((*pub)->WaitForMatch(1, 20 * kNsPerSecond)) << "the project's client never matched the server";

  auto reasons = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    std::map<std::string, std::string> out;
    for (const auto& r : refused) out[r.name] += r.reason;
    return out;
  };
  EXPECT_TRUE(WaitUntil([&] { return reasons().size() >= 3; }, std::chrono::milliseconds(20000)));
  const auto got = reasons();
  const std::map<std::string, std::string> expected{
      {"intruder_plain", "it has no DDS Security identity"},
      {"intruder_foreign", "its authentication failed"},
      {"intruder_forged", "its permissions were refused"}};
  for (const auto& [name, reason] : expected) {
    ASSERT_TRUE(got.count(name)) << name << " was not reported";
    EXPECT_EQ(got.at(name).rfind(reason, 0), 0u) << name << ": " << got.at(name);
  }
  EXPECT_FALSE(got.count("hpt_client")) << got.at("hpt_client");
  EXPECT_EQ(got.size(), 3u);
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(refused.size(), 3u) << "a participant was reported twice";
  }
  ASSERT_TRUE((*pub)->Publish(msg::FlangeScrew{}));
  EXPECT_TRUE(WaitUntil([&] { return screws.load() > 0; }, std::chrono::milliseconds(10000)));
  intruders.clear();
  fs::remove_all(dir);
}

struct DemoRun {
  testing::ProcessResult result;
  std::map<std::string, double> metrics;
  pid_t pid = -1;
  fs::path out;
};

// Runs hpt_demo on the short path with `extra`; `during` (if set) is called with the demo's pid
// once it runs, and returns after the demo ends.
DemoRun RunDemo(const std::vector<std::string>& extra, const std::function<void(pid_t)>& during = {}) {
  DemoRun r;
  r.out = testing::MakeTempDir();
  std::vector<std::string> argv{AppPath("demo"), "--out", r.out.string(), "--length-mm", kLengthMm, "--timeout-s", "120"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto p = testing::Process::Start(argv);
  r.pid = p.pid();
  if (during) during(r.pid);
  r.result = p.Wait(seconds(180));
  r.metrics = testing::ReadMetrics(r.out / "metrics.txt");
  return r;
}

double Metric(const DemoRun& r, const std::string& key) {
  const auto it = r.metrics.find(key);
  EXPECT_NE(it, r.metrics.end()) << "no " << key << " in " << (r.out / "metrics.txt") << "\n" << r.result.output;
  return it == r.metrics.end() ? -1.0 : it->second;
}

TEST(TwoPcSecurityTest, TheSecuredSplitSessionTeachesAsWellAsOnOneHostAndStaysOn10_77_0) {
  HPT_SPLIT_OR_SKIP();
  const DemoRun one_host = RunDemo({});
  ASSERT_EQ(one_host.result.exit_code, 0) << one_host.result.output;
  ASSERT_GE(Metric(one_host, "taught_points"), 5.0) << one_host.result.output;

  // The capture joins the demo's server namespace as soon as the demo has made it.
  std::unique_ptr<NamespaceCapture> capture;
  std::string why = "the demo's server namespace never appeared";
  const DemoRun split = RunDemo({"--two-pc"}, [&](pid_t pid) {
    const std::string ns = "hpt-demo-" + std::to_string(pid) + "-server";
    // `ip netns add` makes the file before it mounts the namespace on it: retry until it joins.
    WaitUntil(
        [&] {
          if (!fs::exists("/run/netns/" + ns)) return false;
          capture = NamespaceCapture::Open(ns, &why);
          return capture != nullptr;
        },
        std::chrono::milliseconds(30000));
  });
  const std::string& out = split.result.output;
  ASSERT_FALSE(split.result.timed_out) << out;
  ASSERT_EQ(split.result.exit_code, 0) << out;
  EXPECT_NE(out.find("demo: DDS Security on: keystore " + (split.out / "keystore").string()), std::string::npos) << out;
  EXPECT_NE(out.find("the session finished on two PCs (veth, unicast peers, DDS Security)"), std::string::npos) << out;
  for (const char* enclave : {"hpt_puma_sim", "hpt_alter_adapter", "hpt_world", "hpt_client", "demo_monitor"}) {
    EXPECT_TRUE(fs::exists(split.out / "keystore" / "enclaves" / enclave / "permissions.p7s")) << enclave;
    const std::string file = ReadFile(split.out / ("participant_" + std::string(enclave) + ".yaml"));
    EXPECT_NE(file.find("enclave: " + std::string(enclave)), std::string::npos) << file;
  }
  // No participant of the session refused another (each has its own enclave of the same CA).
  EXPECT_EQ(out.find("refused participant"), std::string::npos) << out;

  ASSERT_GE(Metric(split, "taught_points"), 5.0) << out;
  EXPECT_EQ(Metric(split, "points_with_three_sources"), Metric(split, "taught_points"));
  ASSERT_EQ(Metric(split, "have_truth"), 1.0);
  for (const char* axis : {"x", "y", "z"}) {
    for (const auto& [key, target] : {std::pair{std::string("taught_") + axis + "_mae", kTargetMaeMm},
                                      std::pair{std::string("taught_") + axis + "_maxe", kTargetMaxEMm}}) {
      const double bound = std::max(1.1 * Metric(one_host, key), target);
      EXPECT_LE(Metric(split, key), bound) << key << " " << Metric(split, key) << " mm, one host " << Metric(one_host, key);
    }
  }
  EXPECT_GT(Metric(split, "screw_corrections"), 0.0);
  ASSERT_EQ(Metric(split, "have_playback"), 1.0) << out;
  EXPECT_LE(Metric(split, "played_rms_deviation_mm"), 0.1);
  std::printf("secured split: taught x/y/z MAE %.4f/%.4f/%.4f mm MaxE %.4f/%.4f/%.4f mm (one host MAE %.4f/%.4f/%.4f), "
              "capture -> CORRECTION p50 %.2f ms p99 %.2f ms (one host %.2f, %.2f)\n",
              Metric(split, "taught_x_mae"), Metric(split, "taught_y_mae"), Metric(split, "taught_z_mae"),
              Metric(split, "taught_x_maxe"), Metric(split, "taught_y_maxe"), Metric(split, "taught_z_maxe"),
              Metric(one_host, "taught_x_mae"), Metric(one_host, "taught_y_mae"), Metric(one_host, "taught_z_mae"),
              Metric(split, "latency_correction_p50_ms"), Metric(split, "latency_correction_p99_ms"),
              Metric(one_host, "latency_correction_p50_ms"), Metric(one_host, "latency_correction_p99_ms"));

  ASSERT_NE(capture, nullptr) << why;
  EXPECT_GT(capture->ipv4_packets(), 100) << "the capture saw no DDS traffic";
  const auto violations = capture->violations();
  EXPECT_TRUE(violations.empty()) << violations.size() << " IPv4 packets outside 10.77.0.0/24, the first: "
                                  << (violations.empty() ? "" : violations[0]);
  std::printf("demo's server namespace: %ld IPv4 packets captured, all inside 10.77.0.0/24: %s\n", capture->ipv4_packets(),
              violations.empty() ? "yes" : "no");
  capture.reset();  // it holds the namespace until closed
  testing::ExpectDemoNamespacesDeleted(split.pid);
  fs::remove_all(one_host.out);
  fs::remove_all(split.out);
}

TEST(TwoPcSecurityTest, IntrudersOnTheLanCannotMoveTheArmAndAreLogged) {
  HPT_SPLIT_OR_SKIP();
  const fs::path dir = testing::MakeTempDir();
  const std::string ks = (dir / "keystore").string(), foreign = (dir / "foreign_keystore").string();
  MakeKeystores(ks, foreign);
  if (HasFatalFailure()) return;
  const int domain = testing::UniqueDomainId();
  auto secured = [](const std::string& keystore, const std::string& enclave) {
    return "security: {enabled: true, keystore: " + keystore + ", enclave: " + enclave + "}\n";
  };
  const std::string server_file = LanParticipant(dir, "hpt_server", domain, "10.77.0.2", secured(ks, "hpt_server"));
  const std::string client_file = LanParticipant(dir, "hpt_client", domain, "10.77.0.1", secured(ks, "hpt_client"));
  const std::string plain_file = LanParticipant(dir, "intruder_plain", domain, "10.77.0.3", "");
  const std::string foreign_file =
      LanParticipant(dir, "intruder_foreign", domain, "10.77.0.3", secured(foreign, "intruder_foreign"));
  const std::string viewer_file = LanParticipant(dir, "intruder_viewer", domain, "10.77.0.3", secured(ks, "intruder_viewer"));
  const std::string forged_file = LanParticipant(
      dir, "intruder_forged", domain, "10.77.0.3",
      "security:\n  enabled: true\n  identity_ca: " + ks + "/ca.cert.pem\n  certificate: " + ks +
          "/enclaves/intruder_viewer/cert.pem\n  private_key: " + ks + "/enclaves/intruder_viewer/key.pem\n  permissions_ca: " +
          foreign + "/ca.cert.pem\n  governance: " + foreign + "/governance.p7s\n  permissions: " + foreign +
          "/enclaves/intruder_viewer/permissions.p7s\n");

  std::vector<std::string> namespaces;
  {
    ThreePcs pcs;
    namespaces = pcs.names();
    ASSERT_TRUE(pcs.Build());
    std::string why;
    auto capture = NamespaceCapture::Open(pcs.server(), &why);
    ASSERT_NE(capture, nullptr) << why;
    const std::string ip = pcs.ip();
    const fs::path pty = dir / "puma.pty";
    Logged robot = StartLogged({ip, "netns", "exec", pcs.server(), AppPath("puma_sim"), "--link", pty.string(), "--no-dds"},
                               dir / "puma_sim.log");
    ASSERT_TRUE(WaitUntil([&] { return fs::exists(pty); }, std::chrono::milliseconds(10000)))
        << "no pty\n" << ReadFile(robot.log);
    Logged adapter = StartLogged(
        {ip, "netns", "exec", pcs.server(), AppPath("alter_adapter"), "--device", pty.string(), "--participant", server_file},
        dir / "adapter.log");
    ASSERT_TRUE(WaitUntil([&] { return !FlangePoses(robot.log).empty(); }, std::chrono::milliseconds(20000)))
        << "the emulator never entered ALTER\n" << ReadFile(robot.log) << ReadFile(adapter.log);

    // A burst of screws (20 mm/s for 3 s) and set points from `file` in `ns`; its output.
    auto burst = [&](const std::string& ns, const std::string& file, bool set_points, int expected_exit,
                     bool until_matched = false) {
      std::vector<std::string> argv{ip, "netns", "exec", ns, HPT_INTRUDER_PATH, file, "20", "3", "20"};
      if (set_points) argv.push_back("--set-points");
      if (until_matched) argv.push_back("--until-matched");
      const auto r = RunProcess(argv, seconds(60));
      EXPECT_EQ(r.exit_code, expected_exit) << file << "\n" << r.output;
      return r.output;
    };
    auto adapter_logged = [&](const std::string& text) {
      return WaitUntil([&] { return ReadFile(adapter.log).find(text) != std::string::npos; }, std::chrono::milliseconds(10000));
    };

    struct Intruder {
      const char* what;
      std::string file;
      const char* name;
      const char* reason;  // in the adapter's line; empty: refused by its own permissions
    };
    const Intruder intruders[] = {
        {"no certificate", plain_file, "intruder_plain", "it has no DDS Security identity"},
        {"a certificate of another CA", foreign_file, "intruder_foreign", "its authentication failed"},
        {"a viewer identity, its own permissions", viewer_file, "intruder_viewer", ""},
        {"a viewer identity, permissions of its own CA", forged_file, "intruder_forged", "its permissions were refused"},
    };
    for (const auto& in : intruders) {
      SCOPED_TRACE(in.what);
      const std::string before = NextPose(robot.log);
      ASSERT_FALSE(before.empty()) << ReadFile(robot.log);
      const bool refused_at_home = std::string(in.reason).empty();
      const std::string out = burst(pcs.intruder(), in.file, true, refused_at_home ? 3 : 0);
      if (refused_at_home) {
        EXPECT_NE(out.find("its own permissions refuse a writer on hpt/robot/screw"), std::string::npos) << out;
      } else {
        EXPECT_NE(out.find(" set points, 0 matched readers of the screws"), std::string::npos) << out;
        EXPECT_TRUE(adapter_logged(std::string("security: refused participant '") + in.name + "'"))
            << "the adapter did not log " << in.name << "\n" << ReadFile(adapter.log);
        EXPECT_NE(ReadFile(adapter.log).find(in.reason), std::string::npos) << ReadFile(adapter.log);
      }
      const std::string after = NextPose(robot.log);
      EXPECT_EQ(after, before) << "the arm moved";
    }

    // Control: the project's client on the client PC, the same burst of screws: the arm moves.
    {
      const std::string before = NextPose(robot.log);
      const std::string out = burst(pcs.client(), client_file, false, 0, /*until_matched=*/true);
      EXPECT_NE(out.find("1 matched readers"), std::string::npos) << out;
      const std::string after = NextPose(robot.log);
      EXPECT_NE(after, before) << "the client's screws did not move the arm\n" << ReadFile(adapter.log);
      EXPECT_EQ(ReadFile(adapter.log).find("refused participant 'hpt_client'"), std::string::npos) << ReadFile(adapter.log);
    }

    adapter.process.Signal(SIGINT);
    robot.process.Signal(SIGINT);
    EXPECT_FALSE(adapter.process.Wait(seconds(20)).timed_out);
    EXPECT_FALSE(robot.process.Wait(seconds(20)).timed_out);

    // Nothing but the test's links exist or sent anything, in every namespace.
    for (const auto& [ns, allowed] : pcs.Links()) {
      const auto tx = TxPackets(ns);
      ASSERT_FALSE(tx.empty()) << ns;
      for (const auto& [name, packets] : tx) {
        EXPECT_TRUE(allowed.count(name)) << ns << " has an interface " << name << " of no test link (" << packets
                                         << " packets sent)";
      }
      for (const auto& name : allowed) {
        if (name != "lo") {
          EXPECT_GT(tx.count(name) ? tx.at(name) : 0, 0) << ns << ": " << name << " sent nothing";
        }
      }
    }
    EXPECT_GT(capture->ipv4_packets(), 100) << "the capture saw no DDS traffic";
    const auto violations = capture->violations();
    EXPECT_TRUE(violations.empty()) << violations.size() << " IPv4 packets outside 10.77.0.0/24, the first: "
                                    << (violations.empty() ? "" : violations[0]);
    std::printf("server namespace: %ld IPv4 packets captured, all inside 10.77.0.0/24: %s\n", capture->ipv4_packets(),
                violations.empty() ? "yes" : "no");
  }
  // Everything created is gone: the namespaces, and with them the bridge and the veth pairs.
  const auto list = RunProcess({FindIp(), "netns", "list"}, seconds(10));
  const auto links = RunProcess({FindIp(), "-o", "link", "show"}, seconds(10));
  for (const auto& ns : namespaces) {
    EXPECT_FALSE(fs::exists("/run/netns/" + ns)) << ns;
    EXPECT_EQ(list.output.find(ns), std::string::npos) << ns << " is still listed:\n" << list.output;
  }
  EXPECT_EQ(links.output.find("hs" + std::to_string(getpid())), std::string::npos) << links.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hpt
