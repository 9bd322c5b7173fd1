// hpt_demo: the project's main command. Runs the whole live teaching session on one machine: the
// emulated PUMA 761 controller on a pseudo-terminal (hpt_puma_sim), the ALTER adapter (the server,
// hpt_alter_adapter), the simulated world (hpt_world) and the client (hpt_client), all over DDS
// shared memory and the pty, started and watched by the launcher. The virtual operator traces
// the trapezium of section 6 with the driver tip (or, with --path, the arc of section 6, a
// stationary hold, a line or a CSV of poses); the client teaches it, saves the path and plays
// it back on the emulated robot. Progress is printed every second; at the end the output folder
// holds the path files, the error tables, the latency table, the PNG plots and a summary.
//
//   hpt_demo                                  (the whole trapezium, into out/demo/)
//   hpt_demo --length-mm 60 --out /tmp/d      (a short run: the first 60 mm of the path)
//   hpt_demo --path arc --out /tmp/arc        (the arc of section 6, placed in front of the camera)
//   hpt_demo --scale 6                        (a path beyond the robot's reach: stops safely)
//   sudo hpt_demo --two-pc --length-mm 60     (split: the client PC and the server PC in two
//                                              network namespaces joined by a veth pair, secured)
//   sudo hpt_demo --two-pc --insecure         (split, plain DDS: for comparison)
//   sudo hpt_demo --two-pc --link-fault "--loss 0.05 --seed 7"
//                                             (split, through a faulty wire: hpt_link_fault)
//
// With --two-pc (root only) the demo creates two network namespaces joined by a veth pair, the
// client PC at 10.77.0.1/24 and the server PC at 10.77.0.2/24 (nothing else), and runs each PC's
// part of the deployment inside its namespace with `ip netns exec NS hpt_launch --host ...`: the
// emulator, the pty and the adapter on the server PC, the world and the client on the client PC,
// over the `lan` profile (shared memory inside a PC, UDP between them; unicast peers, or with
// --discovery server a Fast DDS discovery server on the server PC). The demo's own monitor runs
// on the client PC (its main thread joins the client namespace before Fast DDS starts). The
// namespaces are deleted on every way out, Ctrl-C included.
// --server-clock-offset-s N (with --two-pc) runs the server PC's part in a time namespace whose
// CLOCK_MONOTONIC is N s ahead of the client PC's (`unshare --time --fork --monotonic N`), as
// two real PCs' clocks differ: the client measures the offset and maps the stamps. With
// --link-fault the PCs are joined through a third, "wire" namespace instead (two veth pairs),
// where hpt_link_fault forwards every frame between them with the given faults
// (tests/tools/link_fault/README.md) and writes its counters to link_fault_stats.json in the
// output folder.
//
// The split session runs with DDS Security on (unicast peers; --insecure: plain): the demo makes
// a keystore in <out>/keystore with tools/hpt_keys (a CA, the signed governance, one enclave per
// participant with its role: hpt_puma_sim and hpt_alter_adapter `server`, hpt_world, hpt_client
// and the monitor demo_monitor `client`, since the monitor asks the robot host's clock) and
// gives each process a participant file of its own naming its enclave. --discovery server runs plain only (the fastdds discovery
// tool takes no security settings here): it needs --insecure.
//
// Exit codes: 0 the session finished, 1 it stopped early (the reason is printed) or the
// namespaces could not be made, 2 bad command line or config (--two-pc without root), 3 an app
// (or for --two-pc, ip, fastdds or hpt_keys) is missing or the keystore could not be made,
// 130 interrupted.
#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <regex>
#include <thread>

#include "../launch/launcher.h"
#include "hpt/cli/command_line.h"
#include "hpt/console/console.h"
#include "hpt/core/config.h"
#include "hpt/framework/domain_lease.h"
#include "hpt/framework/participant.h"
#include "hpt/path_store/path.h"
#include "hpt/puma_alter/adapter_link.h"
#include "monitor.h"
#include "path_job.h"
#include "report.h"
#include "session_config.h"

#ifndef HPT_CONFIG_DIR
#define HPT_CONFIG_DIR "config"
#endif

