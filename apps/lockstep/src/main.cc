// hpt_lockstep: runs one of the paper's experiments in lockstep and writes its files, or runs the
// vision chain and the path store over a recording of a live session.
//   hpt_lockstep stationary|arc|trapezium|csv FILE [--out DIR] [--scale S] [--latest] [--hide-tob FROM TO]...
//   hpt_lockstep --recording session.mcap [--session FILE] [--out DIR] [--record-all]
// Exit codes: 0 done, 1 runtime error, 2 bad command line or config, 3 the robot stopped the session.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "hpt/lockstep/lockstep.h"
#include "hpt/lockstep/recording.h"
#include "session_config.h"

#ifndef HPT_CONFIG_DIR
#define HPT_CONFIG_DIR "config"
#endif

namespace {

// --recording FILE [--session FILE] [--out DIR] [--record-all]
int RunRecording(const std::vector<std::string>& args) {
  std::string file;
  std::string session = std::string(HPT_CONFIG_DIR) + "/deploy/teach_demo_session.yaml";
  std::string out = "lockstep_recording";
  bool record_all = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--recording" && i + 1 < args.size()) {
      file = args[++i];
    } else if (args[i] == "--session" && i + 1 < args.size()) {
      session = args[++i];
    } else if (args[i] == "--out" && i + 1 < args.size()) {
      out = args[++i];
    } else if (args[i] == "--record-all") {
      record_all = true;
    } else {
      std::fprintf(stderr, "hpt_lockstep: unknown argument '%s' with --recording\n", args[i].c_str());
      return 2;
    }
  }
  if (file.empty()) {
    std::fprintf(stderr, "hpt_lockstep: --recording needs a file\n");
    return 2;
  }
  auto s = hpt::client::LoadSessionConfig(session);
  if (!s) {
    std::fprintf(stderr, "hpt_lockstep: %s\n", s.error().ToString().c_str());
    return 2;
  }
  hpt::lockstep::RecordingRunConfig c;
  c.twin = s->twin;
  c.blobs = s->extractor;
  c.triangulator = s->triangulator;
  c.tracker = s->tracker;
  c.recorder = s->path_store.recorder;
  c.record_all = record_all;
  auto result = hpt::lockstep::RunOnRecording(file, c);
  if (!result) {
    std::fprintf(stderr, "hpt_lockstep: %s\n", result.error().ToString().c_str());
    return result.error().code == hpt::ErrorCode::kInvalidConfig ? 2 : 1;
  }
  if (auto st = hpt::lockstep::WriteRecordingOutputs(*result, out); !st) {
    std::fprintf(stderr, "hpt_lockstep: %s\n", st.error().ToString().c_str());
    return 1;
  }
  std::printf("%s", hpt::lockstep::FormatRecordingReport(*result).c_str());
  std::printf("Files in %s: taught.txt taught.csv%s errors.txt\n", out.c_str(), result->truth.empty() ? "" : " truth.csv");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "-h" || args[0] == "--help") {
    std::fprintf(stderr,
                 "usage: hpt_lockstep stationary|arc|trapezium|csv FILE [--out DIR] [--scale S] [--latest]\n"
                 "           [--speed MM_S] [--free-run] [--no-align] [--exposure MS] [--blur-samples N] [--status-wait MS]\n"
                 "           [--hide-tob FROM TO]... [--seed N] [--dither MM]\n"
                 "       hpt_lockstep --recording FILE.mcap [--session FILE] [--out DIR] [--record-all]\n"
                 "  --out DIR     output folder (default lockstep_<experiment>, lockstep_recording)\n"
                 "  --scale S     shorten the run by S in (0, 1] (the shapes stay whole)\n"
                 "  --hide-tob    hide the TOB's three sources from FROM to TO s of session time (repeatable)\n"
                 "  --seed N      draw the image noise, the hand's jitter, the stamp error, where the arm's base\n"
                 "                stands and the desired point's offset from seed N > 0\n"
                 "  --dither MM   the desired point D circles MM in C once a recording window (PbvsConfig::dither_mm)\n"
                 "  --latest      compose with the newest flange pose instead of the one at capture time\n"
                 "  --speed V     the operator's speed, mm/s (arc, trapezium)\n"
                 "  --free-run    the camera free-runs at its frame rate (default: triggered at STATUS arrival)\n"
                 "  --no-align    the same as --latest: the newest robot state the tracker has (zero-order hold)\n"
                 "  --exposure MS exposure time (motion blur), ms; --blur-samples N sub-exposure instants\n"
                 "  --status-wait MS  a frame the next STATUS follows within MS waits for it (default 6)\n"
                 "  --recording   run the vision chain and the path store over a recorded session's images and\n"
                 "                robot states (hpt_record), against its truth (hpt/sim/truth) and live path\n"
                 "  --session     the session file of the rig (default config/deploy/teach_demo_session.yaml)\n"
                 "  --record-all  record from the first image on instead of obeying the recorded settings\n");
    return args.empty() ? 2 : 0;
  }
  for (const auto& a : args) {
    if (a == "--recording") return RunRecording(args);
  }
  const std::string name = args[0];
  std::size_t i = 1;
  std::string csv;
  if (name == "csv") {
    if (args.size() < 2) {
      std::fprintf(stderr, "hpt_lockstep: experiment csv needs a pose file\n");
      return 2;
    }
    csv = args[1];
    i = 2;
  }
  std::string out = "lockstep_" + name;
  double scale = 1.0;
  bool latest = false, free_run = false;
  double speed = 0.0, exposure_ms = -1.0, status_wait_ms = -1.0, dither_mm = 0.0;
  int blur_samples = 0;
  std::uint64_t seed = 0;
  std::vector<Eigen::Vector2d> hidden;
  for (; i < args.size(); ++i) {
    if (args[i] == "--out" && i + 1 < args.size()) {
      out = args[++i];
    } else if (args[i] == "--scale" && i + 1 < args.size()) {
      scale = std::atof(args[++i].c_str());
    } else if (args[i] == "--latest") {
      latest = true;
    } else if (args[i] == "--hide-tob" && i + 2 < args.size()) {
      double w[2];
      for (double& v : w) {
        const std::string& a = args[++i];
        char* end = nullptr;
        v = std::strtod(a.c_str(), &end);
        if (a.empty() || *end != '\0') {
          std::fprintf(stderr, "hpt_lockstep: --hide-tob: '%s' is not a number of seconds\n", a.c_str());
          return 2;
        }
      }
      hidden.emplace_back(w[0], w[1]);
    } else if (args[i] == "--free-run") {
      free_run = true;
    } else if (args[i] == "--no-align") {
      latest = true;
    } else if (args[i] == "--speed" && i + 1 < args.size()) {
      speed = std::atof(args[++i].c_str());
    } else if (args[i] == "--exposure" && i + 1 < args.size()) {
      exposure_ms = std::atof(args[++i].c_str());
    } else if (args[i] == "--status-wait" && i + 1 < args.size()) {
      status_wait_ms = std::atof(args[++i].c_str());
    } else if (args[i] == "--dither" && i + 1 < args.size()) {
      dither_mm = std::atof(args[++i].c_str());
    } else if (args[i] == "--blur-samples" && i + 1 < args.size()) {
      blur_samples = std::atoi(args[++i].c_str());
    } else if (args[i] == "--seed" && i + 1 < args.size()) {
      const std::string& a = args[++i];
      char* end = nullptr;
      seed = std::strtoull(a.c_str(), &end, 10);
      if (a.empty() || *end != '\0' || seed == 0) {
        std::fprintf(stderr, "hpt_lockstep: --seed: '%s' is not a positive integer\n", a.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr, "hpt_lockstep: unknown argument '%s'\n", args[i].c_str());
      return 2;
    }
  }
  auto config = hpt::lockstep::ExperimentConfig(name, scale, csv);
  if (!config) {
    std::fprintf(stderr, "hpt_lockstep: %s\n", config.error().message.c_str());
    return 2;
  }
  if (latest) config->tracker.flange_mode = hpt::tob_tracker::FlangeMode::kLatest;
  config->tob_hidden_s = hidden;
  if (speed != 0.0) config->world.speed.speed_mm_s = speed;
  if (free_run) config->camera_timing.trigger = hpt::psvs_grabber::CameraTrigger::kFreeRun;
  if (exposure_ms >= 0.0) config->camera_timing.exposure_ms = exposure_ms;
  if (blur_samples != 0) config->camera_timing.blur_samples = blur_samples;
  if (status_wait_ms >= 0.0) config->status_wait_ms = status_wait_ms;
  if (dither_mm > 0.0) config->pbvs.dither_mm = dither_mm;
  if (seed != 0) {
    hpt::lockstep::DrawSeed(seed, &*config);
  }
  auto result = hpt::lockstep::RunLockstep(*config);
  if (!result) {
    std::fprintf(stderr, "hpt_lockstep: %s\n", result.error().message.c_str());
    return 1;
  }
  if (auto st = hpt::lockstep::WriteOutputs(*config, *result, out); !st) {
    std::fprintf(stderr, "hpt_lockstep: %s\n", st.error().message.c_str());
    return 1;
  }
  std::printf("%s", hpt::lockstep::FormatReport(*config, *result).c_str());
  std::printf("Files in %s: taught.txt taught.csv truth.csv played.csv errors.txt xy.png zy.png angles.png\n",
              out.c_str());
  return result->completed ? 0 : 3;
}
