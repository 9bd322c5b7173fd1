#include "launcher.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <set>
#include <thread>

namespace hpt::apps {

Status ProcessSpec::Validate() const {
  ConfigProblems p;
  p.Check(!name.empty(), "name", "must not be empty");
  p.Check(!app.empty() && app.find('/') == std::string::npos, "app", "'" + app + "' must be an app name such as puma_sim");
  p.Check(start_delay_ms >= 0 && start_delay_ms <= 60000, "start_delay_ms", ValueToString(start_delay_ms) + " is outside [0, 60000]");
  return p.ToStatus("process");
}

Status Deployment::Validate() const {
  ConfigProblems p;
  p.Check(!processes.empty(), "processes", "the deployment starts no process");
  std::set<std::string> names;
  bool any_wait = false;
  for (std::size_t i = 0; i < processes.size(); ++i) {
    p.Merge("processes[" + std::to_string(i) + "]", processes[i].Validate());
    p.Check(names.insert(processes[i].name).second, "processes[" + std::to_string(i) + "].name",
            "'" + processes[i].name + "' is used twice");
    any_wait = any_wait || processes[i].wait;
  }
  p.Check(any_wait || processes.empty(), "processes", "no process is marked wait: true, so the launch would never end");
  p.Check(stop_grace_ms >= 0 && stop_grace_ms <= 60000, "stop_grace_ms", ValueToString(stop_grace_ms) + " is outside [0, 60000]");
  return p.ToStatus("deployment " + name);
}

Status CheckApps(const Deployment& d, const std::filesystem::path& bin_dir) {
  for (const auto& p : d.processes) {
    const auto path = bin_dir / ("hpt_" + p.app);
    if (access(path.c_str(), X_OK) != 0) {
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
  const std::string path = (bin_dir / ("hpt_" + c.spec->app)).string();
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
    if (c.running) kill(c.pid, SIGINT);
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
      kill(c.pid, SIGKILL);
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

  std::vector<Child> children(d.processes.size());
  for (std::size_t i = 0; i < d.processes.size(); ++i) {
    children[i].spec = &d.processes[i];
    if (d.processes[i].start_delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(d.processes[i].start_delay_ms));
    if (g_signal.load() != 0 || !StartChild(children[i], bin_dir)) {
      StopAll(children, d.stop_grace_ms);
      return g_signal.load() != 0 ? 130 : 1;
    }
    std::printf("launch: started %s (pid %d): hpt_%s\n", d.processes[i].name.c_str(), children[i].pid, d.processes[i].app.c_str());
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
    bool waiting = false;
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
