// The two-PC cell's cross-host hops and its split loop, plain and under DDS Security, in one run
// on this machine (root only: two network namespaces joined by a veth pair, the client PC at
// 10.77.0.1/24 and the server PC at 10.77.0.2/24; deleted at the end).
//
// Hops: this program, on the client PC, writes a flange screw (hpt/robot/screw) stamped with its
// send time t0; an echo process of its own on the server PC takes it at t1 and answers with a
// robot state (hpt/robot/state) stamped t1; this program takes that at t2. Both PCs are one
// machine, so t0, t1, t2 are on one CLOCK_MONOTONIC: screw -> adapter is t1 - t0, robot state ->
// client is t2 - t1. One screw in flight at a time. Cases: shared memory (the echo on the same
// PC, the `shm` profile) as the peer, the `lan` profile over the veth, and the same secured
// (tools/hpt_keys keystore: discovery, liveliness, RTPS and data encrypted).
//
// Split loop: the teaching session itself (hpt_puma_sim and hpt_alter_adapter on the server PC,
// hpt_world and hpt_client on the client PC, each part through hpt_launch --host in its
// namespace, the shipped session and adapter files), plain and secured; a monitor on the client
// PC takes the adapter's correction reports (hpt/robot/correction) for --loop-s seconds from the
// first screw correction: capture -> CORRECTION (the first CORRECTION of each image: its send
// time less the image's robot-state stamp, both on the server's clock) and how many images were
// answered in their own ALTER cycle.
//
// Usage: hpt_two_pc_bench [--samples N] [--loop-s S] [--source-dir DIR] [--bin-dir DIR]
//   (the source folder defaults to $HPT_SOURCE_DIR, else .; the apps to <this program's
//   folder>/../bin)
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/framework/domain_lease.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"

extern char** environ;

namespace hpt {
namespace {

namespace fs = std::filesystem;

constexpr const char* kClientAddress = "10.77.0.1";
constexpr const char* kServerAddress = "10.77.0.2";

std::atomic<bool> g_stop{false};
extern "C" void OnStop(int) { g_stop = true; }

std::string FindIp() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(p, X_OK) == 0) return p;
  }
  return {};
}

// Starts argv (argv[0] a path) with its output into `log` (appended); -1 on failure.
pid_t Spawn(const std::vector<std::string>& argv, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);  // its own group: stopped as one
  posix_spawnattr_setpgroup(&attr, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  return rc == 0 ? pid : -1;
}

