// Lockstep step time at 640x480: image -> correction compute time per frame (blob extraction,
// triangulation, tracker with the tilted-disc bias correction, PBVS), p50 and p99, and the
// harness's whole step per robot cycle (render, compute, ALTER controller, path store).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "hpt/lockstep/lockstep.h"

namespace {

double PercentileUs(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  return static_cast<double>(v[i]) * 1e-3;
}

void RunExperiment(benchmark::State& state, const char* name, double scale) {
  auto config = hpt::lockstep::ExperimentConfig(name, scale);
  if (!config) {
    state.SkipWithError(config.error().message.c_str());
    return;
  }
  config->play_back = false;
  std::vector<std::int64_t> compute;
  std::int64_t cycles = 0;
  double wall_s = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = hpt::lockstep::RunLockstep(*config);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    compute.insert(compute.end(), r->compute_ns.begin(), r->compute_ns.end());
    cycles += r->cycles;
    benchmark::DoNotOptimize(r->path.points.data());
  }
  state.counters["compute_p50_us"] = PercentileUs(compute, 0.50);
  state.counters["compute_p99_us"] = PercentileUs(compute, 0.99);
  state.counters["compute_max_us"] = PercentileUs(compute, 1.0);
  state.counters["step_per_cycle_us"] = cycles > 0 ? wall_s * 1e6 / static_cast<double>(cycles) : 0.0;
  state.counters["cycles"] = static_cast<double>(cycles);
}

void BM_LockstepStationary(benchmark::State& state) { RunExperiment(state, "stationary", 0.3); }
void BM_LockstepArc(benchmark::State& state) { RunExperiment(state, "arc", 0.5); }
void BM_LockstepTrapezium(benchmark::State& state) { RunExperiment(state, "trapezium", 0.5); }

BENCHMARK(BM_LockstepStationary)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_LockstepArc)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_LockstepTrapezium)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
