#pragma once
/// @file
/// The launcher: starts a described set of processes (a deployment file), prefixes and forwards
/// their output, watches them, and stops them all on Ctrl-C, on the first failure, or once every
/// process marked `wait` has finished.
///
/// A deployment may name the hosts it runs on (`hosts:`, each with the participant file its
/// processes use) and give each process its `host:`; one launcher then runs one host's part
/// (SelectHost, `hpt_launch --host NAME FILE`), and a launcher on each host runs the whole.

#include <filesystem>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"

namespace hpt::apps {

/// One process of a deployment: an HumanPT app (`app`) or any other program (`command`).
struct ProcessSpec {
  std::string name;               ///< label of its output lines, unique in the deployment
  std::string app;                ///< an HumanPT app: runs <bin dir>/hpt_<app>; empty with `command`
  std::vector<std::string> args;  ///< its arguments
  bool wait = false;              ///< the launch ends (successfully) when every `wait` process exits 0
  int start_delay_ms = 0;         ///< delay after the previous process started, [0, 60000]
  /// The host it runs on: one of the deployment's `hosts`; empty when the deployment names none.
  std::string host;
  /// A program that is not an HumanPT app (e.g. `fastdds`), instead of `app`: a name found on
  /// PATH, or a path. It gets no `--participant`.
  std::string command;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("name", &name);
    a->Visit("app", &app);
    a->Visit("command", &command);
    a->Visit("args", &args);
    a->Visit("wait", &wait);
    a->Visit("start_delay_ms", &start_delay_ms);
    a->Visit("host", &host);
  }
  Status Validate() const;
};

/// A host of a deployment (one PC of a two-PC cell).
struct HostSpec {
  std::string name;         ///< the name processes give as `host`, unique
  /// Participant file (ParticipantConfig YAML) its HumanPT apps get as `--participant`, unless a
  /// process passes its own; relative paths are relative to the launcher's working directory.
  std::string participant;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("name", &name);
    a->Visit("participant", &participant);
  }
};

/// A deployment file.
struct Deployment {
  std::string name = "deployment";
  /// The hosts it runs on; empty: one host, every process started by one launcher.
  std::vector<HostSpec> hosts;
  std::vector<ProcessSpec> processes;
  /// Time a process gets between SIGINT and SIGKILL when the launch stops, ms.
  int stop_grace_ms = 3000;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("name", &name);
    a->Visit("hosts", &hosts);
    a->Visit("processes", &processes);
    a->Visit("stop_grace_ms", &stop_grace_ms);
  }
  /// Every problem at once, by field: names, apps or commands, delays; with `hosts`, each host's
  /// name and participant file, and every process's `host` one of them; without, no process
  /// names a host and at least one is marked `wait` (with hosts, a host without a `wait`
  /// process, such as a robot-side PC, runs until it is stopped).
  Status Validate() const;
};

/// The part of a deployment that runs on `host`: its processes, each HumanPT app given
/// `--participant <the host's file>` unless its args already hold `--participant`. With an
/// empty `host`: the deployment itself when it names no hosts. Errors: `host` names none of
/// the deployment's hosts (the message lists them); an empty `host` for a deployment with hosts.
Expected<Deployment> SelectHost(const Deployment& d, const std::string& host);

/// The path a process runs: <bin_dir>/hpt_<app>, or its `command` resolved on PATH (a command
/// holding '/' is taken as is). Empty when the command is not found.
std::filesystem::path ProgramPath(const ProcessSpec& p, const std::filesystem::path& bin_dir);

/// Checks that every process's program exists and is executable: apps in `bin_dir`, commands on
/// PATH (the error names the process and the missing path or command).
Status CheckApps(const Deployment& d, const std::filesystem::path& bin_dir);

/// Runs the deployment; returns the launcher's exit code (0 all `wait` processes succeeded,
/// 1 a process failed, 130 stopped by a signal). Without a `wait` process it runs until a
/// signal or a failure. Arguments are literal (no `${OUT}`-style expansion). Stopping sends
/// SIGINT, then after `stop_grace_ms` SIGKILL, to each process's group (each process leads
/// its own), so that a command's own children stop with it.
int RunDeployment(const Deployment& d, const std::filesystem::path& bin_dir);

}  // namespace hpt::apps
