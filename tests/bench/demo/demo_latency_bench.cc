// Live demo latency: runs hpt_demo (robot emulator on a pty, ALTER adapter, world, client over
// DDS shared memory) on a teaching run and reports the loop's latencies from the demo's own
// measurement (apps/demo/report.h): capture -> TobState, capture -> FlangeScrew, capture ->
// CORRECTION (the adapter's report of the first CORRECTION that carries the image's screw; the
// adapter waits within the deadline for the screw of each cycle's own image), the share of images
// answered in their own cycle, and the robot cycle.
// Target: capture -> CORRECTION p99 <= 5 ms, so that the loop closes within the 28 ms ALTER cycle.
//
//   build/<dir>/bench/demo_latency_bench                      (first 240 mm of the trapezium)
//   HPT_DEMO_LENGTH_MM=0 build/<dir>/bench/demo_latency_bench (the whole trapezium)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "hpt/core/config.h"
#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace {

void BM_LiveDemoLoopLatency(benchmark::State& state) {
  const char* len = std::getenv("HPT_DEMO_LENGTH_MM");
  const std::string length = len ? len : "240";
  const std::filesystem::path out = hpt::testing::BinaryDir() / "bench_output" / "demo_latency";
  std::filesystem::create_directories(out);
  std::map<std::string, double> m;
  for (auto _ : state) {
    const auto r = hpt::testing::RunProcess({hpt::testing::AppPath("demo"), "--out", out.string(), "--length-mm", length,
                                             "--no-playback", "--timeout-s", "300"},
                                            std::chrono::seconds(360));
    if (r.exit_code != 0) {
      state.SkipWithError(("hpt_demo failed: " + r.output.substr(r.output.size() > 2000 ? r.output.size() - 2000 : 0)).c_str());
      return;
    }
    m = hpt::testing::ReadMetrics(out / "metrics.txt");
  }
  state.counters["corr_p50_ms"] = m["latency_correction_p50_ms"];
  state.counters["corr_p99_ms"] = m["latency_correction_p99_ms"];
  state.counters["tob_p50_ms"] = m["latency_tob_p50_ms"];
  state.counters["tob_p99_ms"] = m["latency_tob_p99_ms"];
  state.counters["cycle_p50_ms"] = m["robot_cycle_p50_ms"];
  state.counters["same_cycle_share"] =
      m["screw_corrections"] > 0 ? m["same_cycle_corrections"] / m["screw_corrections"] : 0.0;
  std::cout << "\n" << hpt::ReadTextFile(out / "latency.txt").value_or("(no latency table)") << std::flush;
  std::cout << "target: capture -> CORRECTION p99 <= 5 ms (the loop at the 28 ms ALTER cycle)\n" << std::flush;
}
BENCHMARK(BM_LiveDemoLoopLatency)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
