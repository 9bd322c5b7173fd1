// hpt_lockstep: runs one of the paper's experiments in lockstep and writes its files.
//   hpt_lockstep stationary|arc|trapezium|csv FILE [--out DIR] [--scale S] [--latest]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "hpt/lockstep/lockstep.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "-h" || args[0] == "--help") {
    std::fprintf(stderr,
                 "usage: hpt_lockstep stationary|arc|trapezium|csv FILE [--out DIR] [--scale S] [--latest]\n"
                 "  --out DIR   output folder (default lockstep_<experiment>)\n"
                 "  --scale S   shorten the run by S in (0, 1] (the shapes stay whole)\n"
                 "  --latest    compose with the latest flange pose instead of the one at capture time\n");
    return args.empty() ? 2 : 0;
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
  bool latest = false;
  for (; i < args.size(); ++i) {
    if (args[i] == "--out" && i + 1 < args.size()) {
      out = args[++i];
    } else if (args[i] == "--scale" && i + 1 < args.size()) {
      scale = std::atof(args[++i].c_str());
    } else if (args[i] == "--latest") {
      latest = true;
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
