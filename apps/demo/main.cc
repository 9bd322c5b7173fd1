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
//
// Exit codes: 0 the session finished, 1 it stopped early (the reason is printed), 2 bad command
// line or config, 3 an app is missing, 130 interrupted.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "../launch/launcher.h"
#include "hpt/cli/command_line.h"
#include "hpt/core/config.h"
#include "hpt/framework/participant.h"
#include "hpt/path_store/path.h"
#include "hpt/puma_alter/adapter_link.h"
#include "monitor.h"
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
    default: return "?";
  }
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"HumanPT demo: teach the trapezium by showing, then play it back on the emulated PUMA 761"};
  std::string out_dir = "out/demo", session_path = std::string(HPT_CONFIG_DIR) + "/deploy/teach_demo_session.yaml";
  std::string bin_dir, path_kind, csv_file;
  double length_mm = -1, speed_mm_s = -1, scale = -1, timeout_s = 400;
  int domain = -1;
  bool no_playback = false;
  app.add_option("--out", out_dir, "output folder (created)");
  app.add_option("--session", session_path, "session file (keys of SessionConfig)");
  app.add_option("--path", path_kind,
                 "operator path: trapezium, arc, stationary, line, csv (default from the session file)");
  app.add_option("--csv", csv_file, "timed poses of the TOB for --path csv (time_s,x_mm,...,roll_deg)");
  app.add_option("--length-mm", length_mm, "teach only the first L mm of the path (0 = all)");
  app.add_option("--speed-mm-s", speed_mm_s, "operator speed, mm/s");
  app.add_option("--scale", scale, "scale the operator's path (large values leave the robot's reach)");
  app.add_option("--domain", domain, "DDS domain id (default: one derived from this process id)");
  app.add_option("--timeout-s", timeout_s, "stop everything after this long, s");
  app.add_option("--bin-dir", bin_dir, "folder of the hpt_* apps (default: this program's folder)");
  app.add_flag("--no-playback", no_playback, "teach only");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (bin_dir.empty()) bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();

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
  for (const char* f : {"taught_path.txt", "taught_path.csv", "played_path.csv", "summary.txt", "metrics.txt"}) {
    std::filesystem::remove(out / f, ec);
  }

  // The session's files: session, participant, adapter (its tool = the playback tool), deployment.
  if (domain < 0) domain = 100 + static_cast<int>(getpid() % 100);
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
  for (auto s : {hpt::SaveConfig(f_session, *session), hpt::SaveConfig(f_part, pcfg), hpt::SaveConfig(f_adapter, acfg)}) {
    if (!s) {
      std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
      return 2;
    }
  }
  hpt::apps::Deployment d;
  d.name = "teach demo";
  d.stop_grace_ms = 4000;
  d.processes.push_back({"robot", "puma_sim", {"--link", pty, "--rt-priority", std::to_string(kLinkPriority)}, false, 0});
  const std::string chain = std::to_string(kChainPriority);
  d.processes.push_back({"server", "alter_adapter",
                         {"--device", pty, "--config", f_adapter.string(), "--participant", f_part.string(),
                          "--process-rt-priority", chain},
                         false, 700});
  d.processes.push_back({"world", "world",
                         {"--config", f_session.string(), "--participant", f_part.string(), "--rt-priority", chain}, false, 0});
  d.processes.push_back({"client", "client",
                         {"--config", f_session.string(), "--participant", f_part.string(), "--out", out.string(),
                          "--rt-priority", chain},
                         true, 0});
  if (auto s = hpt::SaveConfig(f_deploy, d); !s) {
    std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
    return 2;
  }
  if (auto s = hpt::apps::CheckApps(d, bin_dir); !s) {
    std::fprintf(stderr, "demo: %s\n", s.error().ToString().c_str());
    return 3;
  }

  pcfg.name = "demo_monitor";
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "demo: %s\n", participant.error().ToString().c_str());
    return 2;
  }
  auto monitor = hpt::demo::SessionMonitor::Create(*participant);
  if (!monitor) {
    std::fprintf(stderr, "demo: %s\n", monitor.error().ToString().c_str());
    return 2;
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
    launch_code = hpt::apps::RunDeployment(d, bin_dir);
    finished = true;
  });
  const auto start = std::chrono::steady_clock::now();
  auto next = start + std::chrono::seconds(1);
  bool timed_out = false;
  while (!finished) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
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

  const hpt::demo::MonitorData data = (*monitor)->Snapshot();
  auto taught = hpt::path_store::ReadPathCsv(out / "taught_path.csv");
  if (!taught) {
    std::printf("demo: no taught path (%s): the session stopped before saving one (launcher exit %d)\n",
                taught.error().ToString().c_str(), launch_code);
    return launch_code == 130 ? 130 : 1;
  }
  taught->of = session->path_store.recorder.record_of;  // the file does not say what it records
  const auto report = hpt::demo::Analyse(data, *taught, tool.X_F_T(), session->path_store.recorder.recording_delay_cycles);
  const std::string headline = launch_code == 0 ? "demo: the session finished"
                                                : "demo: the session stopped early (launcher exit " +
                                                      std::to_string(launch_code) + "); see the client's last lines above";
  auto summary = hpt::demo::WriteReport(out, report, headline);
  if (!summary) {
    std::fprintf(stderr, "demo: %s\n", summary.error().ToString().c_str());
    return 1;
  }
  std::printf("\n%s", hpt::ReadTextFile(out / "errors.txt").value_or("").c_str());
  std::printf("%s\n", hpt::ReadTextFile(out / "latency.txt").value_or("").c_str());
  std::printf("%s", summary->c_str());
  std::fflush(stdout);
  return launch_code == 0 ? 0 : (launch_code == 130 ? 130 : 1);
}
