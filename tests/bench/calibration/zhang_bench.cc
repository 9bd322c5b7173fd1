// Zhang calibration speed against cv::calibrateCamera on the same 20 views x 54 corners
// (0.3 px noise, the same float32-rounded correspondences, OpenCV's default termination), plus
// the Monte Carlo accuracy run at 0.5 px noise with more trials than the unit test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>

#include "hpt/calib/synthetic_board.h"
#include "hpt/calib/zhang.h"

namespace hpt::calib {
namespace {

PinholeCamera TrueCamera() {
  PinholeCamera c;
  c.fx_px = 812.0;
  c.fy_px = 798.0;
  c.cx_px = 324.5;
  c.cy_px = 236.0;
  c.distortion = {-0.21, 0.09, 0.0012, -0.0007, 0.0};
  return c;
}

struct Data {
  std::vector<BoardView> views;
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
};

const Data& GetData() {
  static const Data data = [] {
    Data d;
    std::mt19937_64 rng(2024);
    const ChessboardSpec board{9, 6, 25.0};
    d.views = ProjectViews(TrueCamera(), board, RandomBoardPoses(TrueCamera(), board, 20, {}, &rng));
    AddPixelNoise(0.3, &rng, &d.views);
    for (auto& v : d.views) {
      d.obj.emplace_back();
      d.img.emplace_back();
      for (size_t i = 0; i < v.board_points.size(); ++i) {
        v.image_points[i] = Eigen::Vector2d(static_cast<float>(v.image_points[i].x()), static_cast<float>(v.image_points[i].y()));
        d.obj.back().emplace_back(static_cast<float>(v.board_points[i].x()), static_cast<float>(v.board_points[i].y()), 0.f);
        d.img.back().emplace_back(static_cast<float>(v.image_points[i].x()), static_cast<float>(v.image_points[i].y()));
      }
    }
    return d;
  }();
  return data;
}

ZhangOptions FastOptions(bool covariance) {
  ZhangOptions o;
  o.compute_covariance = covariance;
  return o;
}

void BM_HptZhang(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state) {
    auto r = CalibrateZhang(d.views, 640, 480, FastOptions(state.range(0) != 0));
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_HptZhang)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_OpenCvCalibrateCamera(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state) {
    cv::Mat K, dist;
    std::vector<cv::Mat> rv, tv;
    const double rms = cv::calibrateCamera(d.obj, d.img, cv::Size(640, 480), K, dist, rv, tv);
    benchmark::DoNotOptimize(rms);
  }
}
BENCHMARK(BM_OpenCvCalibrateCamera)->Unit(benchmark::kMillisecond);

template <typename F>
double MedianMs(F&& f, int reps) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto a = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count());
  }
  std::nth_element(t.begin(), t.begin() + reps / 2, t.end());
  return t[static_cast<size_t>(reps / 2)];
}

void PrintTable() {
  const Data& d = GetData();
  double cv_rms = 0.0, our_rms = 0.0;
  const double t_ours = MedianMs([&] { our_rms = CalibrateZhang(d.views, 640, 480, FastOptions(false))->rms_px; }, 30);
  const double t_cov = MedianMs([&] { (void)CalibrateZhang(d.views, 640, 480, FastOptions(true)); }, 30);
  const double t_cv = MedianMs([&] {
    cv::Mat K, dist;
    std::vector<cv::Mat> rv, tv;
    cv_rms = cv::calibrateCamera(d.obj, d.img, cv::Size(640, 480), K, dist, rv, tv);
  }, 30);
  std::printf("\nZhang, 20 views x 54 corners (median of 30 runs, 1 thread)\n");
  std::printf("%-34s %10s %12s %8s\n", "solver", "time ms", "RMS px", "speed-up");
  std::printf("%-34s %10.3f %12.9f %8.2f\n", "cv::calibrateCamera", t_cv, cv_rms, 1.0);
  std::printf("%-34s %10.3f %12.9f %8.2f\n", "hpt CalibrateZhang (no covariance)", t_ours, our_rms, t_cv / t_ours);
  std::printf("%-34s %10.3f %12s %8.2f\n", "hpt CalibrateZhang (+ covariance)", t_cov, "", t_cv / t_cov);

  // Monte Carlo at 0.5 px: mean RMS vs sigma*sqrt(2)*sqrt((M-P)/M), reported vs MC 1-sigma.
  constexpr int kTrials = 500;
  constexpr double kNoise = 0.5;
  std::mt19937_64 rng(77);
  const ChessboardSpec board{9, 6, 25.0};
  std::vector<std::array<double, 5>> est, rep;
  double mean_rms = 0.0, expected = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    auto views = ProjectViews(TrueCamera(), board, RandomBoardPoses(TrueCamera(), board, 15, {}, &rng));
    AddPixelNoise(kNoise, &rng, &views);
    const auto r = CalibrateZhang(views, 640, 480);
    const double M = r->num_residuals, P = r->num_parameters;
    expected += kNoise * std::sqrt(2.0 * (M - P) / M) / kTrials;
    mean_rms += r->rms_px / kTrials;
    est.push_back({r->camera.fx_px, r->camera.fy_px, r->camera.cx_px, r->camera.cy_px, r->camera.distortion[0]});
    rep.push_back({r->intrinsics_std[0], r->intrinsics_std[1], r->intrinsics_std[2], r->intrinsics_std[3], r->distortion_std[0]});
  }
  std::printf("\nMonte Carlo, %d trials, 15 views, 0.5 px: mean RMS %.5f px, expected %.5f px (%.2f%%)\n", kTrials,
              mean_rms, expected, 100.0 * (mean_rms / expected - 1.0));
  const char* names[5] = {"fx", "fy", "cx", "cy", "k1"};
  std::printf("%-4s %14s %14s %8s\n", "par", "MC 1-sigma", "reported", "ratio");
  for (size_t i = 0; i < 5; ++i) {
    double m = 0, mr = 0, v = 0;
    for (int t = 0; t < kTrials; ++t) { m += est[static_cast<size_t>(t)][i] / kTrials; mr += rep[static_cast<size_t>(t)][i] / kTrials; }
    for (int t = 0; t < kTrials; ++t) v += std::pow(est[static_cast<size_t>(t)][i] - m, 2) / (kTrials - 1);
    std::printf("%-4s %14.6g %14.6g %8.3f\n", names[i], std::sqrt(v), mr, mr / std::sqrt(v));
  }
}

}  // namespace
}  // namespace hpt::calib

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  hpt::calib::PrintTable();
  return 0;
}