namespace {

/// SCHED_FIFO priority of the emulator's and the adapter's link loops.
constexpr int kLinkPriority = 30;
/// SCHED_FIFO priority of the capture -> CORRECTION chain's other threads: the world, the
/// client and the adapter's middleware. Below the link loops (a CORRECTION on the line comes
/// first), above every normal process (the demo's own monitor, builds, ...).
constexpr int kChainPriority = 10;

const char* ModeName(std::uint32_t m) {
  switch (m) {
    case hpt::msg::kControlIdle: return "idle";
    case hpt::msg::kControlTracking: return "tracking";
    case hpt::msg::kControlPositionOnly: return "position-only";
    case hpt::msg::kControlLostHold: return "lost (hold)";
    case hpt::msg::kControlLostReturn: return "lost (return)";
    case hpt::msg::kControlLinkLost: return "link lost";
    default: return "?";
  }
}

/// The two PCs of --two-pc: addresses on the veth pair (10.77.0.0/24 only).
constexpr const char* kClientAddress = "10.77.0.1";
constexpr const char* kServerAddress = "10.77.0.2";
/// The discovery server's port on the server PC (--discovery server).
constexpr int kDiscoveryServerPort = 11811;

std::atomic<int> g_setup_signal{0};
extern "C" void OnSetupSignal(int sig) { g_setup_signal.store(sig); }

/// SIGINT and SIGTERM set g_setup_signal (outside the launcher, which installs its own).
void CatchStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnSetupSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// Runs `argv` (argv[0] a path), waits; its exit code (127 not started), output into `output`.
int RunProgram(const std::vector<std::string>& argv, std::string* output) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return 127;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  if (pid < 0) {
    close(fds[0]);
    return 127;
  }
  char buf[1024];
  for (ssize_t n; (n = read(fds[0], buf, sizeof(buf))) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    output->append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// The client PC's and the server PC's network namespaces joined by a veth pair; the destructor
/// returns this thread to the namespace it came from and deletes both namespaces (the veth
/// pair goes with them).
class TwoPcNamespaces {
 public:
  /// Creates the namespaces "hpt-demo-<pid>-client" and "-server" and the veth pair; nullopt
  /// with `error` set (naming the failed `ip` command and its output) on failure, after
  /// deleting what it created. First deletes namespaces of earlier demos that were killed.
  /// With `wire`, the PCs are joined through a third namespace "-wire" by two veth pairs, for
  /// hpt_link_fault to forward between wire_a() (towards the client) and wire_b().
  static std::unique_ptr<TwoPcNamespaces> Create(const std::string& ip, bool wire, std::string* error) {
    RemoveStale(ip);
    auto n = std::unique_ptr<TwoPcNamespaces>(new TwoPcNamespaces(ip, wire));
    if (!n->Build(error)) return nullptr;
    return n;
  }
  TwoPcNamespaces(const TwoPcNamespaces&) = delete;
  TwoPcNamespaces& operator=(const TwoPcNamespaces&) = delete;
  ~TwoPcNamespaces() {
    if (home_fd_ >= 0) {
      if (setns(home_fd_, CLONE_NEWNET) != 0) std::fprintf(stderr, "demo: cannot return to the host's namespace: %s\n", std::strerror(errno));
      close(home_fd_);
    }
    for (const auto& ns : created_) {
      std::string out;
      if (RunProgram({ip_, "netns", "del", ns}, &out) != 0) std::fprintf(stderr, "demo: ip netns del %s: %s", ns.c_str(), out.c_str());
    }
    if (!created_.empty()) {
      std::printf("demo: deleted the network namespaces %s and %s%s%s\n", client_.c_str(), server_.c_str(),
                  wire_.empty() ? "" : " and ", wire_.c_str());
    }
  }

  /// Moves the calling thread (and the threads it starts from now on) into the client PC's
  /// namespace; false with `error` set on failure.
  bool EnterClient(std::string* error) {
    home_fd_ = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
    const int fd = open(("/run/netns/" + client_).c_str(), O_RDONLY | O_CLOEXEC);
    const bool ok = home_fd_ >= 0 && fd >= 0 && setns(fd, CLONE_NEWNET) == 0;
    if (!ok) *error = "cannot join the network namespace " + client_ + ": " + std::strerror(errno);
    if (fd >= 0) close(fd);
    return ok;
  }

  const std::string& client() const { return client_; }
  const std::string& server() const { return server_; }
  /// The wire namespace and its interfaces towards the client PC (a) and the server PC (b);
  /// empty without a wire.
  const std::string& wire() const { return wire_; }
  const std::string& wire_a() const { return veth_wire_a_; }
  const std::string& wire_b() const { return veth_wire_b_; }

  /// Bytes the client PC's end of the veth has sent and received so far (`ip -s link`); -1
  /// where unreadable.
  std::pair<long long, long long> ClientTrafficBytes() const {
    std::string out;
    RunProgram({ip_, "-j", "-s", "-n", client_, "link", "show", "dev", veth_client_}, &out);
    auto bytes = [&](const char* dir) {
      std::smatch m;
      const std::regex re(std::string("\"") + dir + "\":\\{\"bytes\":([0-9]+)");
      return std::regex_search(out, m, re) ? std::stoll(m[1].str()) : -1LL;
    };
    return {bytes("tx"), bytes("rx")};
  }

 private:
  TwoPcNamespaces(std::string ip, bool wire) : ip_(std::move(ip)) {
    const std::string pid = std::to_string(getpid());
    client_ = "hpt-demo-" + pid + "-client";
    server_ = "hpt-demo-" + pid + "-server";
    veth_client_ = "hd" + pid + "c";  // interface names: at most 15 characters
    veth_server_ = "hd" + pid + "s";
    if (wire) {
      wire_ = "hpt-demo-" + pid + "-wire";
      veth_wire_a_ = "hd" + pid + "wa";
      veth_wire_b_ = "hd" + pid + "wb";
    }
  }

  bool Ip(const std::vector<std::string>& args, std::string* error) {
    std::vector<std::string> argv{ip_};
    argv.insert(argv.end(), args.begin(), args.end());
    std::string out;
    if (RunProgram(argv, &out) == 0) return true;
    std::string cmd = "ip";
    for (const auto& a : args) cmd += " " + a;
    *error = cmd + " failed: " + out;
    return false;
  }

  bool Build(std::string* error) {
    std::vector<std::string> names{client_, server_};
    if (!wire_.empty()) names.push_back(wire_);
    for (const auto& ns : names) {
      if (!Ip({"netns", "add", ns}, error)) return false;
      created_.push_back(ns);
    }
    const bool linked =
        wire_.empty()
            ? Ip({"link", "add", veth_client_, "netns", client_, "type", "veth", "peer", "name", veth_server_, "netns", server_},
                 error)
            : Ip({"link", "add", veth_client_, "netns", client_, "type", "veth", "peer", "name", veth_wire_a_, "netns", wire_},
                 error) &&
                  Ip({"link", "add", veth_server_, "netns", server_, "type", "veth", "peer", "name", veth_wire_b_, "netns",
                      wire_},
                     error) &&
                  Ip({"-n", wire_, "link", "set", veth_wire_a_, "up"}, error) &&
                  Ip({"-n", wire_, "link", "set", veth_wire_b_, "up"}, error);
    return linked &&
           Ip({"-n", client_, "addr", "add", std::string(kClientAddress) + "/24", "dev", veth_client_}, error) &&
           Ip({"-n", server_, "addr", "add", std::string(kServerAddress) + "/24", "dev", veth_server_}, error) &&
           Ip({"-n", client_, "link", "set", "lo", "up"}, error) && Ip({"-n", server_, "link", "set", "lo", "up"}, error) &&
           Ip({"-n", client_, "link", "set", veth_client_, "up"}, error) &&
           Ip({"-n", server_, "link", "set", veth_server_, "up"}, error) && WaitUntilUp(error);
  }

  // Waits until both ends of the veth are operationally up (carrier on both sides): before that
  // their addresses are not offered to programs (Fast DDS filters out its interface whitelist).
  bool WaitUntilUp(std::string* error) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (true) {
      bool up = true;
      for (const auto& [ns, veth] : {std::pair{client_, veth_client_}, std::pair{server_, veth_server_}}) {
        std::string out;
        RunProgram({ip_, "-j", "-n", ns, "link", "show", "dev", veth}, &out);
        up = up && out.find("\"operstate\":\"UP\"") != std::string::npos;
      }
      if (up) return true;
      if (std::chrono::steady_clock::now() > deadline) {
        *error = "the veth pair " + veth_client_ + " / " + veth_server_ + " did not come up within 10 s";
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // Namespaces of a demo that was killed (SIGKILL leaves them): this prefix, a pid that is gone.
  static void RemoveStale(const std::string& ip) {
    std::error_code ec;
    static const std::regex kOurs("hpt-demo-([0-9]+)-(client|server|wire)");
    for (const auto& entry : std::filesystem::directory_iterator("/run/netns", ec)) {
      const std::string name = entry.path().filename().string();
      std::smatch m;
      if (!std::regex_match(name, m, kOurs)) continue;
      const pid_t pid = static_cast<pid_t>(std::stol(m[1].str()));
      if (pid == getpid() || kill(pid, 0) == 0 || errno != ESRCH) continue;
      std::string out;
      RunProgram({ip, "netns", "del", name}, &out);
    }
  }

  std::string ip_;
  std::string client_, server_, veth_client_, veth_server_;
  std::string wire_, veth_wire_a_, veth_wire_b_;  // empty: the PCs share one veth pair
  std::vector<std::string> created_;
  int home_fd_ = -1;
};

/// Waits until a line arrives on standard input (Enter), a signal sets g_setup_signal, or the
/// input ends; calls `tick` every 100 ms meanwhile.
template <typename Tick>
void WaitForEnter(Tick tick) {
  while (g_setup_signal.load() == 0) {
    pollfd in{STDIN_FILENO, POLLIN, 0};
    const int ready = poll(&in, 1, 100);
    tick();
    if (ready < 0 && errno != EINTR) return;
    if (ready > 0) {
      char buf[256];
      (void)read(STDIN_FILENO, buf, sizeof buf);  // the line, or the input's end
      return;
    }
  }
}

/// A process of the demo's deployments.
hpt::apps::ProcessSpec MakeProcess(std::string name, std::string app, std::vector<std::string> args, bool wait,
                                   int start_delay_ms, std::string host, std::string command = "") {
  hpt::apps::ProcessSpec p;
  p.name = std::move(name);
  p.app = std::move(app);
  p.args = std::move(args);
  p.wait = wait;
  p.start_delay_ms = start_delay_ms;
  p.host = std::move(host);
  p.command = std::move(command);
  return p;
}

/// iproute2's ip, or empty.
std::string FindIp() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(p, X_OK) == 0) return p;
  }
  return {};
}

/// The participants of the secured split session: enclave (and participant) name, role, host.
struct SecuredParticipant {
  const char* enclave;
  const char* role;
  const char* host;
};
constexpr SecuredParticipant kSecuredParticipants[] = {
    {"hpt_puma_sim", "server", "server"}, {"hpt_alter_adapter", "server", "server"}, {"hpt_world", "client", "client"},
    {"hpt_client", "client", "client"},   {"demo_monitor", "client", "client"},
};

/// Makes the keystore of the secured split session in `dir` (emptied first) with `hpt_keys`:
/// the CA, the governance and one enclave per participant of kSecuredParticipants. False with
/// `error` set (the failed command and its output).
bool MakeKeystore(const std::string& hpt_keys, const std::filesystem::path& dir, std::string* error) {
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::vector<std::vector<std::string>> steps{{hpt_keys, "create-keystore", dir.string()}};
  for (const auto& p : kSecuredParticipants) steps.push_back({hpt_keys, "create-enclave", dir.string(), p.enclave, p.role});
  for (const auto& argv : steps) {
    std::string out;
    if (RunProgram(argv, &out) != 0) {
      std::string cmd;
      for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
      *error = cmd + " failed: " + out;
      return false;
    }
  }
  return true;
}

/// `c` secured with `enclave` of `keystore`, named after the enclave.
hpt::framework::ParticipantConfig Secured(hpt::framework::ParticipantConfig c, const std::filesystem::path& keystore,
                                          const std::string& enclave) {
  c.name = enclave;
  c.security.enabled = true;
  c.security.keystore = keystore.string();
  c.security.enclave = enclave;
  return c;
}

/// A PC's participant: the `lan` profile on its own address, unicast peers (its own address,
/// so that its processes find each other, and the other PC's), or a client of the discovery
/// server on the server PC.
hpt::framework::ParticipantConfig PcParticipant(int domain, const std::string& own, const std::string& other,
                                                bool discovery_server) {
  hpt::framework::ParticipantConfig c;
  c.domain_id = domain;
  c.transport = hpt::framework::TransportProfile::kLan;
  c.lan.interfaces = {own};
  if (discovery_server) {
    c.lan.discovery_server = std::string(kServerAddress) + ":" + std::to_string(kDiscoveryServerPort);
  } else {
    c.lan.peers = {own, other};
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"HumanPT demo: teach the trapezium by showing, then play it back on the emulated PUMA 761"};
  std::string out_dir = "out/demo", session_path = std::string(HPT_CONFIG_DIR) + "/deploy/teach_demo_session.yaml";
  std::string bin_dir, path_kind, csv_file;
  double length_mm = -1, speed_mm_s = -1, scale = -1, timeout_s = 400;
  int domain = -1;
  bool no_playback = false, two_pc = false, insecure = false;
  std::string hpt_keys = (std::filesystem::path(HPT_CONFIG_DIR).parent_path() / "tools" / "hpt_keys").string();
  std::string discovery = "peers";
  std::string link_fault;
  app.add_option("--out", out_dir, "output folder (created)");
  app.add_option("--session", session_path, "session file (keys of SessionConfig)");
  app.add_option("--path", path_kind,
                 "operator path: trapezium, arc, stationary, line, csv (default from the session file)");
  app.add_option("--csv", csv_file, "timed poses of the TOB for --path csv (time_s,x_mm,...,roll_deg)");
  app.add_option("--length-mm", length_mm, "teach only the first L mm of the path (0 = all)");
  app.add_option("--speed-mm-s", speed_mm_s, "operator speed, mm/s");
  app.add_option("--scale", scale, "scale the operator's path (large values leave the robot's reach)");
  app.add_option("--domain", domain, "DDS domain id (default: a free one of 100..199, leased on this machine)");
  app.add_option("--timeout-s", timeout_s, "stop everything after this long, s");
  app.add_option("--bin-dir", bin_dir, "folder of the hpt_* apps (default: this program's folder)");
  app.add_flag("--no-playback", no_playback, "teach only");
  std::uint64_t seed = 0;
  app.add_option("--seed", seed,
                 "another draw of the run (> 0): the image noise, the hand's jitter and the camera's stamp error, and "
                 "the desired point D within 1 mm and 0.5 deg (0: the session file's)");
  app.add_flag("--two-pc", two_pc,
               "split: the client PC (10.77.0.1) and the server PC (10.77.0.2) in two network namespaces joined "
               "by a veth pair (root only; deleted at the end)");
  app.add_option("--discovery", discovery,
                 "with --two-pc: peers (unicast discovery) or server (a Fast DDS discovery server on the server PC)")
      ->check(hpt::cli::IsMember({"peers", "server"}));
  int server_clock_offset_s = 0;
  app.add_option("--server-clock-offset-s", server_clock_offset_s,
                 "with --two-pc: run the server PC's part in a time namespace whose CLOCK_MONOTONIC is this many "
                 "seconds ahead of the client PC's (unshare --time; 0 = one clock)")
      ->check(hpt::cli::Range(0, 100000000));
  app.add_option("--link-fault", link_fault,
                 "with --two-pc: join the PCs through hpt_link_fault with these options (one string, e.g. "
                 "\"--loss 0.05 --seed 7\"; see tests/tools/link_fault/README.md)");
  std::string robot_config;
  app.add_option("--robot-config", robot_config, "emulator config for hpt_puma_sim (YAML, keys of EmulatorConfig)");
  app.add_flag("--insecure", insecure, "with --two-pc: plain DDS, without DDS Security (the default is secured)");
  app.add_option("--hpt-keys", hpt_keys, "with --two-pc: the keystore tool (default: the source tree's tools/hpt_keys)");
  bool with_console = false;
  int console_port = 8765;
  app.add_flag("--console", with_console,
               "serve the operator's console (hpt_console's page and Foxglove WebSocket) on 127.0.0.1 during the "
               "session; from a terminal the session starts on Enter and the console stays up until Enter after it");
  app.add_option("--console-port", console_port, "with --console: its TCP port (0: any free one)")
      ->check(hpt::cli::Range(0, 65535));
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (bin_dir.empty()) bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();
  std::string ip;
  if (two_pc && discovery == "server" && !insecure) {
    std::fprintf(stderr, "demo: --discovery server runs without DDS Security (the fastdds discovery tool takes no "
                         "security settings here): add --insecure\n");
    return 2;
  }
  if (two_pc) {
    if (geteuid() != 0) {
      std::fprintf(stderr, "demo: --two-pc needs root: it creates two network namespaces and a veth pair (uid %d)\n",
                   static_cast<int>(geteuid()));
      return 2;
    }
    ip = FindIp();
    if (ip.empty()) {
      std::fprintf(stderr, "demo: --two-pc needs iproute2's ip (none in /usr/sbin, /sbin, /usr/bin, /bin)\n");
      return 3;
    }
    if (!insecure && access(hpt_keys.c_str(), X_OK) != 0) {
      std::fprintf(stderr, "demo: --two-pc is secured and needs the keystore tool: %s is missing (--hpt-keys PATH, or "
                           "--insecure to run plain)\n", hpt_keys.c_str());
      return 3;
    }
    if (with_console) {
      std::fprintf(stderr, "demo: --console: one host only (with --two-pc it would serve inside the client PC's "
                           "network namespace; run hpt_console there)\n");
      return 2;
    }
  } else if (discovery != "peers") {
    std::fprintf(stderr, "demo: --discovery %s: only with --two-pc\n", discovery.c_str());
    return 2;
  } else if (!link_fault.empty()) {
    std::fprintf(stderr, "demo: --link-fault '%s': only with --two-pc\n", link_fault.c_str());
    return 2;
  } else if (insecure) {
    std::fprintf(stderr, "demo: --insecure: only with --two-pc (one host runs over shared memory, plain)\n");
    return 2;
  }
  // --link-fault: hpt_link_fault's options, split on blanks.
  std::vector<std::string> fault_args;
  for (std::size_t i = 0; i < link_fault.size();) {
    const std::size_t end = std::min(link_fault.find_first_of(" \t", i), link_fault.size());
    if (end > i) fault_args.push_back(link_fault.substr(i, end - i));
    i = end + 1;
  }
  std::string unshare;
  if (server_clock_offset_s != 0) {
    if (!two_pc) {
      std::fprintf(stderr, "demo: --server-clock-offset-s %d: only with --two-pc\n", server_clock_offset_s);
      return 2;
    }
    for (const char* u : {"/usr/bin/unshare", "/bin/unshare"}) {
      if (unshare.empty() && access(u, X_OK) == 0) unshare = u;
    }
    if (unshare.empty()) {
      std::fprintf(stderr, "demo: --server-clock-offset-s needs util-linux's unshare (none in /usr/bin, /bin)\n");
      return 3;
    }
  }

  auto session = hpt::LoadConfig<hpt::client::SessionConfig>(session_path);
  if (!session) {
    std::fprintf(stderr, "demo: %s\n", session.error().ToString().c_str());
    return 2;
  }
  auto& script = session->operator_script;
  if (!csv_file.empty()) {
    script.script = hpt::sim_world::Script::kCsv;
    script.csv_file = std::filesystem::absolute(csv_file).string();
  }
  if (!path_kind.empty()) {
    bool known = false;
    for (const auto& e : EnumNames(hpt::sim_world::Script{})) {
      if (path_kind == e.name) script.script = e.value, known = true;
    }
    if (!known) {
      std::fprintf(stderr, "demo: --path '%s': expected trapezium, arc, stationary, line or csv\n", path_kind.c_str());
      return 2;
    }
  }
  if (length_mm >= 0) script.length_mm = length_mm;
  if (speed_mm_s > 0) script.speed.speed_mm_s = speed_mm_s;
  if (scale > 0) script.scale = scale;
  if (no_playback) session->session.playback = false;
  if (seed > 0) {
    // One run is one draw of what every frame shares (the TOB's place in the image); the arm's
    // base is the emulator's, and the path moves the flange through the rounding anyway.
    session->twin.seed = seed;
    session->operator_script.jitter.seed = seed;
    session->camera_timing.seed = seed;
    const auto placement = hpt::sim_world::DrawScenePlacement(seed);
    session->pbvs.offset_mm += placement.desired_mm;
    session->pbvs.offset_deg += placement.desired_deg;
  }
  session->Complete();
  if (auto s = session->Validate(); !s) {
    std::fprintf(stderr, "demo: %s: %s\n", session_path.c_str(), s.error().ToString().c_str());
    return 2;
  }
  const std::filesystem::path out = std::filesystem::absolute(out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "demo: cannot create %s: %s\n", out.c_str(), ec.message().c_str());
    return 2;
  }
  for (const char* f : {"taught_path.txt", "taught_path.csv", "played_path.csv", "summary.txt", "metrics.txt", "weld_job.json"}) {
    std::filesystem::remove(out / f, ec);
  }

