// Recording throughput: 640x480 mono8 frames (the ComplexImageVga CDR payload, 307 244 bytes)
// offered to the SessionRecorder at increasing rates with zstd, lz4 and no compression, against
// `dd` writing to the same directory in the same run. Counters: offered and written MB/s, drops
// (queue overflow), file MB, compression ratio. Output directory: $HPT_BENCH_DIR or
// ./recorder_bench_out; seconds per case: $HPT_BENCH_SECONDS (default 2).
//   build/<dir>/bench/recorder_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "hpt/recorder/session_recorder.h"

#include "bench_out_dir.h"

namespace {

using hpt::bench::OutDir;

using hpt::recorder::Compression;
using hpt::recorder::SessionRecorder;
using hpt::recorder::SessionRecorderConfig;
using Clock = std::chrono::steady_clock;

constexpr size_t kWidth = 640;
constexpr size_t kHeight = 480;
constexpr size_t kHeaderBytes = 4 + 24 + 16;  // encapsulation, Header, width/height/encoding/exposure

double Seconds() {
  const char* env = std::getenv("HPT_BENCH_SECONDS");
  return env ? std::atof(env) : 2.0;
}

// A dark frame with sensor noise and six bright discs that move from frame to frame: about as
// compressible as the PSVS complex images.
class FrameSource {
 public:
  FrameSource() : noise_(kWidth * kHeight * 2) {
    std::mt19937 rng(5);
    std::normal_distribution<double> n(12.0, 3.0);
    for (auto& v : noise_) v = static_cast<uint8_t>(std::clamp(n(rng), 0.0, 255.0));
    frame_.assign(kHeaderBytes + kWidth * kHeight, 0);
    frame_[1] = 1;  // CDR_LE encapsulation
  }
  const std::vector<uint8_t>& Next(uint64_t k) {
    const size_t shift = (k * 7919) % (kWidth * kHeight);
    std::copy(noise_.begin() + static_cast<std::ptrdiff_t>(shift),
              noise_.begin() + static_cast<std::ptrdiff_t>(shift + kWidth * kHeight), frame_.begin() + kHeaderBytes);
    for (int disc = 0; disc < 6; ++disc) {
      const double cu = 100.0 + 80.0 * disc + 20.0 * std::sin(0.05 * static_cast<double>(k) + disc);
      const double cv = 240.0 + 60.0 * std::cos(0.04 * static_cast<double>(k) + disc);
      for (int dv = -9; dv <= 9; ++dv) {
        for (int du = -9; du <= 9; ++du) {
          if (du * du + dv * dv > 81) continue;
          const auto u = static_cast<size_t>(cu) + static_cast<size_t>(du + 9) - 9;
          const auto v = static_cast<size_t>(cv) + static_cast<size_t>(dv + 9) - 9;
          frame_[kHeaderBytes + v * kWidth + u] = 250;
        }
      }
    }
    std::memcpy(frame_.data() + 4, &k, sizeof k);  // header.stamp_ns
    return frame_;
  }

 private:
  std::vector<uint8_t> noise_;
  std::vector<uint8_t> frame_;
};

void BM_RecordVgaFrames(benchmark::State& state) {
  const auto compression = static_cast<Compression>(state.range(0));
  const double fps = static_cast<double>(state.range(1));
  const std::filesystem::path path = OutDir() / "frames.mcap";
  FrameSource source;
  for (auto _ : state) {
    SessionRecorderConfig cfg;
    cfg.output_path = path.string();
    cfg.compression = compression;
    cfg.compression_level = compression == Compression::kZstd ? 1 : 0;
    cfg.fsync = hpt::recorder::FsyncPolicy::kOnClose;
    auto rec = SessionRecorder::Create(cfg, {});
    if (!rec) {
      state.SkipWithError(rec.error().message.c_str());
      return;
    }
    auto topic = (*rec)->AddTopic("hpt/vision/complex_image_vga", "hpt::msg::ComplexImageVga", "best_effort");
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / fps));
    const auto frames = static_cast<uint64_t>(fps * Seconds());
    const auto start = Clock::now();
    for (uint64_t k = 0; k < frames; ++k) {
      std::this_thread::sleep_until(start + period * static_cast<int64_t>(k));
      const auto& f = source.Next(k);
      (*rec)->Offer(*topic, k * static_cast<uint64_t>(period.count()), 0, f);
    }
    const hpt::Status s = (*rec)->Stop();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (!s) {
      state.SkipWithError(s.error().message.c_str());
      return;
    }
    const auto st = (*rec)->stats();
    const double payload_mb = static_cast<double>(st.topics[0].bytes) / 1e6;
    const double file_mb = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
    state.counters["offered_MBps"] = fps * static_cast<double>(source.Next(0).size()) / 1e6;
    state.counters["written_MBps"] = payload_mb / elapsed;
    state.counters["drops"] = static_cast<double>(st.total_dropped());
    state.counters["frames"] = static_cast<double>(frames);
    state.counters["file_MB"] = file_mb;
    state.counters["ratio"] = payload_mb / file_mb;
  }
  std::filesystem::remove(path);
}

// The disk's sequential write speed through dd, with the data synced as the recorder syncs on close.
void BM_DdSameDisk(benchmark::State& state) {
  const std::filesystem::path path = OutDir() / "dd.bin";
  const int mib = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const std::string cmd = "dd if=/dev/zero of=" + path.string() + " bs=1M count=" + std::to_string(mib) +
                            " conv=fdatasync status=none";
    const auto start = Clock::now();
    const int rc = std::system(cmd.c_str());
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (rc != 0) {
      state.SkipWithError("dd failed");
      return;
    }
    state.counters["written_MBps"] = static_cast<double>(mib) * 1048576.0 / 1e6 / elapsed;
  }
  std::filesystem::remove(path);
}

void RateArgs(benchmark::internal::Benchmark* b) {
  for (int c : {0, 1, 2}) {
    for (int fps : {100, 300, 500, 700, 1000, 1500}) b->Args({c, fps});
  }
  b->ArgNames({"compression(0none,1lz4,2zstd)", "fps"});
}

BENCHMARK(BM_DdSameDisk)->Arg(1024)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RecordVgaFrames)->Apply(RateArgs)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

