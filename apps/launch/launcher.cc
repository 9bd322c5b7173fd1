#include "launcher.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <thread>

namespace hpt::apps {

Status ProcessSpec::Validate() const {
  ConfigProblems p;
  p.Check(!name.empty(), "name", "must not be empty");
  if (command.empty()) {
    p.Check(!app.empty() && app.find('/') == std::string::npos, "app",
            "'" + app + "' must be an app name such as puma_sim (or give a command instead)");
  } else {
    p.Check(app.empty(), "command", "'" + command + "' and app '" + app + "' are both given: a process runs one of them");
  }
  p.Check(start_delay_ms >= 0 && start_delay_ms <= 60000, "start_delay_ms", ValueToString(start_delay_ms) + " is outside [0, 60000]");
  return p.ToStatus("process");
}

namespace {

std::string HostList(const Deployment& d) {
  std::string s;
  for (const auto& h : d.hosts) s += (s.empty() ? "" : ", ") + h.name;
  return s;
}

}  // namespace

Status Deployment::Validate() const {
  ConfigProblems p;
  p.Check(!processes.empty(), "processes", "the deployment starts no process");
  std::set<std::string> host_names;
  for (std::size_t i = 0; i < hosts.size(); ++i) {
    const std::string field = "hosts[" + std::to_string(i) + "]";
    p.Check(!hosts[i].name.empty(), field + ".name", "must not be empty");
    p.Check(host_names.insert(hosts[i].name).second, field + ".name", "'" + hosts[i].name + "' is used twice");
    p.Check(!hosts[i].participant.empty(), field + ".participant", "host '" + hosts[i].name + "' needs a participant file");
  }
  std::set<std::string> names;
  bool any_wait = false;
  for (std::size_t i = 0; i < processes.size(); ++i) {
    const std::string field = "processes[" + std::to_string(i) + "]";
    p.Merge(field, processes[i].Validate());
    p.Check(names.insert(processes[i].name).second, field + ".name", "'" + processes[i].name + "' is used twice");
    if (hosts.empty()) {
      p.Check(processes[i].host.empty(), field + ".host",
              "'" + processes[i].host + "' names a host, but the deployment lists no hosts");
    } else {
      p.Check(host_names.count(processes[i].host) == 1, field + ".host",
              "'" + processes[i].host + "' is not one of the deployment's hosts (" + HostList(*this) + ")");
    }
    any_wait = any_wait || processes[i].wait;
  }
  p.Check(any_wait || processes.empty() || !hosts.empty(), "processes",
          "no process is marked wait: true, so the launch would never end");
  p.Check(stop_grace_ms >= 0 && stop_grace_ms <= 60000, "stop_grace_ms", ValueToString(stop_grace_ms) + " is outside [0, 60000]");
  return p.ToStatus("deployment " + name);
}

Expected<Deployment> SelectHost(const Deployment& d, const std::string& host) {
  if (host.empty()) {
    if (!d.hosts.empty()) {
      return MakeError(ErrorCode::kInvalidArgument, "deployment " + d.name + " runs on the hosts " + HostList(d) +
                                                        ": choose the part of this machine with --host NAME");
    }
    return d;
  }
  const HostSpec* spec = nullptr;
  for (const auto& h : d.hosts) {
    if (h.name == host) spec = &h;
  }
  if (spec == nullptr) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "--host '" + host + "' is not a host of deployment " + d.name +
                         (d.hosts.empty() ? std::string(" (it lists no hosts)") : " (its hosts: " + HostList(d) + ")"));
  }
  Deployment part = d;
  part.name = d.name + " on " + host;
  part.processes.clear();
  for (const auto& p : d.processes) {
    if (p.host != host) continue;
    ProcessSpec q = p;
    bool has_participant = false;
    for (const auto& a : q.args) has_participant = has_participant || a == "--participant";
    if (q.command.empty() && !has_participant) {
      q.args.push_back("--participant");
      q.args.push_back(spec->participant);
    }
    part.processes.push_back(std::move(q));
  }
  if (part.processes.empty()) {
    return MakeError(ErrorCode::kInvalidArgument, "deployment " + d.name + " runs no process on host '" + host + "'");
  }
  return part;
}

std::filesystem::path ProgramPath(const ProcessSpec& p, const std::filesystem::path& bin_dir) {
  if (p.command.empty()) return bin_dir / ("hpt_" + p.app);
  if (p.command.find('/') != std::string::npos) return p.command;
  const char* path_env = std::getenv("PATH");
  const std::string path = path_env != nullptr ? path_env : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t colon = std::min(path.find(':', start), path.size());
    const std::string dir = path.substr(start, colon - start);
    const std::filesystem::path candidate = std::filesystem::path(dir.empty() ? "." : dir) / p.command;
    if (access(candidate.c_str(), X_OK) == 0 && !std::filesystem::is_directory(candidate)) return candidate;
    start = colon + 1;
  }
  return {};
}

Status CheckApps(const Deployment& d, const std::filesystem::path& bin_dir) {
  for (const auto& p : d.processes) {
    const auto path = ProgramPath(p, bin_dir);
    if (!p.command.empty() && path.empty()) {
      const char* path_env = std::getenv("PATH");
      return MakeError(ErrorCode::kNotFound, "process '" + p.name + "' runs command '" + p.command +
                                                 "', which is not an executable on PATH (" +
                                                 (path_env != nullptr ? path_env : "") + ")");
    }
    if (access(path.c_str(), X_OK) != 0) {
      if (!p.command.empty()) {
        return MakeError(ErrorCode::kNotFound, "process '" + p.name + "' runs command '" + p.command +
                                                   "', which does not exist or is not executable");
      }
      return MakeError(ErrorCode::kNotFound, "process '" + p.name + "' names app '" + p.app + "', but " + path.string() +
                                                 " does not exist or is not executable");
    }
  }
  return Ok();
}