  // The session's files: session, participant, adapter (its tool = the playback tool), deployment.
  if (domain < 0) {
    // A domain no other leasing process on this machine uses (another demo, a test), held until
    // the demo and its children end (hpt/framework/domain_lease.h).
    domain = hpt::framework::LeaseDomainOrPreferred({100, 100, 100 + static_cast<int>(getpid() % 100)}, "demo");
  }
  hpt::framework::ParticipantConfig pcfg;
  pcfg.domain_id = domain;
  pcfg.transport = hpt::framework::TransportProfile::kShm;
  hpt::puma_alter::AdapterLinkConfig acfg;
  const auto& tool = session->path_store.playback;
  acfg.adapter.tool_f_t = {tool.tool_xyz_mm.x(), tool.tool_xyz_mm.y(), tool.tool_xyz_mm.z(),
                           tool.tool_ypr_deg.x(), tool.tool_ypr_deg.y(), tool.tool_ypr_deg.z()};
  const std::string pty = (out / "puma.pty").string();
  acfg.device = pty;
  // The link loops of both ends run SCHED_FIFO (as a server PC's would): on a loaded machine a
  // CORRECTION delayed past its deadline is a missed cycle, and five in a row hold the arm.
  // Without CAP_SYS_NICE each says so once and runs at normal priority.
  acfg.realtime_priority = kLinkPriority;
  const auto f_session = out / "session.yaml", f_part = out / "participant.yaml", f_adapter = out / "adapter.yaml",
             f_deploy = out / "deployment.yaml";
  // --two-pc: one participant file per PC (the lan profile on its veth address).
  const bool use_discovery_server = discovery == "server";
  const auto f_part_client = out / "participant_client.yaml", f_part_server = out / "participant_server.yaml";
  auto pcfg_client = PcParticipant(domain, kClientAddress, kServerAddress, use_discovery_server);
  auto pcfg_server = PcParticipant(domain, kServerAddress, kClientAddress, use_discovery_server);
  // Secured (--two-pc without --insecure): the keystore, and a participant file per enclave
  // (participant_<enclave>.yaml, its host's lan settings); the hosts' files are the client's and
  // the adapter's.
  const bool secured = two_pc && !insecure;
  const auto keystore = out / "keystore";
  auto f_secured = [&](const std::string& enclave) { return out / ("participant_" + enclave + ".yaml"); };
  if (secured) {
    std::string error;
    if (!MakeKeystore(hpt_keys, keystore, &error)) {
      std::fprintf(stderr, "demo: the keystore of the secured session: %s\n", error.c_str());
      return 3;
    }
    for (const auto& p : kSecuredParticipants) {
      const auto& host_cfg = std::string(p.host) == "server" ? pcfg_server : pcfg_client;
      if (auto s = hpt::SaveConfig(f_secured(p.enclave), Secured(host_cfg, keystore, p.enclave)); !s) {
        std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
        return 2;
      }
    }
    pcfg_client = Secured(pcfg_client, keystore, "hpt_client");
    pcfg_server = Secured(pcfg_server, keystore, "hpt_alter_adapter");
  }
  for (auto s : {hpt::SaveConfig(f_session, *session), hpt::SaveConfig(f_adapter, acfg),
                 two_pc ? hpt::SaveConfig(f_part_client, pcfg_client) : hpt::SaveConfig(f_part, pcfg),
                 two_pc ? hpt::SaveConfig(f_part_server, pcfg_server) : hpt::Ok()}) {
    if (!s) {
      std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
      return 2;
    }
  }
  // One host: every process gets the participant file. Two PCs: each process names its host,
  // and the host's launcher gives it that host's file; secured, each its enclave's file.
  auto with_participant = [&](std::vector<std::string> args, const std::string& enclave) {
    if (!two_pc) args.insert(args.end(), {"--participant", f_part.string()});
    if (secured) args.insert(args.end(), {"--participant", f_secured(enclave).string()});
    return args;
  };
  const std::string server_host = two_pc ? "server" : "", client_host = two_pc ? "client" : "";
  hpt::apps::Deployment d;
  d.name = "teach demo";
  d.stop_grace_ms = 4000;
  if (two_pc) {
    d.hosts = {{"client", f_part_client.string()}, {"server", f_part_server.string()}};
    if (use_discovery_server) {
      d.processes.push_back(MakeProcess("discovery", "",
                                        {"discovery", "-i", "0", "-l", kServerAddress, "-p", std::to_string(kDiscoveryServerPort)},
                                        false, 0, server_host, "fastdds"));
    }
  }
  std::vector<std::string> robot_args{"--link", pty, "--rt-priority", std::to_string(kLinkPriority)};
  if (!robot_config.empty()) {
    robot_args.push_back("--config");
    robot_args.push_back(std::filesystem::absolute(robot_config).string());
  }
  d.processes.push_back(MakeProcess("robot", "puma_sim", with_participant(robot_args, "hpt_puma_sim"), false,
                                    use_discovery_server ? 500 : 0, server_host));
  const std::string chain = std::to_string(kChainPriority);
  d.processes.push_back(MakeProcess("server", "alter_adapter",
                                    with_participant({"--device", pty, "--config", f_adapter.string(),
                                                      "--process-rt-priority", chain},
                                                     "hpt_alter_adapter"),
                                    false, 700, server_host));
  d.processes.push_back(MakeProcess("world", "world", with_participant({"--config", f_session.string(), "--rt-priority", chain}, "hpt_world"),
                                    false, 0, client_host));
  d.processes.push_back(MakeProcess("client", "client",
                                    with_participant({"--config", f_session.string(), "--out", out.string(), "--rt-priority", chain}, "hpt_client"),
                                    true, 0, client_host));
  if (auto s = hpt::SaveConfig(f_deploy, d); !s) {
    std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
    return 2;
  }
  // What the demo's launcher runs: the deployment itself, or with --two-pc each PC's part in its
  // namespace (`ip netns exec NS hpt_launch --host NAME deployment.yaml`), the server PC first.
  hpt::apps::Deployment run = d;
  std::unique_ptr<TwoPcNamespaces> namespaces;
  if (two_pc) {
    for (const char* host : {"server", "client"}) {
      auto part = hpt::apps::SelectHost(d, host);
      if (!part) {
        std::fprintf(stderr, "demo: %s\n", part.error().ToString().c_str());
        return 2;
      }
      if (auto s = hpt::apps::CheckApps(*part, bin_dir); !s) {
        std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
        return 3;
      }
    }
    if (!fault_args.empty() && access((std::filesystem::path(bin_dir) / "hpt_link_fault").c_str(), X_OK) != 0) {
      std::fprintf(stderr, "demo: --link-fault: no hpt_link_fault in %s\n", bin_dir.c_str());
      return 3;
    }
    // Ctrl-C from here on ends in the clean-up below; the launcher installs its own handler.
    CatchStopSignals();
    std::string error;
    namespaces = TwoPcNamespaces::Create(ip, !fault_args.empty(), &error);
    if (!namespaces) {
      std::fprintf(stderr, "demo: --two-pc: %s\n", error.c_str());
      return 1;
    }
    std::printf("demo: two PCs: network namespace %s (client PC, %s/24) and %s (server PC, %s/24), joined by a veth pair; "
                "discovery %s\n",
                namespaces->client().c_str(), kClientAddress, namespaces->server().c_str(), kServerAddress,
                use_discovery_server ? "through a Fast DDS discovery server on the server PC, port 11811"
                                     : "by unicast peers");
    if (!fault_args.empty()) std::printf("demo: the PCs are joined through hpt_link_fault in %s: %s\n", namespaces->wire().c_str(), link_fault.c_str());
    if (secured) {
      std::printf("demo: DDS Security on: keystore %s, enclaves hpt_puma_sim and hpt_alter_adapter (server), hpt_world, "
                  "hpt_client and demo_monitor (client)\n",
                  keystore.c_str());
    } else {
      std::printf("demo: DDS Security off (--insecure): plain DDS between the PCs\n");
    }
    if (!namespaces->EnterClient(&error)) {
      std::fprintf(stderr, "demo: --two-pc: %s\n", error.c_str());
      return 1;
    }
    const std::string launch_app = (std::filesystem::path(bin_dir) / "hpt_launch").string();
    run.hosts.clear();
    run.processes.clear();
    run.name = "teach demo on two PCs";
    // Longer than each PC's launcher takes to stop its own processes (SIGINT, then SIGKILL).
    run.stop_grace_ms = d.stop_grace_ms + 3000;
    if (!fault_args.empty()) {
      // The wire first, under SCHED_FIFO where chrt is found (a switch is not slowed by the
      // PCs' load); it forwards until the launcher stops it and then writes its counters.
      std::vector<std::string> args{"netns", "exec", namespaces->wire()};
      if (access("/usr/bin/chrt", X_OK) == 0) args.insert(args.end(), {"/usr/bin/chrt", "-f", std::to_string(kLinkPriority)});
      args.insert(args.end(), {(std::filesystem::path(bin_dir) / "hpt_link_fault").string(), "--a", namespaces->wire_a(),
                               "--b", namespaces->wire_b(), "--stats-file", (out / "link_fault_stats.json").string()});
      args.insert(args.end(), fault_args.begin(), fault_args.end());
      run.processes.push_back(MakeProcess("wire", "", args, false, 0, "", ip));
    }
    const std::vector<std::pair<std::string, std::string>> pcs{{"server", namespaces->server()},
                                                               {"client", namespaces->client()}};
    for (const auto& [pc, ns] : pcs) {
      std::vector<std::string> args{"netns", "exec", ns};
      if (pc == "server" && server_clock_offset_s != 0) {
        // The server PC's own clock: a time namespace, entered by its launcher and its children.
        args.insert(args.end(), {unshare, "--time", "--fork", "--monotonic", std::to_string(server_clock_offset_s)});
        std::printf("demo: the server PC's CLOCK_MONOTONIC runs %d s ahead of the client PC's (a time namespace)\n",
                    server_clock_offset_s);
      }
      args.insert(args.end(), {launch_app, "--bin-dir", bin_dir, "--host", pc, f_deploy.string()});
      run.processes.push_back(MakeProcess(pc + " PC", "", args, pc == "client",
                                          pc == "client" ? 700 : (fault_args.empty() ? 0 : 200), "", ip));
    }
    if (g_setup_signal.load() != 0) {
      std::printf("demo: signal %d: stopping\n", g_setup_signal.load());
      return 130;
    }
  } else if (auto s = hpt::apps::CheckApps(d, bin_dir); !s) {
    std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
    return 3;
  }

