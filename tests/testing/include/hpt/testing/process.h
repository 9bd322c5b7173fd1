#pragma once
/// @file
/// Child processes for system tests: run a program to completion with a timeout, or start it in
/// the background and wait for it later. Output (stdout and stderr together) is captured.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace hpt::testing {

/// How a child ended.
struct ProcessResult {
  int exit_code = -1;     ///< exit status, or 128 + signal number; -1 if it was killed on timeout
  bool timed_out = false;
  std::string output;     ///< stdout and stderr, interleaved
};

/// A started child process. Destroying it stops the child if it still runs: SIGTERM, and SIGKILL
/// only if it has not ended 5 s later (the apps stop on SIGTERM and close their DDS participants;
/// a killed DDS process can spoil its domain's shared-memory ports, env.h ReservedDomainId, and a
/// killed launcher or demo leaves its own children running).
class Process {
 public:
  /// Starts `argv[0]` (a path) with the given arguments (posix_spawn); extra environment entries
  /// "K=V" replace this process's. A program that cannot be started gives exit code 127 and
  /// "cannot exec <path>: <reason>" as its output.
  static Process Start(const std::vector<std::string>& argv, const std::vector<std::string>& env = {});
  Process(Process&& other) noexcept;
  Process& operator=(Process&&) = delete;
  ~Process();

  /// Waits for the child to end, at most `timeout`; on timeout it is stopped as by the destructor.
  ProcessResult Wait(std::chrono::milliseconds timeout);
  /// Sends a signal.
  void Signal(int sig);
  pid_t pid() const { return pid_; }

 private:
  Process(pid_t pid, int out_fd) : pid_(pid), out_fd_(out_fd) {}
  void Drain(std::string* out, int timeout_ms);
  pid_t pid_ = -1;  // -1: not started (the output holds why) or waited for
  int out_fd_ = -1;
  std::string output_;
};

/// Start + Wait.
ProcessResult RunProcess(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                         const std::vector<std::string>& env = {});

/// The path of an app built by this tree (build/<preset>/bin/hpt_<name>).
std::string AppPath(const std::string& name);

/// An app's "key value" metrics file (hpt_demo's metrics.txt): one number per key. A missing or
/// unreadable file gives an empty map (the test's lookup of a key then fails, naming it).
std::map<std::string, double> ReadMetrics(const std::filesystem::path& file);

}  // namespace hpt::testing
