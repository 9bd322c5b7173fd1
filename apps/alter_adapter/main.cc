// hpt_alter_adapter: the server PC. Opens the ALTER serial line, brings DDCMP up, enters ALTER and
// answers every STATUS; publishes hpt::msg::RobotState and takes hpt::msg::FlangeScrew /
// hpt::msg::PathSetPoint over DDS, or drives the arm with an internal test pattern.
//
//   hpt_puma_sim --link /tmp/puma &
//   hpt_alter_adapter --device /tmp/puma                      (DDS, shm transport, domain 0)
//   hpt_alter_adapter --device /tmp/puma --pattern circle --duration-s 10 --no-dds
//   hpt_alter_adapter --device /tmp/puma --process-rt-priority 10   (the DDS threads under SCHED_FIFO 10,
//                                                                    the link loop at its own 20)
//
// Clock server. With DDS the adapter answers clock requests (hpt::framework::ClockSyncServer,
// server id 1 = kAdapterClockServerId, --clock-server-id; 0 turns it off) with this host's
// CLOCK_MONOTONIC, so that the vision client can put the robot states' stamps on its own clock
// and its screws' image stamps on this one. The adapter itself never maps a stamp: every stamp
// it checks is on its own clock (docs/architecture.md section 10, "Time across hosts").
//
// Exit codes: 0 done (ALTER left cleanly), 2 bad command line or config, 3 the device could not be
// opened (missing, permission, not a tty, unsupported baud rate), 4 DDS set-up failed.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <thread>