  // The monitor: on the client PC with --two-pc (this thread is in its namespace now).
  hpt::framework::ParticipantConfig monitor_cfg = two_pc ? pcfg_client : pcfg;
  if (secured) monitor_cfg = Secured(monitor_cfg, keystore, "demo_monitor");
  monitor_cfg.name = "demo_monitor";
  auto participant = hpt::framework::Participant::Create(monitor_cfg);
  if (!participant) {
    std::fprintf(stderr, "demo: %s\n", participant.error().ToString().c_str());
    return 2;
  }
  auto monitor = hpt::demo::SessionMonitor::Create(*participant);
  if (!monitor) {
    std::fprintf(stderr, "demo: %s\n", monitor.error().ToString().c_str());
    return 2;
  }
  // --console: the operator's console on this host, a participant of its own on the session's
  // domain, outside the real-time chain; up before the session starts.
  std::unique_ptr<hpt::console::Console> console;
  const bool interactive = isatty(STDIN_FILENO) != 0;
  if (with_console) {
    hpt::console::ConsoleOptions co;
    co.participant = monitor_cfg;
    co.participant.name = "hpt_console";
    co.bridge.camera = session->twin.camera;
    co.bridge.tob = session->twin.tob;
    co.bridge.save_directory = (out / "console").string();
    co.server.port = console_port;
    co.server.web_root = HPT_CONSOLE_WEB_ROOT;
    auto token = hpt::console::RandomToken();
    if (!token) {
      std::fprintf(stderr, "demo: --console: %s\n", token.error().ToString().c_str());
      return 1;
    }
    co.server.token = *token;
    auto c = hpt::console::Console::Start(std::move(co));
    if (!c) {
      std::fprintf(stderr, "demo: --console: %s\n", c.error().ToString().c_str());
      return 1;
    }
    console = std::move(*c);
    std::printf("demo: the console: %s (Foxglove: %s)\n", console->PageUrl().c_str(), console->WebSocketUrl().c_str());
    if (interactive) {
      std::printf("demo: open it in a browser, then press Enter to start the session\n");
      std::fflush(stdout);
      CatchStopSignals();
      WaitForEnter([&] { console->Poll(); });
      if (g_setup_signal.load() != 0) {
        std::printf("demo: signal %d: stopping\n", g_setup_signal.load());
        return 130;
      }
    }
  }
  std::string script_name = "operator path";
  for (const auto& e : EnumNames(hpt::sim_world::Script{})) {
    if (e.value != script.script) continue;
    script_name = std::string(e.name) + (e.value == hpt::sim_world::Script::kCsv ? " path" : "");
  }
  std::printf("demo: teaching the %s (%.0f mm/s) on DDS domain %d, pty %s; files into %s\n", script_name.c_str(),
              script.speed.speed_mm_s, domain, pty.c_str(), out.c_str());
  std::fflush(stdout);