namespace {

std::atomic<int> g_signal{0};
extern "C" void OnSignal(int sig) { g_signal.store(sig); }

struct Child {
  const ProcessSpec* spec = nullptr;
  pid_t pid = -1;
  int out_fd = -1;
  std::string partial;  // an output line not yet ended
  bool running = false;
  int exit_code = 0;
};

void ForwardOutput(Child& c, bool flush) {
  char buf[4096];
  while (true) {
    const ssize_t n = read(c.out_fd, buf, sizeof(buf));
    if (n <= 0) break;
    c.partial.append(buf, static_cast<std::size_t>(n));
  }
  std::size_t start = 0;
  for (std::size_t nl; (nl = c.partial.find('\n', start)) != std::string::npos; start = nl + 1) {
    std::printf("[%s] %.*s\n", c.spec->name.c_str(), static_cast<int>(nl - start), c.partial.data() + start);
  }
  c.partial.erase(0, start);
  if (flush && !c.partial.empty()) {
    std::printf("[%s] %s\n", c.spec->name.c_str(), c.partial.c_str());
    c.partial.clear();
  }
  std::fflush(stdout);
}

bool StartChild(Child& c, const std::filesystem::path& bin_dir) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return false;
  const std::string path = ProgramPath(*c.spec, bin_dir).string();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);  // its own group: a terminal's Ctrl-C reaches the launcher, which forwards it
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    std::vector<char*> argv{const_cast<char*>(path.c_str())};
    for (const auto& a : c.spec->args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "cannot start %s: %s\n", path.c_str(), std::strerror(errno));
    _exit(127);
  }
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return false;
  }
  setpgid(pid, pid);  // as the child does: the group exists before the launcher signals it
  close(fds[1]);
  fcntl(fds[0], F_SETFL, O_NONBLOCK);
  c.pid = pid;
  c.out_fd = fds[0];
  c.running = true;
  return true;
}

void Reap(std::vector<Child>& children, bool block) {
  for (auto& c : children) {
    if (!c.running) continue;
    int status = 0;
    if (waitpid(c.pid, &status, block ? 0 : WNOHANG) == c.pid) {
      c.running = false;
      c.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      ForwardOutput(c, true);
    }
  }
}

void StopAll(std::vector<Child>& children, int grace_ms) {
  for (auto& c : children) {
    if (c.running) kill(-c.pid, SIGINT);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(grace_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    for (auto& c : children) {
      if (c.running) ForwardOutput(c, false);
    }
    Reap(children, false);
    bool any = false;
    for (const auto& c : children) any = any || c.running;
    if (!any) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (auto& c : children) {
    if (c.running) {
      std::printf("launch: %s did not stop within %d ms: killed\n", c.spec->name.c_str(), grace_ms);
      kill(-c.pid, SIGKILL);
    }
  }
  Reap(children, true);
}

}  // namespace

int RunDeployment(const Deployment& d, const std::filesystem::path& bin_dir) {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  bool any_wait = false;
  for (const auto& p : d.processes) any_wait = any_wait || p.wait;
  std::vector<Child> children(d.processes.size());
  for (std::size_t i = 0; i < d.processes.size(); ++i) {
    children[i].spec = &d.processes[i];
    if (d.processes[i].start_delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(d.processes[i].start_delay_ms));
    if (g_signal.load() != 0 || !StartChild(children[i], bin_dir)) {
      StopAll(children, d.stop_grace_ms);
      return g_signal.load() != 0 ? 130 : 1;
    }
    const std::string program = d.processes[i].command.empty() ? "hpt_" + d.processes[i].app : d.processes[i].command;
    std::printf("launch: started %s (pid %d): %s\n", d.processes[i].name.c_str(), children[i].pid, program.c_str());
  }

  while (true) {
    std::vector<pollfd> fds;
    for (auto& c : children) {
      if (c.running) fds.push_back({c.out_fd, POLLIN, 0});
    }
    poll(fds.data(), fds.size(), 50);
    for (auto& c : children) {
      if (c.running) ForwardOutput(c, false);
    }
    Reap(children, false);

    if (g_signal.load() != 0) {
      std::printf("launch: signal %d: stopping every process\n", g_signal.load());
      StopAll(children, d.stop_grace_ms);
      return 130;
    }
    for (const auto& c : children) {
      if (!c.running && c.exit_code != 0) {
        std::printf("launch: %s failed with exit code %d: stopping every process\n", c.spec->name.c_str(), c.exit_code);
        StopAll(children, d.stop_grace_ms);
        return 1;
      }
    }
    // Without a `wait` process (a robot-side PC) the launch runs until a signal or a failure.
    bool waiting = !any_wait;
    for (const auto& c : children) waiting = waiting || (c.spec->wait && c.running);
    if (!waiting) {
      StopAll(children, d.stop_grace_ms);
      for (const auto& c : children) {
        if (c.spec->wait && c.exit_code != 0) return 1;
      }
      std::printf("launch: %s finished\n", d.name.c_str());
      return 0;
    }
  }
}

}  // namespace hpt::apps
