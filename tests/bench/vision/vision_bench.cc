// Benchmarks of the vision chain on the complex-image twin: render time per frame (640x480 and
// 1280x1024), triangulator + tracker time, and image -> TOB state (extractor, triangulator,
// tracker) with p50 / p99 counters, all on the same seeded frames; the GigE Vision source's
// device clock mapping per frame.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/blob_extractor/centroids.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/psvs_grabber/device_clock.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace {

using namespace hpt;

Pose FramePose(int i) {
  std::mt19937 rng(static_cast<unsigned>(1000 + i % 64));
  std::uniform_real_distribution<double> spin(-kPi, kPi), tilt(0.0, DegToRad(40.0)), z(450.0, 750.0);
  const Eigen::Matrix3d R = RotationExp({tilt(rng), 0.0, 0.0}) * Eigen::Vector3d(1, -1, -1).asDiagonal() *
                            RotationExp({0.0, 0.0, spin(rng)});
  const double zz = z(rng);
  return MakePose(R, {-0.07 * zz, 0.0, zz});
}

psvs_grabber::TwinConfig ConfigFor(int width) {
  return width == 1280 ? psvs_grabber::SxgaTwinConfig() : psvs_grabber::TwinConfig{};
}

void BM_RenderComplexImage(benchmark::State& state) {
  auto twin = *psvs_grabber::ComplexImageTwin::Create(ConfigFor(static_cast<int>(state.range(0))));
  cv::Mat img;
  int i = 0;
  for (auto _ : state) {
    twin->Render(FramePose(i++), &img);
    benchmark::DoNotOptimize(img.data);
  }
}
BENCHMARK(BM_RenderComplexImage)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);

// The exposure path of a live grabber: the next frame's noise and background are prepared
// after the previous frame was published (not timed), so the capture -> image time is the
// discs' windows and one copy. Reports the ratio to the whole render in the same run.
void BM_RenderPreparedFrame(benchmark::State& state) {
  auto twin = *psvs_grabber::ComplexImageTwin::Create(ConfigFor(static_cast<int>(state.range(0))));
  cv::Mat img;
  int i = 0;
  double whole_s = 0.0, prepared_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto t0 = std::chrono::steady_clock::now();
    twin->Render(FramePose(i++), &img);  // the peer: noise, background and discs in one call
    const auto t1 = std::chrono::steady_clock::now();
    twin->PrepareNextFrame();
    state.ResumeTiming();
    const auto t2 = std::chrono::steady_clock::now();
    twin->Render(FramePose(i++), &img);
    const auto t3 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(img.data);
    whole_s += std::chrono::duration<double>(t1 - t0).count();
    prepared_s += std::chrono::duration<double>(t3 - t2).count();
  }
  state.counters["whole_over_prepared"] = prepared_s > 0 ? whole_s / prepared_s : 0.0;
}
BENCHMARK(BM_RenderPreparedFrame)->Arg(640)->Arg(1280)->Unit(benchmark::kMicrosecond);

// The live grabber's exposure with motion blur (ComplexImageTwin::RenderExposure, the poses of
// `blur_samples` sub-exposure instants, 0.1 mm apart: 100 mm/s over 1 ms), the next frame
// prepared off the clock; the peer in the same run is the prepared single-pose render.
void BM_RenderExposureWithMotionBlur(benchmark::State& state) {
  auto twin = *psvs_grabber::ComplexImageTwin::Create(psvs_grabber::TwinConfig{});
  const int n = static_cast<int>(state.range(0));
  cv::Mat img;
  std::vector<Pose> sub(static_cast<std::size_t>(n));
  int i = 0;
  double blur_s = 0.0, still_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    const Pose X = FramePose(i++);
    for (int k = 0; k < n; ++k) {
      const double d = 0.1 * ((k + 0.5) / n - 0.5);
      sub[static_cast<std::size_t>(k)] = MakeTranslation(d, 0.0, 0.0) * X;
    }
    twin->PrepareNextFrame();
    const auto t0 = std::chrono::steady_clock::now();
    twin->Render(X, &img);
    const auto t1 = std::chrono::steady_clock::now();
    twin->PrepareNextFrame();
    state.ResumeTiming();
    const auto t2 = std::chrono::steady_clock::now();
    twin->RenderExposure(sub, X, &img);
    const auto t3 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(img.data);
    still_s += std::chrono::duration<double>(t1 - t0).count();
    blur_s += std::chrono::duration<double>(t3 - t2).count();
  }
  state.counters["blur_over_still"] = still_s > 0 ? blur_s / still_s : 0.0;
}
BENCHMARK(BM_RenderExposureWithMotionBlur)->Arg(1)->Arg(4)->Arg(8)->Unit(benchmark::kMicrosecond);

struct Chain {
  std::unique_ptr<blob_extractor::BlobExtractor> extractor;
  triangulator::Triangulator tri;
  tob_tracker::TobTracker tracker;
};

