#pragma once
/// @file
/// The launcher: starts a described set of processes (a deployment file), prefixes and forwards
/// their output, watches them, and stops them all on Ctrl-C, on the first failure, or once every
/// process marked `wait` has finished.

#include <filesystem>
#include <string>
#include <vector>

#include "hpt/core/config.h"

namespace hpt::apps {

/// One process of a deployment.
struct ProcessSpec {
  std::string name;               ///< label of its output lines, unique in the deployment
  std::string app;                ///< an HumanPT app: runs <bin dir>/hpt_<app>
  std::vector<std::string> args;  ///< its arguments
  bool wait = false;              ///< the launch ends (successfully) when every `wait` process exits 0
  int start_delay_ms = 0;         ///< delay after the previous process started, [0, 60000]

  template <typename A>
  void Serialize(A* a) {
    a->Visit("name", &name);
    a->Visit("app", &app);
    a->Visit("args", &args);
    a->Visit("wait", &wait);
    a->Visit("start_delay_ms", &start_delay_ms);
  }
  Status Validate() const;
};

/// A deployment file.
struct Deployment {
  std::string name = "deployment";
  std::vector<ProcessSpec> processes;
  /// Time a process gets between SIGINT and SIGKILL when the launch stops, ms.
  int stop_grace_ms = 3000;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("name", &name);
    a->Visit("processes", &processes);
    a->Visit("stop_grace_ms", &stop_grace_ms);
  }
  Status Validate() const;
};

/// Checks that every app exists in `bin_dir` (error names the process and the missing path).
Status CheckApps(const Deployment& d, const std::filesystem::path& bin_dir);

/// Runs the deployment; returns the launcher's exit code (0 all `wait` processes succeeded,
/// 1 a process failed, 130 stopped by a signal). `${OUT}`-style tokens are not expanded: the
/// deployment file holds literal arguments, and `extra_args` are appended to every process
/// whose app equals `extra_args_app` (empty: none).
int RunDeployment(const Deployment& d, const std::filesystem::path& bin_dir);

}  // namespace hpt::apps