  std::atomic<bool> finished{false};
  int launch_code = 0;
  std::thread launch([&] {
    launch_code = hpt::apps::RunDeployment(run, bin_dir);
    finished = true;
  });
  const auto start = std::chrono::steady_clock::now();
  auto next = start + std::chrono::seconds(1);
  bool timed_out = false;
  auto next_console_poll = start;
  while (!finished) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    if (console && now >= next_console_poll) {
      console->Poll();
      next_console_poll = now + std::chrono::milliseconds(100);
    }
    if (!timed_out && now - start > std::chrono::duration<double>(timeout_s)) {
      std::printf("demo: %.0f s passed: stopping the session\n", timeout_s);
      timed_out = true;
      kill(getpid(), SIGINT);  // the launcher's handler stops every process
    }
    if (now >= next) {
      next += std::chrono::seconds(1);
      const auto p = (*monitor)->Now();
      const char* phase = p.robot_states == 0 ? "starting"
                          : p.set_points > 0  ? "playback"
                          : p.points > 0      ? "teaching"
                                              : "locking on";
      std::printf("demo: %5.1f s | phase %-10s | cycle %6u | points %4zu | sources %u | %s | tracking error %7.2f mm%s%s\n",
                  std::chrono::duration<double>(now - start).count(), phase, p.cycle, p.points, p.sources,
                  ModeName(p.mode), p.position_error_mm, p.set_points ? " | set points " : "",
                  p.set_points ? std::to_string(p.set_points).c_str() : "");
      std::fflush(stdout);
    }
  }
  launch.join();

  if (namespaces) {
    const auto [tx, rx] = namespaces->ClientTrafficBytes();
    std::printf("demo: the veth between the PCs carried %lld bytes client -> server, %lld bytes server -> client\n", tx, rx);
  }
  hpt::demo::MonitorData data = (*monitor)->Snapshot();
  data.robot_stamp_lead_ns = acfg.adapter.stamp_at_sampling ? acfg.adapter.SamplingBeforeEndNs() : 0;
  auto taught = hpt::path_store::ReadPathCsv(out / "taught_path.csv");
  if (!taught) {
    std::printf("demo: no taught path (%s): the session stopped before saving one (launcher exit %d)\n",
                taught.error().ToString().c_str(), launch_code);
    return launch_code == 130 ? 130 : 1;
  }
  taught->of = session->path_store.recorder.record_of;  // the file does not say what it records
  const auto report = hpt::demo::Analyse(data, *taught, tool.X_F_T());
  const std::string layout =
      two_pc ? std::string(" on two PCs (veth, ") + (use_discovery_server ? "discovery server" : "unicast peers") +
                   (secured ? ", DDS Security" : ", plain DDS") + ")"
             : "";
  const std::string headline = launch_code == 0 ? "demo: the session finished" + layout
                                                : "demo: the session stopped early" + layout + " (launcher exit " +
                                                      std::to_string(launch_code) + "); see the client's last lines above";
  // The seam's geometry and the weld job of the taught path, next to it (path_job.h; the same
  // as `hpt_path_tool job taught_path.csv weld_job.json --calibration <session file>`).
  hpt::apps::PathJobRequest job_request;
  job_request.path_file = (out / "taught_path.csv").string();
  job_request.of = taught->of == hpt::path_store::PathOf::kG ? "G" : "P";
  job_request.calibration = {std::filesystem::absolute(session_path).string()};
  std::vector<std::string> job_lines;
  if (auto job = hpt::apps::MakePathJob(*taught, job_request, &job_lines)) {
    const auto job_file = out / "weld_job.json";
    if (auto w = hpt::seam::WriteWeldJob(job_file, *job); w) {
      for (const auto& l : job_lines) std::printf("demo: weld job: %s\n", l.c_str());
      std::printf("demo: weld job written to %s\n", job_file.c_str());
    } else {
      std::printf("demo: no weld job: %s\n", w.error().ToString().c_str());
    }
  } else {
    std::printf("demo: no weld job: %s\n", job.error().message.c_str());
  }
  auto summary = hpt::demo::WriteReport(out, report, headline);
  if (!summary) {
    std::fprintf(stderr, "demo: %s\n", summary.error().ToString().c_str());
    return 1;
  }
  std::printf("\n%s", hpt::ReadTextFile(out / "errors.txt").value_or("").c_str());
  std::printf("%s\n", hpt::ReadTextFile(out / "latency.txt").value_or("").c_str());
  std::printf("%s", summary->c_str());
  std::fflush(stdout);
  if (console) {
    console->Poll();  // the last points and breaks
    if (interactive && launch_code != 130) {
      std::printf("demo: the console keeps the session's last state at %s: press Enter to end it\n",
                  console->PageUrl().c_str());
      std::fflush(stdout);
      g_setup_signal.store(0);
      CatchStopSignals();
      WaitForEnter([&] { console->Poll(); });
    }
    std::printf("demo: the console stopped (%zu topics forwarded, %llu images dropped for slow browsers)\n",
                console->bridge().forwarded_topics().size(),
                static_cast<unsigned long long>(console->server().total_dropped_images()));
    console.reset();
  }
  return launch_code == 0 ? 0 : (launch_code == 130 ? 130 : 1);
}
