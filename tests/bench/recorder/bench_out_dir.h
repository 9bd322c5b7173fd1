#pragma once
/// @file
/// Where the recorder benchmarks write their files: the folder $HPT_BENCH_DIR names, or
/// recorder_bench_out in the working directory; created on first use.

#include <cstdlib>
#include <filesystem>

namespace hpt::bench {

inline std::filesystem::path OutDir() {
  const char* env = std::getenv("HPT_BENCH_DIR");
  std::filesystem::path d = env ? env : "recorder_bench_out";
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace hpt::bench