Chain MakeChain(const psvs_grabber::TwinConfig& twin_cfg, int bias_iterations) {
  blob_extractor::BlobExtractorConfig ecfg;
  ecfg.width_px = twin_cfg.camera.image_width_px;
  ecfg.height_px = twin_cfg.camera.image_height_px;
  if (ecfg.width_px == 1280) {
    ecfg.window_px = 192;
    ecfg.max_area_px = 16000;
  }
  triangulator::TriangulatorConfig tcfg;
  tcfg.camera = twin_cfg.camera;
  tob_tracker::TobTrackerConfig kcfg;
  kcfg.camera = twin_cfg.camera;
  kcfg.bias_iterations = bias_iterations;
  return Chain{std::move(*blob_extractor::BlobExtractor::Create(ecfg)), *triangulator::Triangulator::Create(tcfg),
               *tob_tracker::TobTracker::Create(kcfg)};
}

// Image -> TOB state; the frames are rendered before timing.
void BM_ImageToTobState(benchmark::State& state) {
  const auto cfg = ConfigFor(static_cast<int>(state.range(0)));
  auto twin = *psvs_grabber::ComplexImageTwin::Create(cfg);
  std::vector<cv::Mat> frames(32);
  for (int i = 0; i < 32; ++i) twin->Render(FramePose(i), &frames[static_cast<std::size_t>(i)]);
  Chain chain = MakeChain(cfg, static_cast<int>(state.range(1)));
  blob_extractor::BlobSet blobs;
  std::vector<double> us;
  int i = 0, full = 0;
  for (auto _ : state) {
    const cv::Mat& img = frames[static_cast<std::size_t>(i++ % 32)];
    const auto t0 = std::chrono::steady_clock::now();
    const blob_extractor::ImageView view{img.data, img.cols, img.rows, static_cast<int>(img.step[0])};
    (void)chain.extractor->Extract(view, &blobs);
    std::vector<triangulator::BlobCentroid> c;
    blob_extractor::ToCentroids(blobs, &c);
    const auto pts = chain.tri.Process(c);
    std::vector<tob_tracker::PointObservation> obs;
    for (const auto& p : pts.points) obs.push_back({p.p_C_mm, p.cov_mm2, p.rectified, p.sigma_scale});
    const auto est = chain.tracker.Process(0, obs);
    full += est.status == tob_tracker::TobStatus::kFull;
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  state.counters["p50_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  state.counters["full_fraction"] = static_cast<double>(full) / static_cast<double>(us.size());
}
BENCHMARK(BM_ImageToTobState)->Args({640, 2})->Args({640, 0})->Args({1280, 2})->Unit(benchmark::kMicrosecond);

// Triangulator + tracker alone on six blobs.
void BM_TriangulateAndTrack(benchmark::State& state) {
  const psvs_grabber::TwinConfig cfg;
  Chain chain = MakeChain(cfg, static_cast<int>(state.range(0)));
  const auto cam = *models::PsvsCamera::Create(cfg.camera);
  const auto tob = *models::TobModel::Create(cfg.tob);
  std::vector<std::vector<triangulator::BlobCentroid>> sets;
  for (int i = 0; i < 32; ++i) {
    std::vector<triangulator::BlobCentroid> c;
    for (const auto& s : tob.sources_G()) {
      const auto px = cam.ProjectDistorted(FramePose(i) * s);
      for (const Eigen::Vector2d& q : {px->right_px, px->left_px}) c.push_back({q.x(), q.y(), 50.0, q.x(), q.y()});
    }
    sets.push_back(c);
  }
  int i = 0;
  for (auto _ : state) {
    const auto pts = chain.tri.Process(sets[static_cast<std::size_t>(i++ % 32)]);
    std::vector<tob_tracker::PointObservation> obs;
    for (const auto& p : pts.points) obs.push_back({p.p_C_mm, p.cov_mm2, p.rectified});
    benchmark::DoNotOptimize(chain.tracker.Process(0, obs));
  }
}
BENCHMARK(BM_TriangulateAndTrack)->Arg(0)->Arg(2)->Unit(benchmark::kMicrosecond);

// The GigE Vision source's clock mapping per frame, with a full window of `max_points` pairs
// (the lower hull is rebuilt at every frame): 64 pairs against the default 512.
void BM_DeviceClockMap(benchmark::State& state) {
  psvs_grabber::DeviceClockConfig config;
  config.max_points = static_cast<int>(state.range(0));
  config.window_s = 3600.0;
  psvs_grabber::DeviceClockMapper mapper(config);
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> latency(1.0 / 2e6);
  TimeNs device = 1'000'000 * kNsPerSecond;
  const auto one = [&] {
    device += 28 * kNsPerMs;
    return mapper.Map(device, device - 500'000 * kNsPerSecond + 400'000 + static_cast<TimeNs>(latency(rng)));
  };
  for (int i = 0; i < config.max_points; ++i) one();
  for (auto _ : state) benchmark::DoNotOptimize(one());
}
BENCHMARK(BM_DeviceClockMap)->Arg(64)->Arg(512)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
