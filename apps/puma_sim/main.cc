// hpt_puma_sim: the PUMA 761 controller's ALTER port on a pseudo-terminal.
//
//   hpt_puma_sim --link /tmp/puma                       (38 400 bps, the profile's defaults)
//   hpt_puma_sim --link /tmp/puma --baud 19200 --fault bad_crc@100 --fault hang_up@300:500
//   hpt_puma_sim --config sim.yaml --duration-s 30
//   hpt_puma_sim --link /tmp/puma --console             (stdin: "enter" / "leave" ALTER)
//
// The controller's program enters ALTER when the DDCMP link comes up (alter_entry link_up, the
// default; emulator.h); with --console the operator can also enter ALTER again after a hold, or
// leave it, by typing "enter" or "leave" on standard input.
//
// It prints the device the adapter should open, runs the 28 ms ALTER cycle with the arm model,
// publishes the true flange pose of every cycle on hpt/sim/flange (unless --no-dds), and prints a
// summary line every second and at the end. Exit codes: 0 done, 2 bad command line
// or config, 3 the pseudo-terminal could not be made.
#include <atomic>
#include <cctype>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include "hpt/cli/command_line.h"
#include "hpt/core/state_vector.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/sim.h"
#include "hpt/puma_alter/emulator.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

// "kind@cycle[:value]": value is duration_ms (hang_up), delay_ms (delay_status), count
// (drop_correction) or garbage_bytes (garbage).
hpt::Expected<hpt::puma_alter::FaultSpec> ParseFault(const std::string& text) {
  using hpt::puma_alter::FaultKind;
  const auto at = text.find('@');
  if (at == std::string::npos) {
    return hpt::MakeError(hpt::ErrorCode::kInvalidArgument, "--fault '" + text + "': expected kind@cycle[:value]");
  }
  const std::string kind = text.substr(0, at);
  hpt::puma_alter::FaultSpec f;
  bool known = false;
  for (const auto& e : EnumNames(FaultKind{})) {
    if (kind == e.name) {
      f.kind = e.value;
      known = true;
    }
  }
  if (!known) return hpt::MakeError(hpt::ErrorCode::kInvalidArgument, "--fault '" + text + "': unknown kind '" + kind + "'");
  std::string rest = text.substr(at + 1);
  std::string value;
  if (const auto colon = rest.find(':'); colon != std::string::npos) {
    value = rest.substr(colon + 1);
    rest = rest.substr(0, colon);
  }
  try {
    f.cycle = std::stoll(rest);
    if (!value.empty()) {
      const double v = std::stod(value);
      switch (f.kind) {
        case FaultKind::kHangUp: f.duration_ms = v; break;
        case FaultKind::kDelayStatus: f.delay_ms = v; break;
        case FaultKind::kDropCorrection: f.count = static_cast<int>(v); break;
        case FaultKind::kGarbage: f.garbage_bytes = static_cast<int>(v); break;
        default: break;
      }
    }
  } catch (const std::exception&) {
    return hpt::MakeError(hpt::ErrorCode::kInvalidArgument, "--fault '" + text + "': cycle and value must be numbers");
  }
  if (hpt::Status s = f.Validate(); !s) return s.error();
  return f;
}