int Wait(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Runs argv to its end; its exit code, the output appended to `log`.
int Run(const std::vector<std::string>& argv, const std::string& log = "/dev/null") {
  const pid_t pid = Spawn(argv, log);
  return pid < 0 ? 127 : Wait(pid);
}

// Signals a spawned process group and waits for it (SIGKILL after 10 s).
int Stop(pid_t pid, int sig = SIGINT) {
  kill(-pid, sig);
  for (int i = 0; i < 1000; ++i) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(-pid, SIGKILL);
  return Wait(pid);
}

// The client PC's and the server PC's namespaces and their veth pair; deleted by the destructor.
class Pcs {
 public:
  explicit Pcs(std::string ip) : ip_(std::move(ip)) {
    const std::string pid = std::to_string(getpid());
    client_ = "hpt-bench-" + pid + "-client";
    server_ = "hpt-bench-" + pid + "-server";
    veth_client_ = "hb" + pid + "c";
    veth_server_ = "hb" + pid + "s";
  }
  ~Pcs() {
    if (home_fd_ >= 0) {
      (void)setns(home_fd_, CLONE_NEWNET);
      close(home_fd_);
    }
    for (const auto& ns : created_) Run({ip_, "netns", "del", ns});
  }
  bool Build() {
    for (const auto& ns : {client_, server_}) {
      if (Run({ip_, "netns", "add", ns}) != 0) return false;
      created_.push_back(ns);
    }
    const bool ok =
        Run({ip_, "link", "add", veth_client_, "netns", client_, "type", "veth", "peer", "name", veth_server_, "netns", server_}) == 0 &&
        Run({ip_, "-n", client_, "addr", "add", std::string(kClientAddress) + "/24", "dev", veth_client_}) == 0 &&
        Run({ip_, "-n", server_, "addr", "add", std::string(kServerAddress) + "/24", "dev", veth_server_}) == 0 &&
        Run({ip_, "-n", client_, "link", "set", "lo", "up"}) == 0 && Run({ip_, "-n", server_, "link", "set", "lo", "up"}) == 0 &&
        Run({ip_, "-n", client_, "link", "set", veth_client_, "up"}) == 0 &&
        Run({ip_, "-n", server_, "link", "set", veth_server_, "up"}) == 0;
    if (!ok) return false;
    // Until both ends are up Fast DDS filters its interface whitelist out.
    for (int i = 0; i < 500; ++i) {
      if (Run({ip_, "-n", client_, "route", "get", kServerAddress}) == 0 && OperUp(client_, veth_client_) &&
          OperUp(server_, veth_server_)) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  // Moves this thread (and the threads it starts later) into the client PC.
  bool EnterClient() {
    home_fd_ = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
    const int fd = open(("/run/netns/" + client_).c_str(), O_RDONLY | O_CLOEXEC);
    const bool ok = home_fd_ >= 0 && fd >= 0 && setns(fd, CLONE_NEWNET) == 0;
    if (fd >= 0) close(fd);
    return ok;
  }
  std::vector<std::string> In(const std::string& ns, std::vector<std::string> argv) const {
    argv.insert(argv.begin(), {ip_, "netns", "exec", ns});
    return argv;
  }
  const std::string& client() const { return client_; }
  const std::string& server() const { return server_; }

 private:
  bool OperUp(const std::string& ns, const std::string& dev) {
    const std::string f = "/tmp/hpt_bench_link." + std::to_string(getpid());
    fs::remove(f);
    Run({ip_, "-n", ns, "-o", "link", "show", "dev", dev}, f);
    std::ifstream in(f);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    fs::remove(f);
    return text.find("state UP") != std::string::npos;
  }
  std::string ip_, client_, server_, veth_client_, veth_server_;
  std::vector<std::string> created_;
  int home_fd_ = -1;
};

framework::ParticipantConfig Lan(int domain, const std::string& name, const std::string& own, const std::string& other,
                                 const std::string& keystore, const std::string& enclave) {
  framework::ParticipantConfig c;
  c.domain_id = domain;
  c.name = name;
  c.transport = framework::TransportProfile::kLan;
  c.lan.interfaces = {own};
  c.lan.peers = {own, other};
  c.security = framework::SecurityConfig::FromKeystore(keystore, enclave);
  return c;
}

struct Percentiles {
  double p50 = 0, p99 = 0, max = 0;
  std::size_t n = 0;
};

Percentiles Of(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  p.p50 = v[v.size() / 2];
  p.p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  p.max = v.back();
  return p;
}

// --echo: answers every screw with a robot state stamped at its reception, until SIGINT/SIGTERM.
int Echo(const std::string& participant_file) {
  std::signal(SIGINT, OnStop);
  std::signal(SIGTERM, OnStop);
  auto cfg = LoadConfig<framework::ParticipantConfig>(participant_file);
  if (!cfg) {
    std::fprintf(stderr, "echo: %s\n", cfg.error().ToString().c_str());
    return 2;
  }
  auto p = framework::Participant::Create(*cfg);
  if (!p) {
    std::fprintf(stderr, "echo: %s\n", p.error().ToString().c_str());
    return 1;
  }
  auto pub = (*p)->CreatePublisher<msg::RobotState>(framework::topics::kRobotState);
  if (!pub) return 1;
  framework::Publisher<msg::RobotState>* out = pub->get();
  auto sub = (*p)->CreateSubscriber<msg::FlangeScrew>(framework::topics::kFlangeScrew,
                                                      [out](const msg::FlangeScrew& s, const framework::SampleMeta&) {
                                                        msg::RobotState state;
                                                        state.header().seq(s.header().seq());
                                                        state.header().stamp_ns(MonotonicNowNs());
                                                        (void)out->Publish(state);
                                                      });
  if (!sub) return 1;
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

struct HopResult {
  Percentiles screw_ms, state_ms;
  int sent = 0;
};

// One case of the hops: the echo from `echo_argv` (which gets `echo_file`), this side `mine`.
HopResult MeasureHops(int samples, const framework::ParticipantConfig& mine, const std::vector<std::string>& echo_argv,
                      const std::string& log) {
  HopResult r;
  const pid_t echo = Spawn(echo_argv, log);
  auto p = framework::Participant::Create(mine);
  if (echo < 0 || !p) {
    std::fprintf(stderr, "hops: %s\n", !p ? p.error().ToString().c_str() : "the echo did not start");
    if (echo > 0) Stop(echo);
    return r;
  }
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::uint64_t, TimeNs> sent_ns;
  std::vector<double> screw_ms, state_ms;
  std::uint64_t last = 0;
  auto sub = (*p)->CreateSubscriber<msg::RobotState>(framework::topics::kRobotState,
                                                     [&](const msg::RobotState& s, const framework::SampleMeta&) {
                                                       const TimeNs t2 = MonotonicNowNs();
                                                       std::lock_guard<std::mutex> lock(mutex);
                                                       const auto it = sent_ns.find(s.header().seq());
                                                       if (it == sent_ns.end()) return;
                                                       const TimeNs t1 = s.header().stamp_ns();
                                                       screw_ms.push_back(static_cast<double>(t1 - it->second) * 1e-6);
                                                       state_ms.push_back(static_cast<double>(t2 - t1) * 1e-6);
                                                       last = std::max(last, s.header().seq());
                                                       cv.notify_all();
                                                     });
  auto pub = (*p)->CreatePublisher<msg::FlangeScrew>(framework::topics::kFlangeScrew);
  if (!sub || !pub || !(*pub)->WaitForMatch(1, 20 * kNsPerSecond) || !(*sub)->WaitForMatch(1, 20 * kNsPerSecond)) {
    std::fprintf(stderr, "hops: the echo did not match within 20 s (see %s)\n", log.c_str());
    Stop(echo);
    return r;
  }
  // Discovery settles (the secured handshake's last messages) before the first sample counts.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  msg::FlangeScrew screw;
  for (int i = 1; i <= samples; ++i) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      sent_ns[static_cast<std::uint64_t>(i)] = MonotonicNowNs();
      screw.header().seq(static_cast<std::uint64_t>(i));
      screw.header().stamp_ns(sent_ns[static_cast<std::uint64_t>(i)]);
    }
    (void)(*pub)->Publish(screw);
    ++r.sent;
    std::unique_lock<std::mutex> lock(mutex);
    cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return last >= static_cast<std::uint64_t>(i); });
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  Stop(echo);
  std::lock_guard<std::mutex> lock(mutex);
  r.screw_ms = Of(screw_ms);
  r.state_ms = Of(state_ms);
  return r;
}

struct LoopResult {
  Percentiles correction_ms;
  std::size_t own_cycle = 0;
  bool ok = false;
};

// One split session, plain or secured, measured for `loop_s` s from its first screw correction.
LoopResult MeasureLoop(const Pcs& pcs, const fs::path& dir, const std::string& bin, const std::string& source, int domain,
                       const std::string& keystore, double loop_s) {
  LoopResult r;
  const std::string tag = keystore.empty() ? "plain" : "secured";
  const fs::path work = dir / ("loop_" + tag);
  fs::create_directories(work);
  const std::string client_file = (work / "client.yaml").string(), server_file = (work / "server.yaml").string();
  if (!SaveConfig(client_file, Lan(domain, "hpt_client", kClientAddress, kServerAddress, keystore, "hpt_client")) ||
      !SaveConfig(server_file, Lan(domain, "hpt_server", kServerAddress, kClientAddress, keystore, "hpt_server"))) {
    return r;
  }
  const std::string pty = (work / "puma.pty").string(), session = source + "/config/deploy/teach_demo_session.yaml",
                    adapter = source + "/config/deploy/teach_demo_adapter.yaml";
  std::ofstream(work / "deployment.yaml")
      << "name: two-PC bench " << tag << "\nstop_grace_ms: 4000\nhosts:\n"
      << "  - {name: client, participant: " << client_file << "}\n  - {name: server, participant: " << server_file << "}\n"
      << "processes:\n"
      << "  - {name: robot, host: server, app: puma_sim, args: [--link, " << pty << ", --rt-priority, \"30\"]}\n"
      << "  - {name: server, host: server, app: alter_adapter, start_delay_ms: 700, args: [--device, " << pty
      << ", --config, " << adapter << ", --process-rt-priority, \"10\"]}\n"
      << "  - {name: world, host: client, app: world, args: [--config, " << session << ", --rt-priority, \"10\"]}\n"
      << "  - {name: client, host: client, app: client, wait: true, args: [--config, " << session << ", --out, "
      << (work / "out").string() << ", --rt-priority, \"10\"]}\n";
  const std::string deploy = (work / "deployment.yaml").string(), log = (work / "launch.log").string();
  const std::string launch = bin + "/hpt_launch";

  framework::ParticipantConfig monitor = Lan(domain, "hpt_viewer", kClientAddress, kServerAddress, keystore, "hpt_viewer");
  auto p = framework::Participant::Create(monitor);
  if (!p) {
    std::fprintf(stderr, "loop: %s\n", p.error().ToString().c_str());
    return r;
  }
  std::mutex mutex;
  std::vector<double> correction_ms;
  std::set<TimeNs> images;
  TimeNs first_ns = 0;
  auto sub = (*p)->CreateSubscriber<msg::CorrectionReport>(
      framework::topics::kRobotCorrection, [&](const msg::CorrectionReport& c, const framework::SampleMeta&) {
        if (c.kind() != msg::kCorrectionScrew || c.command_stamp_ns() == 0) return;
        std::lock_guard<std::mutex> lock(mutex);
        if (first_ns == 0) first_ns = MonotonicNowNs();
        if (MonotonicNowNs() - first_ns > static_cast<TimeNs>(loop_s * 1e9)) return;
        if (!images.insert(c.command_stamp_ns()).second) return;
        correction_ms.push_back(static_cast<double>(c.header().stamp_ns() - c.command_stamp_ns()) * 1e-6);
        if (c.same_cycle()) ++r.own_cycle;
      });
  if (!sub) return r;
  const pid_t server = Spawn(pcs.In(pcs.server(), {launch, "--bin-dir", bin, "--host", "server", deploy}), log);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const pid_t client = Spawn(pcs.In(pcs.client(), {launch, "--bin-dir", bin, "--host", "client", deploy}), log);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(loop_s + 60);
  while (!g_stop && std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (first_ns != 0 && MonotonicNowNs() - first_ns > static_cast<TimeNs>(loop_s * 1e9)) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (client > 0) Stop(client);
  if (server > 0) Stop(server);
  std::lock_guard<std::mutex> lock(mutex);
  r.correction_ms = Of(correction_ms);
  r.ok = r.correction_ms.n > 0;
  if (!r.ok) std::fprintf(stderr, "loop %s: no screw correction seen (see %s)\n", tag.c_str(), log.c_str());
  return r;
}

void HopRow(const char* name, const HopResult& h) {
  std::printf("| %-26s | %9.3f | %9.3f | %9.3f | %9.3f | %4zu/%-4d |\n", name, h.state_ms.p50, h.state_ms.p99, h.screw_ms.p50,
              h.screw_ms.p99, h.state_ms.n, h.sent);
}

}  // namespace
}  // namespace hpt

