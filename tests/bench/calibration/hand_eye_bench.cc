// Hand-eye accuracy in OpenCV's own test geometry (10 stations, camera noise 0.002 rad / 5 mm,
// robot noise 0.001 rad / 1 mm): the refinement against OpenCV's five AX = XB closed forms and
// the two AX = YB closed forms, over many trials, with error quantiles; plus timing.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "hpt/calib/hand_eye.h"
#include "hpt/calib/synthetic_hand_eye.h"

namespace hpt::calib {
namespace {

HandEyeOptions MetreOptions() {
  HandEyeOptions o;
  o.noise.camera_translation = 0.005;
  o.noise.robot_translation = 0.001;
  return o;
}

struct Row {
  std::string name;
  std::vector<double> rot_deg, trans_mm;
  void Add(const Pose& est, const Pose& truth) {
    rot_deg.push_back(RadToDeg(RotationAngleBetween(est.linear(), truth.linear())));
    trans_mm.push_back(1000.0 * (est.translation() - truth.translation()).norm());
  }
};

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}
double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

void PrintTable(int trials) {
  std::mt19937_64 rng(4242);
  const char* cv_names[5] = {"Tsai", "Park", "Horaud", "Andreff", "Daniilidis"};
  std::vector<Row> rows(9);
  rows[0].name = "hpt AX=XB (Park start + MLE)";
  rows[1].name = "hpt AX=YB (Shah start + MLE)";
  for (int m = 0; m < 5; ++m) rows[static_cast<size_t>(2 + m)].name = std::string("cv ") + cv_names[m];
  rows[7].name = "cv Shah (AX=YB)";
  rows[8].name = "cv Li (AX=YB)";
  std::vector<int> worst_trials;
  for (int t = 0; t < trials; ++t) {
    const HandEyeSimData d = SimulateHandEye(10, {}, &rng);
    rows[0].Add(CalibrateHandEye(d.X_W_F, d.X_C_B, MetreOptions())->X_F_C, d.X_F_C);
    rows[1].Add(CalibrateRobotWorldHandEye(d.X_W_F, d.X_C_B, MetreOptions())->X_F_C, d.X_F_C);
    for (int m = 0; m < 5; ++m)
      rows[static_cast<size_t>(2 + m)].Add(*HandEyeClosedForm(d.X_W_F, d.X_C_B, static_cast<HandEyeMethod>(m)), d.X_F_C);
    rows[7].Add(RobotWorldClosedForm(d.X_W_F, d.X_C_B, RobotWorldMethod::kShah)->first, d.X_F_C);
    rows[8].Add(RobotWorldClosedForm(d.X_W_F, d.X_C_B, RobotWorldMethod::kLi)->first, d.X_F_C);
  }
  std::printf("\nHand-eye X_F_C error, %d trials x 10 stations (OpenCV test geometry and noise, robot noise applied)\n", trials);
  std::printf("%-30s %9s %9s %9s %9s | %9s %9s %9s %9s\n", "method", "rot mean", "rot p95", "rot max", "", "tr mean",
              "tr p95", "tr max", "P(>35mm)");
  for (const auto& r : rows) {
    const double frac = static_cast<double>(std::count_if(r.trans_mm.begin(), r.trans_mm.end(), [](double x) { return x > 35.0; })) /
                        static_cast<double>(r.trans_mm.size());
    std::printf("%-30s %9.4f %9.4f %9.4f %9s | %9.3f %9.3f %9.3f %9.4f\n", r.name.c_str(), Mean(r.rot_deg),
                Quantile(r.rot_deg, 0.95), Quantile(r.rot_deg, 1.0), "deg", Mean(r.trans_mm), Quantile(r.trans_mm, 0.95),
                Quantile(r.trans_mm, 1.0), frac);
  }
  double best_rot = 1e9, best_tr = 1e9;
  for (size_t i = 2; i < 7; ++i) {
    best_rot = std::min(best_rot, Mean(rows[i].rot_deg));
    best_tr = std::min(best_tr, Mean(rows[i].trans_mm));
  }
  std::printf("AX=XB vs best OpenCV AX=XB: rotation %.1f%% better, translation %.1f%% better\n",
              100.0 * (1.0 - Mean(rows[0].rot_deg) / best_rot), 100.0 * (1.0 - Mean(rows[0].trans_mm) / best_tr));
  const double yb_rot = std::min(Mean(rows[7].rot_deg), Mean(rows[8].rot_deg));
  const double yb_tr = std::min(Mean(rows[7].trans_mm), Mean(rows[8].trans_mm));
  std::printf("AX=YB vs best of Shah/Li:   rotation %.1f%% better, translation %.1f%% better\n",
              100.0 * (1.0 - Mean(rows[1].rot_deg) / yb_rot), 100.0 * (1.0 - Mean(rows[1].trans_mm) / yb_tr));
}

void BM_HptAxXb(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const HandEyeSimData d = SimulateHandEye(10, {}, &rng);
  for (auto _ : state) benchmark::DoNotOptimize(CalibrateHandEye(d.X_W_F, d.X_C_B, MetreOptions()));
}
BENCHMARK(BM_HptAxXb)->Unit(benchmark::kMillisecond);

void BM_CvPark(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const HandEyeSimData d = SimulateHandEye(10, {}, &rng);
  for (auto _ : state) benchmark::DoNotOptimize(HandEyeClosedForm(d.X_W_F, d.X_C_B, HandEyeMethod::kPark));
}
BENCHMARK(BM_CvPark)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hpt::calib

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  hpt::calib::PrintTable(200);
  hpt::calib::PrintTable(2000);
  return 0;
}