void PrintSummary(const hpt::puma_alter::EmulatorSnapshot& s) {
  const auto sv = hpt::ToStateVector(s.X_W_F);
  std::printf("puma_sim: cycle %lld link %s alter %s%s missed %llu (in a row %d) holds %llu refusals %llu NAKs %llu/%llu "
              "flange %s\n",
              static_cast<long long>(s.cycle), s.link_running ? "up" : "down", s.in_alter ? "in" : "out",
              s.error ? " ERROR" : "", static_cast<unsigned long long>(s.all_missed), s.consecutive_missed,
              static_cast<unsigned long long>(s.holds), static_cast<unsigned long long>(s.refusals),
              static_cast<unsigned long long>(s.naks_sent), static_cast<unsigned long long>(s.naks_received),
              hpt::ToString(sv, 2).c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"PUMA 761 controller emulator: the ALTER port on a pseudo-terminal"};
  std::string config_path, link_path;
  int baud = 0;
  int rt_priority = -1;
  int cpu = -2;
  std::string line_writes;
  double duration_s = 0;
  bool no_pace = false;
  std::vector<std::string> faults;
  app.add_option("--config", config_path, "emulator config (YAML, keys of EmulatorConfig)");
  app.add_option("--link", link_path, "make PATH a symlink to the pseudo-terminal slave");
  app.add_option("--baud", baud, "line rate, 19200 or 38400 (default from the config: 38400)")
      ->check(hpt::cli::IsMember({19200, 38400}));
  app.add_option("--fault", faults, "inject kind@cycle[:value]: bad_crc, drop_status, delay_status, garbage, "
                                    "drop_correction, hang_up");
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority of the cycle loop (0 = off; default from the config: 20)")
      ->check(hpt::cli::Range(0, 99));
  app.add_option("--cpu", cpu, "run the cycle loop on this CPU (-1 = any; default from the config: any)")
      ->check(hpt::cli::Range(-1, 4095));
  app.add_option("--line-writes", line_writes, "per_byte (default) or per_message: how often the loop wakes to pace bytes");
  app.add_option("--duration-s", duration_s, "stop after this long (0 = until SIGINT/SIGTERM)")
      ->check(hpt::cli::NonNegative());
  app.add_flag("--no-pace", no_pace, "send bytes at once instead of at the line rate");
  bool console = false;
  app.add_flag("--console", console, "read the program's commands from stdin: enter (ALTER), leave");
  std::string participant_path, topic_suffix;
  int domain = -1;
  bool no_dds = false;
  app.add_option("--participant", participant_path, "DDS participant config (YAML); default shm, domain 0");
  app.add_option("--domain", domain, "DDS domain id (overrides the participant config)")
      ->check(hpt::cli::Range(0, 232));
  app.add_option("--topic-suffix", topic_suffix, "suffix of the simulation topic (tests)");
  app.add_flag("--no-dds", no_dds, "do not publish the true flange pose on hpt/sim/flange");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  hpt::puma_alter::EmulatorConfig cfg;
  if (!config_path.empty()) {
    auto loaded = hpt::LoadConfig<hpt::puma_alter::EmulatorConfig>(config_path);
    if (!loaded) {
      std::fprintf(stderr, "puma_sim: %s\n", loaded.error().message.c_str());
      return 2;
    }
    cfg = *loaded;
  }
  if (!link_path.empty()) cfg.link_path = link_path;
  if (baud != 0) cfg.controller.profile.baud_bps = baud;
  if (rt_priority >= 0) cfg.realtime_priority = rt_priority;
  if (cpu >= -1) cfg.cpu = cpu;
  if (line_writes == "per_byte") {
    cfg.line_writes = hpt::puma_alter::LineWrites::kPerByte;
  } else if (line_writes == "per_message") {
    cfg.line_writes = hpt::puma_alter::LineWrites::kPerMessage;
  } else if (!line_writes.empty()) {
    std::fprintf(stderr, "puma_sim: --line-writes '%s' is neither per_message nor per_byte\n", line_writes.c_str());
    return 2;
  }
  if (no_pace) cfg.pace_line = false;
  for (const auto& f : faults) {
    auto spec = ParseFault(f);
    if (!spec) {
      std::fprintf(stderr, "puma_sim: %s\n", spec.error().message.c_str());
      return 2;
    }
    cfg.faults.push_back(*spec);
  }
  if (hpt::Status s = cfg.Validate(); !s) {
    std::fprintf(stderr, "puma_sim: %s\n", s.error().message.c_str());
    return 2;
  }
  auto emu = hpt::puma_alter::PumaEmulator::Create(cfg);
  if (!emu) {
    std::fprintf(stderr, "puma_sim: %s\n", emu.error().message.c_str());
    return 3;
  }
  // The true flange pose of every cycle, for the simulated world and the camera twin.
  std::shared_ptr<hpt::framework::Participant> participant;
  std::unique_ptr<hpt::framework::Publisher<hpt::msg::SimTruth>> flange_pub;
  if (!no_dds) {
    hpt::framework::ParticipantConfig pc;
    if (!participant_path.empty()) {
      auto loaded = hpt::framework::LoadParticipantConfig(participant_path);
      if (!loaded) {
        std::fprintf(stderr, "puma_sim: %s\n", loaded.error().message.c_str());
        return 2;
      }
      pc = *loaded;
    }
    if (domain >= 0) pc.domain_id = domain;
    pc.name = "hpt_puma_sim";
    auto p = hpt::framework::Participant::Create(pc);
    if (!p) {
      std::fprintf(stderr, "puma_sim: %s\n", p.error().message.c_str());
      return 2;
    }
    participant = *p;
    auto pub = participant->CreatePublisher<hpt::msg::SimTruth>(hpt::framework::topics::kSimFlange.WithSuffix(topic_suffix));
    if (!pub) {
      std::fprintf(stderr, "puma_sim: %s\n", pub.error().message.c_str());
      return 2;
    }
    flange_pub = std::move(*pub);
    (*emu)->SetCycleObserver([&](std::int64_t cycle, const hpt::puma_alter::CycleReport&,
                                 const hpt::puma_alter::EmulatorSnapshot& snap) {
      hpt::msg::SimTruth truth;
      truth.header().stamp_ns(hpt::MonotonicNowNs());
      truth.header().seq(static_cast<std::uint64_t>(cycle));
      truth.header().frame_id(1);  // W
      truth.w_f(hpt::framework::PoseToMsg(snap.X_W_F));
      (void)flange_pub->Publish(truth);
    });
  }
  const auto snap0 = (*emu)->Snapshot();
  std::printf("puma_sim: controller on %s%s%s, %d bps, cycle %.1f ms\n", snap0.slave_path.c_str(),
              cfg.link_path.empty() ? "" : ", linked at ", cfg.link_path.c_str(), cfg.controller.profile.baud_bps,
              cfg.controller.profile.cycle_ms);
  std::fflush(stdout);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::thread loop([&] { (*emu)->Run(g_stop); });
  if (console) {
    // Detached: a blocking read of stdin cannot be interrupted; the process exits past it.
    std::thread([&emu] {
      char line[64];
      while (!g_stop && std::fgets(line, sizeof line, stdin) != nullptr) {
        std::string cmd(line);
        while (!cmd.empty() && std::isspace(static_cast<unsigned char>(cmd.back())) != 0) cmd.pop_back();
        if (cmd == "enter") {
          (*emu)->RequestEnter();
        } else if (cmd == "leave") {
          (*emu)->RequestLeave();
        } else if (!cmd.empty()) {
          std::fprintf(stderr, "puma_sim: console command '%s' is neither enter nor leave\n", cmd.c_str());
        }
      }
    }).detach();
  }
  const auto start = std::chrono::steady_clock::now();
  auto next_print = start + std::chrono::seconds(1);
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    if (duration_s > 0 && now - start >= std::chrono::duration<double>(duration_s)) g_stop = true;
    if (now >= next_print) {
      PrintSummary((*emu)->Snapshot());
      next_print += std::chrono::seconds(1);
    }
  }
  loop.join();
  PrintSummary((*emu)->Snapshot());
  return 0;
}
