#include "hpt/testing/process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

#include "hpt/testing/env.h"

extern char** environ;

namespace hpt::testing {

// posix_spawn (glibc: clone with CLONE_VM | CLONE_VFORK) rather than fork: a fork write-protects
// every private page of this process until the child execs, and each page this process writes
// afterwards faults once more. A test that prepared its receive buffers before starting a
// publisher process would pay that fault on every page of every sample it stores (about 75 per
// 300 KB image, up to a millisecond on this machine's virtual CPUs).
Process Process::Start(const std::vector<std::string>& argv, const std::vector<std::string>& env) {
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) std::abort();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDERR_FILENO);
  // The environment: this process's, with each "K=V" of `env` replacing K.
  std::vector<std::string> entries;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string key = entry.substr(0, entry.find('=') + 1);
    bool replaced = false;
    for (const auto& kv : env) replaced = replaced || kv.rfind(key, 0) == 0;
    if (!replaced) entries.push_back(entry);
  }
  entries.insert(entries.end(), env.begin(), env.end());
  std::vector<char*> envp;
  for (auto& e : entries) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    const std::string message = "cannot exec " + argv[0] + ": " + std::strerror(rc) + "\n";
    (void)!write(pipe_fds[1], message.data(), message.size());
    close(pipe_fds[1]);
    return Process(-1, pipe_fds[0]);
  }
  close(pipe_fds[1]);
  return Process(pid, pipe_fds[0]);
}

Process::Process(Process&& other) noexcept
    : pid_(other.pid_), out_fd_(other.out_fd_), output_(std::move(other.output_)) {
  other.pid_ = -1;
  other.out_fd_ = -1;
}

namespace {

// SIGTERM, then SIGKILL if `pid` has not ended `grace` later; reaps it. Its wait status.
int Stop(pid_t pid, std::chrono::milliseconds grace) {
  int status = 0;
  kill(pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return status;
}

constexpr std::chrono::milliseconds kStopGrace{5000};

}  // namespace

Process::~Process() {
  if (pid_ > 0) Stop(pid_, kStopGrace);
  if (out_fd_ >= 0) close(out_fd_);
}

void Process::Drain(std::string* out, int timeout_ms) {
  pollfd p{out_fd_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return;
  char buf[4096];
  const ssize_t n = read(out_fd_, buf, sizeof(buf));
  if (n > 0) out->append(buf, static_cast<std::size_t>(n));
}

void Process::Signal(int sig) {
  if (pid_ > 0) kill(pid_, sig);
}

ProcessResult Process::Wait(std::chrono::milliseconds timeout) {
  ProcessResult r;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  if (pid_ < 0) {  // never started (the output says why), or already waited for
    Drain(&output_, 0);
    r.output = output_;
    r.exit_code = 127;  // as a shell reports a command it could not run
    return r;
  }
  while (true) {
    Drain(&output_, 20);
    const pid_t w = waitpid(pid_, &status, WNOHANG);
    if (w == pid_) break;
    if (std::chrono::steady_clock::now() > deadline) {
      status = Stop(pid_, kStopGrace);
      r.timed_out = true;
      break;
    }
  }
  // Whatever is still buffered in the pipe.
  for (int i = 0; i < 100; ++i) {
    const std::size_t before = output_.size();
    Drain(&output_, 0);
    if (output_.size() == before) break;
  }
  pid_ = -1;
  r.output = output_;
  if (r.timed_out) {
    r.exit_code = -1;
  } else if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.exit_code = 128 + WTERMSIG(status);
  }
  return r;
}

ProcessResult RunProcess(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                         const std::vector<std::string>& env) {
  return Process::Start(argv, env).Wait(timeout);
}

std::string AppPath(const std::string& name) { return (BinaryDir() / "bin" / ("hpt_" + name)).string(); }

std::map<std::string, double> ReadMetrics(const std::filesystem::path& file) {
  std::map<std::string, double> m;
  std::ifstream in(file);
  std::string key;
  double value = 0;
  while (in >> key >> value) m[key] = value;
  return m;
}

}  // namespace hpt::testing
