// hpt_replay: republishes an MCAP recording on its DDS topics.
//   hpt_replay session.mcap                               original timing, every topic
//   hpt_replay session.mcap --rate 0.5 --start-s 10 --end-s 20 --deny 'hpt/vision/complex_image*'
//   hpt_replay session.mcap --loop
//   hpt_replay session.mcap --step        Enter (or a count) sends the next message(s), q quits
//   hpt_replay session.mcap --process-rt-priority 45   the middleware's threads under SCHED_FIFO too
// Signals: SIGINT/SIGTERM stop; SIGUSR1 pauses and resumes.
// Exit codes: 0 played, 1 runtime error (type clash on the domain, damaged file), 2 bad command line.
// g++ 12 at -O3 reports a false -Wmaybe-uninitialized inside LoadConfigFromString<T> for this
// config type; silenced for that header only, first included here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "hpt/core/config.h"
#pragma GCC diagnostic pop

#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include "hpt/cli/command_line.h"
#include "hpt/core/realtime.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/participant_options.h"
#include "hpt/host/host_timing.h"
#include "hpt/recorder/dds_replayer.h"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_pause_toggles{0};

void OnSignal(int sig) {
  if (sig == SIGUSR1) {
    ++g_pause_toggles;
  } else {
    g_stop = true;
  }
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"Replay an MCAP recording onto its DDS topics"};
  std::string file;
  std::string config_path;
  std::string participant_path;
  std::vector<std::string> allow;
  std::vector<std::string> deny;
  double rate = 0.0;
  double start_s = -1.0;
  double end_s = -1.0;
  bool loop = false;
  bool step = false;
  int wait_for_readers = -1;
  double wait_s = -1.0;
  int domain = -1;
  int realtime_priority = -1;
  std::string pacing;
  std::string transport;
  app.add_option("file", file, "MCAP recording")->required();
  app.add_option("--config", config_path, "DdsReplayerConfig YAML (player, wait_for_readers, ...)");
  app.add_option("--participant", participant_path, "ParticipantConfig YAML");
  app.add_option("--rate", rate, "speed factor (2 = twice as fast)")
      ->check(hpt::cli::Positive());
  app.add_option("--start-s", start_s, "window start, s after the first message")
      ->check(hpt::cli::NonNegative());
  app.add_option("--end-s", end_s, "window end, s after the first message")
      ->check(hpt::cli::NonNegative());
  app.add_option("--allow", allow, "topic pattern to play (repeatable)");
  app.add_option("--deny", deny, "topic pattern not to play (repeatable)");
  app.add_flag("--loop", loop, "play the window again and again");
  app.add_flag("--step", step, "one message per line read from stdin");
  app.add_option("--wait-for-readers", wait_for_readers, "readers each writer waits for before playing")
      ->check(hpt::cli::NonNegative());
  app.add_option("--wait-s", wait_s, "how long to wait for them, s")
      ->check(hpt::cli::NonNegative());
  app.add_option("--realtime-priority", realtime_priority,
                 "SCHED_FIFO priority of the playing thread, 1-99 (0 = normal; refused without CAP_SYS_NICE)")
      ->check(hpt::cli::Range(0, 99));
  int process_rt_priority = 0;
  app.add_option("--process-rt-priority", process_rt_priority,
                 "SCHED_FIFO priority of the process's other threads (the middleware's, which carry every write; "
                 "0 = normal scheduling); keep it below the playing thread's")
      ->check(hpt::cli::Range(0, 99));
  app.add_option("--pacing", pacing, "spin (sleep, then poll the clock before each due time) or sleep");
  app.add_option("--domain", domain, "DDS domain id (overrides the participant config)")
      ->check(hpt::cli::Range(0, 232));
  app.add_option("--transport", transport, "shm, loopback or lan (overrides the participant config)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  // Before any thread exists, so that the middleware's threads inherit it (a writer's lock is then
  // never held by a preempted normal-priority thread); the playing thread takes its own priority,
  // the read-ahead thread stays at normal priority.
  if (process_rt_priority > 0) (void)hpt::EnterRealtime("replay", process_rt_priority, false);
  for (const std::string& note : hpt::host::HostTimingNotes()) std::fprintf(stderr, "hpt_replay: host: %s\n", note.c_str());

  hpt::recorder::DdsReplayerConfig cfg;
  if (!config_path.empty()) {
    auto loaded = hpt::LoadConfig<hpt::recorder::DdsReplayerConfig>(config_path);
    if (!loaded) {
      std::fprintf(stderr, "hpt_replay: %s\n", loaded.error().ToString().c_str());
      return 2;
    }
    cfg = *loaded;
  }
  if (rate > 0) cfg.player.rate = rate;
  if (start_s >= 0) cfg.player.start_s = start_s;
  if (end_s >= 0) cfg.player.end_s = end_s;
  if (!allow.empty()) cfg.player.allow = allow;
  for (const auto& d : deny) cfg.player.deny.push_back(d);
  if (loop) cfg.player.loop = true;
  if (step) cfg.player.step = true;
  if (wait_for_readers >= 0) cfg.wait_for_readers = wait_for_readers;
  if (wait_s >= 0) cfg.wait_s = wait_s;
  if (realtime_priority >= 0) cfg.player.realtime_priority = realtime_priority;
  if (!pacing.empty()) {
    bool known = false;
    for (const auto& e : EnumNames(hpt::recorder::Pacing{})) {
      if (pacing == e.name) {
        cfg.player.pacing = e.value;
        known = true;
      }
    }
    if (!known) {
      std::fprintf(stderr, "hpt_replay: --pacing '%s' is not one of spin, sleep\n", pacing.c_str());
      return 2;
    }
  }
  if (const hpt::Status v = cfg.Validate(); !v) {
    std::fprintf(stderr, "hpt_replay: %s\n", v.error().ToString().c_str());
    return 2;
  }
  auto loaded = hpt::framework::ParticipantFromOptions({participant_path, domain, transport}, "hpt_replay");
  if (!loaded) {
    std::fprintf(stderr, "hpt_replay: %s\n", loaded.error().ToString().c_str());
    return 2;
  }
  hpt::framework::ParticipantConfig pcfg = *loaded;
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "hpt_replay: %s\n", participant.error().ToString().c_str());
    return 1;
  }
  auto replayer = hpt::recorder::DdsReplayer::Create(*participant, file, cfg);
  if (!replayer) {
    std::fprintf(stderr, "hpt_replay: %s\n", replayer.error().ToString().c_str());
    return 1;
  }
  std::printf("hpt_replay: %s on domain %d:", file.c_str(), pcfg.domain_id);
  for (const auto& t : (*replayer)->topics()) std::printf(" %s", t.c_str());
  std::printf("\n");
  std::fflush(stdout);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGUSR1, OnSignal);

  // wake_ahead_ms: the CPUs are kept awake in the windows the player announces, while it plays.
  std::optional<hpt::host::KeepCpusAwake> awake;
  if (cfg.player.wake_ahead_ms > 0.0) {
    awake.emplace(hpt::AllowedCpus());
    if (!awake->notes().empty()) std::fprintf(stderr, "hpt_replay: %s\n", awake->notes().c_str());
    (*replayer)->player().SetAwakeWindowHook([&awake](hpt::TimeNs from_ns, hpt::TimeNs until_ns) {
      awake->During(from_ns, until_ns);
    });
  }
  hpt::Status result = hpt::Ok();
  std::atomic<bool> done{false};
  std::thread player([&] {
    result = (*replayer)->Run();
    done = true;
  });
  bool paused = false;
  int toggles_seen = 0;
  while (!done) {
    if (g_stop) (*replayer)->player().Stop();
    const int toggles = g_pause_toggles.load();
    if (toggles != toggles_seen) {
      toggles_seen = toggles;
      paused = !paused;
      paused ? (*replayer)->player().Pause() : (*replayer)->player().Resume();
      std::fprintf(stderr, "hpt_replay: %s\n", paused ? "paused" : "resumed");
    }
    if (cfg.player.step) {
      pollfd p{STDIN_FILENO, POLLIN, 0};
      if (::poll(&p, 1, 100) > 0) {
        std::string line;
        if (!std::getline(std::cin, line) || line == "q") {
          (*replayer)->player().Stop();
        } else {
          uint64_t n = 1;
          try {
            if (!line.empty()) n = std::stoull(line);
          } catch (...) {
            n = 1;
          }
          (*replayer)->player().Step(n);
        }
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  player.join();
  awake.reset();
  const auto st = (*replayer)->player().stats();
  if (!st.notes.empty()) std::fprintf(stderr, "hpt_replay: %s\n", st.notes.c_str());
  std::printf("hpt_replay: sent %llu messages, %llu passes, lateness p50 %.3f p99 %.3f max %.3f ms (%s)\n",
              static_cast<unsigned long long>(st.sent), static_cast<unsigned long long>(st.loops),
              static_cast<double>(st.lateness_p50_ns) * 1e-6, static_cast<double>(st.lateness_p99_ns) * 1e-6,
              static_cast<double>(st.max_lateness_ns) * 1e-6, st.realtime ? "SCHED_FIFO" : "normal priority");
  if (!result) {
    std::fprintf(stderr, "hpt_replay: %s\n", result.error().ToString().c_str());
    return 1;
  }
  return 0;
}