int main(int argc, char** argv) {
  setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  int samples = 2000;
  double loop_s = 20;
  std::string source = std::getenv("HPT_SOURCE_DIR") != nullptr ? std::getenv("HPT_SOURCE_DIR") : ".";
  std::string bin = (hpt::fs::canonical("/proc/self/exe").parent_path().parent_path() / "bin").string();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--echo" && has_value) return hpt::Echo(argv[i + 1]);
    if (a == "--samples" && has_value) samples = std::atoi(argv[++i]);
    else if (a == "--loop-s" && has_value) loop_s = std::atof(argv[++i]);
    else if (a == "--source-dir" && has_value) source = argv[++i];
    else if (a == "--bin-dir" && has_value) bin = argv[++i];
    else {
      std::fprintf(stderr, "two_pc_bench: unknown or incomplete option '%s'\n", a.c_str());
      return 2;
    }
  }
  if (samples < 10 || loop_s <= 0) {
    std::fprintf(stderr, "two_pc_bench: --samples must be >= 10 and --loop-s > 0\n");
    return 2;
  }
  source = hpt::fs::absolute(source).string();
  if (geteuid() != 0) {
    std::fprintf(stderr, "two_pc_bench: needs root (two network namespaces and a veth pair)\n");
    return 2;
  }
  const std::string ip = hpt::FindIp();
  if (ip.empty()) {
    std::fprintf(stderr, "two_pc_bench: needs iproute2's ip\n");
    return 3;
  }
  std::signal(SIGINT, hpt::OnStop);
  std::signal(SIGTERM, hpt::OnStop);
  const auto dir = hpt::fs::temp_directory_path() / ("hpt_two_pc_bench." + std::to_string(getpid()));
  hpt::fs::create_directories(dir);
  const std::string keys = source + "/tools/hpt_keys", keystore = (dir / "keystore").string();
  if (hpt::Run({keys, "create-keystore", keystore}) != 0 || hpt::Run({keys, "create-enclave", keystore, "hpt_client", "client"}) != 0 ||
      hpt::Run({keys, "create-enclave", keystore, "hpt_server", "server"}) != 0 ||
      hpt::Run({keys, "create-enclave", keystore, "hpt_viewer", "viewer"}) != 0) {
    std::fprintf(stderr, "two_pc_bench: %s could not make the keystore\n", keys.c_str());
    hpt::fs::remove_all(dir);
    return 1;
  }
  int code = 0;
  {
    hpt::Pcs pcs(ip);
    if (!pcs.Build() || !pcs.EnterClient()) {
      std::fprintf(stderr, "two_pc_bench: could not make the namespaces and the veth pair\n");
      code = 1;
    } else {
      const int domain =
          hpt::framework::LeaseDomainOrPreferred({120, 40, 120 + static_cast<int>(getpid() % 40)}, "two_pc_bench");
      const std::string self = hpt::fs::canonical("/proc/self/exe").string();
      auto echo_file = [&](const std::string& name, const hpt::framework::ParticipantConfig& c) {
        const std::string f = (dir / name).string();
        (void)hpt::SaveConfig(f, c);
        return f;
      };
      hpt::framework::ParticipantConfig shm_mine, shm_echo;
      shm_mine.domain_id = shm_echo.domain_id = domain;
      shm_mine.name = "hpt_client";
      shm_echo.name = "hpt_server";
      shm_mine.intraprocess = shm_echo.intraprocess = false;
      const std::string log = (dir / "echo.log").string();
      std::printf("Cross-host hops, one sample in flight, %d samples per case (ms); client PC 10.77.0.1, server PC "
                  "10.77.0.2, veth\n\n",
                  samples);
      std::printf("| %-26s | state p50 | state p99 | screw p50 | screw p99 | recv/sent |\n", "case");
      std::printf("|----------------------------|-----------|-----------|-----------|-----------|-----------|\n");
      std::fflush(stdout);
      const auto shm = hpt::MeasureHops(samples, shm_mine,
                                        pcs.In(pcs.client(), {self, "--echo", echo_file("echo_shm.yaml", shm_echo)}), log);
      hpt::HopRow("shared memory (one PC)", shm);
      const auto plain = hpt::MeasureHops(
          samples, hpt::Lan(domain + 1, "hpt_client", hpt::kClientAddress, hpt::kServerAddress, "", ""),
          pcs.In(pcs.server(), {self, "--echo", echo_file("echo_lan.yaml", hpt::Lan(domain + 1, "hpt_server", hpt::kServerAddress,
                                                                                       hpt::kClientAddress, "", ""))}),
          log);
      hpt::HopRow("lan over the veth", plain);
      const auto secured = hpt::MeasureHops(
          samples, hpt::Lan(domain + 2, "hpt_client", hpt::kClientAddress, hpt::kServerAddress, keystore, "hpt_client"),
          pcs.In(pcs.server(),
                 {self, "--echo", echo_file("echo_secured.yaml", hpt::Lan(domain + 2, "hpt_server", hpt::kServerAddress,
                                                                          hpt::kClientAddress, keystore, "hpt_server"))}),
          log);
      hpt::HopRow("lan over the veth, secured", secured);
      auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
      std::printf("\nagainst shared memory: lan state p50 x%.2f p99 x%.2f, screw p50 x%.2f p99 x%.2f; secured state p50 "
                  "x%.2f p99 x%.2f, screw p50 x%.2f p99 x%.2f\n",
                  ratio(plain.state_ms.p50, shm.state_ms.p50), ratio(plain.state_ms.p99, shm.state_ms.p99),
                  ratio(plain.screw_ms.p50, shm.screw_ms.p50), ratio(plain.screw_ms.p99, shm.screw_ms.p99),
                  ratio(secured.state_ms.p50, shm.state_ms.p50), ratio(secured.state_ms.p99, shm.state_ms.p99),
                  ratio(secured.screw_ms.p50, shm.screw_ms.p50), ratio(secured.screw_ms.p99, shm.screw_ms.p99));
      std::printf("secured against plain lan: state p50 x%.2f p99 x%.2f, screw p50 x%.2f p99 x%.2f\n\n",
                  ratio(secured.state_ms.p50, plain.state_ms.p50), ratio(secured.state_ms.p99, plain.state_ms.p99),
                  ratio(secured.screw_ms.p50, plain.screw_ms.p50), ratio(secured.screw_ms.p99, plain.screw_ms.p99));
      std::fflush(stdout);

      std::printf("Split loop, the teaching session over the veth, %.0f s from the first screw correction (ms)\n\n", loop_s);
      std::printf("| %-8s | images | capture -> CORRECTION p50 |   p99 |   max | in own cycle |\n", "case");
      std::printf("|----------|--------|---------------------------|-------|-------|--------------|\n");
      std::fflush(stdout);
      for (const bool secure : {false, true}) {
        if (hpt::g_stop) break;
        const auto l = hpt::MeasureLoop(pcs, dir, bin, source, domain + 3 + (secure ? 1 : 0), secure ? keystore : "", loop_s);
        std::printf("| %-8s | %6zu | %25.2f | %5.2f | %5.2f | %5zu/%-6zu |\n", secure ? "secured" : "plain", l.correction_ms.n,
                    l.correction_ms.p50, l.correction_ms.p99, l.correction_ms.max, l.own_cycle, l.correction_ms.n);
        std::fflush(stdout);
        if (!l.ok) code = 1;
      }
    }
  }
  if (code == 0) hpt::fs::remove_all(dir);
  else std::fprintf(stderr, "two_pc_bench: logs kept in %s\n", dir.c_str());
  return code;
}
