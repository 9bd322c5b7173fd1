// The console's cost to the chain: runs tests/bench/console/console_cost.mjs (one live demo run
// with hpt_console and no client, one WebSocket client, then 1 and 3 browser pages) and reports
// capture -> CORRECTION per phase, the console's CPU and the image stream at a WebSocket client
// (docs/benchmarks.md).
//   build/<dir>/bench/console_cost_bench                    (9 s per phase)
//   HPT_CONSOLE_PHASE_S=20 build/<dir>/bench/console_cost_bench
//   HPT_CONSOLE_ROUNDS=6 HPT_CONSOLE_PHASE_S=5 build/<dir>/bench/console_cost_bench   (interleaved)
// Needs node, the npm test tools (tools/setup.sh --with-test-tools) and /usr/bin/chromium.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>

#include "hpt/core/config.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace {

void BM_ConsoleCostToTheChain(benchmark::State& state) {
  const char* phase = std::getenv("HPT_CONSOLE_PHASE_S");
  const std::filesystem::path out = hpt::testing::BinaryDir() / "bench_output" / "console_cost";
  const std::filesystem::path script = hpt::testing::SourceDir() / "tests" / "bench" / "console" / "console_cost.mjs";
  std::filesystem::create_directories(out);
  std::map<std::string, double> m;
  const std::string phase_s = phase ? phase : "9";
  const char* rounds_env = std::getenv("HPT_CONSOLE_ROUNDS");
  const long rounds = rounds_env ? std::atol(rounds_env) : 0;
  // The phases (or rounds), the demo's start and stop, and the pages' start (console_cost.mjs).
  const auto budget = std::chrono::seconds(300 + (rounds > 0 ? 12 * rounds : 6) * static_cast<long>(std::stod(phase_s)));
  for (auto _ : state) {
    const auto r = hpt::testing::RunProcess({"/usr/bin/node", script.string(), hpt::testing::AppPath("demo"),
                                             hpt::testing::AppPath("console"), out.string(), phase_s},
                                            budget);
    if (r.exit_code != 0) {
      state.SkipWithError(("console_cost.mjs failed (" + std::to_string(r.exit_code) + "): " +
                           r.output.substr(r.output.size() > 2000 ? r.output.size() - 2000 : 0))
                              .c_str());
      return;
    }
    m = hpt::testing::ReadMetrics(out / "metrics.txt");
  }
  if (rounds > 0) {
    for (const char* n : {"0", "1", "3"}) {
      const std::string k = std::string("browsers_") + n;
      for (const char* v : {"_corr_p99_ms", "_p99_ratio", "_p99_ratio_lo", "_p99_ratio_hi", "_console_cpu_pct"}) {
        state.counters[k + v] = m[k + v];
      }
    }
    std::cout << "\n" << hpt::ReadTextFile(out / "console_cost.txt").value_or("(no table)") << std::flush;
    return;
  }
  for (const char* n : {"0", "client", "1", "3"}) {
    const std::string k = std::string("browsers_") + n;
    state.counters[k + "_corr_p99_ms"] = m[k + "_corr_p99_ms"];
    state.counters[k + "_console_cpu_pct"] = m[k + "_console_cpu_pct"];
    state.counters[k + "_link_lost"] = m[k + "_link_lost"];
  }
  state.counters["image_fps_client"] = m["browsers_client_image_fps"];
  state.counters["image_p99_ms_client"] = m["browsers_client_image_latency_p99_ms"];
  state.counters["image_fps_1"] = m["browsers_1_image_fps"];
  state.counters["image_p99_ms_1"] = m["browsers_1_image_latency_p99_ms"];
  state.counters["drawn_p99_ms_1"] = m["browsers_1_drawn_latency_p99_ms"];
  state.counters["drawn_p99_ms_3"] = m["browsers_3_drawn_latency_p99_ms"];
  std::cout << "\n" << hpt::ReadTextFile(out / "console_cost.txt").value_or("(no table)") << std::flush;
}
BENCHMARK(BM_ConsoleCostToTheChain)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