#include "hpt/cli/command_line.h"
#include "hpt/core/realtime.h"
#include "hpt/framework/clock_sync.h"
#include "hpt/puma_alter/alter_dds_shell.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"ALTER adapter: PUMA controller link and its DDS shell"};
  std::string config_path, device, pattern = "none", participant_path, suffix;
  int baud = 0, rt_priority = -1;
  double command_wait_ms = -1;
  int cpu = -2;
  double duration_s = 0, speed_mm_s = 20;
  bool no_dds = false;
  app.add_option("--config", config_path, "adapter config (YAML, keys of AdapterLinkConfig)");
  app.add_option("--device", device, "serial device or the emulator's link path");
  app.add_option("--baud", baud, "19200 or 38400 (default from the config: 38400)")
      ->check(hpt::cli::IsMember({19200, 38400}));
  app.add_option("--pattern", pattern, "internal command source: none, circle (a horizontal circle), line (back and forth)")
      ->check(hpt::cli::IsMember({"none", "circle", "line"}));
  app.add_option("--speed-mm-s", speed_mm_s, "pattern speed, mm/s")
      ->check(hpt::cli::Positive());
  app.add_option("--duration-s", duration_s, "stop after this long (0 = until SIGINT/SIGTERM)")
      ->check(hpt::cli::NonNegative());
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority of the link loop (0 = off; default 20)")
      ->check(hpt::cli::Range(0, 99));
  app.add_option("--cpu", cpu, "pin the link loop to this CPU (-1 = no pinning)")
      ->check(hpt::cli::Range(-1, 4095));
  int process_rt_priority = 0;
  app.add_option("--process-rt-priority", process_rt_priority,
                 "SCHED_FIFO priority of the process's other threads (the middleware's, which deliver the screws; "
                 "0 = normal scheduling); keep it below --rt-priority")
      ->check(hpt::cli::Range(0, 99));
  app.add_option("--command-wait-ms", command_wait_ms,
                 "longest wait after STATUS for the screw of this cycle's image (default from the config: 8; 0 = answer at once)")
      ->check(hpt::cli::NonNegative());
  app.add_option("--participant", participant_path, "DDS participant config (YAML); default shm, domain 0");
  app.add_option("--topic-suffix", suffix, "suffix for the robot topics (tests)");
  app.add_flag("--no-dds", no_dds, "run the link only (with --pattern as the command source)");
  int clock_server_id = static_cast<int>(hpt::framework::kAdapterClockServerId);
  app.add_option("--clock-server-id", clock_server_id,
                 "answer clock requests as this server id (the vision client's clock_sync.server_id; 0 = no clock server)")
      ->check(hpt::cli::Range(0, 1000000));
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  hpt::puma_alter::AdapterLinkConfig cfg;
  if (!config_path.empty()) {
    auto loaded = hpt::LoadConfig<hpt::puma_alter::AdapterLinkConfig>(config_path);
    if (!loaded) {
      std::fprintf(stderr, "alter_adapter: %s\n", loaded.error().message.c_str());
      return 2;
    }
    cfg = *loaded;
  }
  if (!device.empty()) cfg.device = device;
  if (baud != 0) cfg.adapter.profile.baud_bps = baud;
  if (rt_priority >= 0) cfg.realtime_priority = rt_priority;
  if (command_wait_ms >= 0) cfg.adapter.command_wait_ms = command_wait_ms;
  if (cpu >= -1) cfg.cpu = cpu;
  auto link = hpt::puma_alter::AdapterLink::Open(cfg);
  if (!link) {
    std::fprintf(stderr, "alter_adapter: %s\n", link.error().message.c_str());
    return link.error().code == hpt::ErrorCode::kInvalidConfig ? 2 : 3;
  }
  std::shared_ptr<hpt::framework::Participant> participant;
  std::unique_ptr<hpt::puma_alter::AlterDdsShell> shell;
  std::unique_ptr<hpt::framework::ClockSyncServer> clock_server;
  if (!no_dds) {
    hpt::framework::ParticipantConfig pcfg;
    pcfg.name = "alter_adapter";
    if (!participant_path.empty()) {
      auto p = hpt::LoadConfig<hpt::framework::ParticipantConfig>(participant_path);
      if (!p) {
        std::fprintf(stderr, "alter_adapter: %s\n", p.error().message.c_str());
        return 2;
      }
      pcfg = *p;
    }
    auto p = hpt::framework::Participant::Create(pcfg);
    if (!p) {
      std::fprintf(stderr, "alter_adapter: %s\n", p.error().message.c_str());
      return 4;
    }
    participant = *p;
    // With DDS Security on: every participant the security plugins refuse (no identity, another
    // CA, permissions that do not verify) gets one line, so that an intruder shows in the log.
    participant->SetRefusalObserver([](const hpt::framework::RefusedParticipant& r) {
      std::fprintf(stderr, "alter_adapter: security: refused participant '%s' (%s): %s\n", r.name.c_str(), r.guid.c_str(),
                   r.reason.c_str());
    });
    auto s = hpt::puma_alter::AlterDdsShell::Create(participant, link->get(), suffix);
    if (!s) {
      std::fprintf(stderr, "alter_adapter: %s\n", s.error().message.c_str());
      return 4;
    }
    shell = std::move(*s);
    if (clock_server_id > 0) {
      auto c = hpt::framework::ClockSyncServer::Create(participant, static_cast<std::uint32_t>(clock_server_id), suffix);
      if (!c) {
        std::fprintf(stderr, "alter_adapter: %s\n", c.error().message.c_str());
        return 4;
      }
      clock_server = std::move(*c);
    }
  }
  const std::string clock_note =
      clock_server ? ", clock server id " + std::to_string(clock_server_id) : (no_dds ? "" : ", no clock server");
  char adaptive[96] = "";
  if (cfg.adapter.adaptive_wait) {
    std::snprintf(adaptive, sizeof adaptive, " (longer when the screws come later, to at most %.2f ms)",
                  static_cast<double>(cfg.adapter.CommandWaitLimitNs()) * 1e-6);
  }
  std::printf("alter_adapter: %s at %d bps, %s%s, pattern %s, waits up to %.2f ms for each cycle's screw%s\n",
              cfg.device.c_str(), cfg.adapter.profile.baud_bps, no_dds ? "no DDS" : "DDS shell up", clock_note.c_str(),
              pattern.c_str(), static_cast<double>(cfg.adapter.CommandWaitNs()) * 1e-6, adaptive);
  std::fflush(stdout);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  // The middleware's threads and the shell's publisher, once set up (a start under SCHED_FIFO
  // would hold the CPUs from the serial line's kernel work: hpt/core/realtime.h,
  // MakeProcessRealtime); the link loop then takes its own, higher priority.
  (void)hpt::EnterRealtimeProcess("alter_adapter", process_rt_priority);
  hpt::puma_alter::AdapterLink* l = link->get();
  std::thread loop([l] { l->Run(); });
  const auto start = std::chrono::steady_clock::now();
  auto next_print = start + std::chrono::seconds(1);
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto now = std::chrono::steady_clock::now();
    const double t = std::chrono::duration<double>(now - start).count();
    if (duration_s > 0 && t >= duration_s) g_stop = true;
    if (pattern != "none") {
      // The test pattern is a world-frame screw, refreshed every 5 ms (fresh for every cycle).
      hpt::puma_alter::ScrewCommand cmd;
      cmd.world_frame = true;
      const double w = 2.0 * hpt::kPi / 8.0;  // one turn or one back-and-forth in 8 s
      if (pattern == "circle") cmd.v_mm_s = {-speed_mm_s * std::sin(w * t), speed_mm_s * std::cos(w * t), 0.0};
      else cmd.v_mm_s = {speed_mm_s * (std::sin(w * t) >= 0 ? 1.0 : -1.0), 0.0, 0.0};
      l->SetScrew(cmd);
    }
    if (now >= next_print) {
      const auto s = l->Stats();
      std::printf("alter_adapter: link %s alter %s statuses %llu commands %llu (same cycle %llu) stale %llu refused %llu "
                  "(non-finite %llu, not a rotation %llu, stamp %llu, other writer %llu) waits expired %llu late %llu wait %.2f ms "
                  "reconnects %llu NAKs sent %llu%s%s\n",
                  s.link_up ? "up" : "down", s.in_alter ? "in" : "out", static_cast<unsigned long long>(s.statuses),
                  static_cast<unsigned long long>(s.commands_used), static_cast<unsigned long long>(s.same_cycle),
                  static_cast<unsigned long long>(s.stale_commands), static_cast<unsigned long long>(s.commands.refused()),
                  static_cast<unsigned long long>(s.commands.non_finite),
                  static_cast<unsigned long long>(s.commands.not_a_rotation),
                  static_cast<unsigned long long>(s.commands.stale_stamp + s.commands.future_stamp),
                  static_cast<unsigned long long>(s.commands.other_writer),
                  static_cast<unsigned long long>(s.waits_expired), static_cast<unsigned long long>(s.late_commands),
                  static_cast<double>(s.wait_budget_ns) * 1e-6,
                  static_cast<unsigned long long>(s.reconnects), static_cast<unsigned long long>(s.naks_sent),
                  s.last_error.empty() ? "" : " last error: ", s.last_error.c_str());
      std::fflush(stdout);
      next_print += std::chrono::seconds(1);
    }
  }
  l->Stop();
  loop.join();
  if (clock_server) {
    std::printf("alter_adapter: clock server answered %llu requests\n",
                static_cast<unsigned long long>(clock_server->answered()));
  }
  if (shell) shell->Flush();
  std::printf("alter_adapter: left ALTER, %llu states published (%llu samples dropped behind the middleware)\n",
              static_cast<unsigned long long>(shell ? shell->published() : 0),
              static_cast<unsigned long long>(shell ? shell->dropped() : 0));
  return 0;
}
