// The blob stage, timed on the same frames in one run:
//  - full search: the extractor on an image it has not seen (tracking reset),
//  - tracking: the extractor on an image shifted by (1.5, -1.0) px from the one it saw last,
//  - the OpenCV baseline: threshold + connectedComponentsWithStats + centroids + area filter.
// Frames: the shared independent frames (data/psvs_frames, 640x480) and the same frames scaled
// 2x and padded to 1280x1024 (discs of radius 10-18 px, as with a_u = 2000 px).
// Prints p50 and p99 per case, and each ratio to the baseline (targets: tracking <= 0.5x and full
// search <= 1.0x the baseline's p99). OpenCV runs on one thread, as the extractor does.
//
// Usage: bench_vision_blob [repetitions per frame, default 40] [frames folder]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/testing/env.h"

namespace {

using hpt::blob_extractor::BlobExtractor;
using hpt::blob_extractor::BlobExtractorConfig;
using hpt::blob_extractor::BlobSet;
using hpt::blob_extractor::ImageView;
using Clock = std::chrono::steady_clock;

struct Stats {
  double p50_us = 0.0;
  double p99_us = 0.0;
};

Stats Percentiles(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  auto at = [&](double q) { return us[std::min(us.size() - 1, static_cast<std::size_t>(q * static_cast<double>(us.size())))]; };
  return {at(0.50), at(0.99)};
}

ImageView View(const cv::Mat& m) { return ImageView{m.data, m.cols, m.rows, static_cast<int>(m.step)}; }

struct Case {
  Stats full, track, opencv;
  int blobs_full = 0, blobs_track = 0, blobs_cv = 0, samples = 0;
};

Case Run(const std::vector<cv::Mat>& frames, const std::vector<cv::Mat>& shifted, const BlobExtractorConfig& cfg,
         int reps) {
  auto ex = BlobExtractor::Create(cfg);
  if (!ex) {
    std::fprintf(stderr, "%s\n", ex.error().ToString().c_str());
    std::exit(1);
  }
  BlobSet s;
  std::vector<double> full_us, track_us, cv_us;
  Case c;
  cv::Mat bin, labels, stats, centroids;
  const double level = cfg.threshold_dn - 1;  // g >= T  <=>  g > T - 1
  for (int r = 0; r < reps; ++r) {
    for (std::size_t i = 0; i < frames.size(); ++i) {
      // Full search.
      (*ex)->ResetTracking();
      auto t0 = Clock::now();
      (void)(*ex)->Extract(View(frames[i]), &s);
      auto t1 = Clock::now();
      benchmark::DoNotOptimize(s);
      full_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      c.blobs_full += s.count;
      // Tracking: the extractor saw frames[i]; now the shifted copy.
      t0 = Clock::now();
      (void)(*ex)->Extract(View(shifted[i]), &s);
      t1 = Clock::now();
      benchmark::DoNotOptimize(s);
      track_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      c.blobs_track += s.tracking ? s.count : 0;
      // OpenCV baseline.
      t0 = Clock::now();
      cv::threshold(frames[i], bin, level, 255, cv::THRESH_BINARY);
      const int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, 8, CV_32S);
      int kept = 0;
      double sum = 0.0;
      for (int k = 1; k < n; ++k) {
        const int area = stats.at<int>(k, cv::CC_STAT_AREA);
        if (area < cfg.min_area_px || area > cfg.max_area_px) continue;
        sum += centroids.at<double>(k, 0) + centroids.at<double>(k, 1);
        ++kept;
      }
      t1 = Clock::now();
      benchmark::DoNotOptimize(sum);
      cv_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      c.blobs_cv += kept;
      ++c.samples;
    }
  }
  c.full = Percentiles(full_us);
  c.track = Percentiles(track_us);
  c.opencv = Percentiles(cv_us);
  return c;
}

void Print(const char* size, const Case& c) {
  auto row = [&](const char* name, const Stats& s, int blobs) {
    std::printf("%-10s %-26s %9.1f %9.1f %8.2fx %8.2fx %8.2f\n", size, name, s.p50_us, s.p99_us,
                s.p50_us / c.opencv.p50_us, s.p99_us / c.opencv.p99_us, static_cast<double>(blobs) / c.samples);
  };
  row("tracking", c.track, c.blobs_track);
  row("full search", c.full, c.blobs_full);
  row("OpenCV threshold+CCstats", c.opencv, c.blobs_cv);
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(1, std::atoi(argv[1])) : 40;
  const std::filesystem::path dir =
      argc > 2 ? std::filesystem::path(argv[2]) : hpt::testing::FixtureDir() / "psvs_frames";
  cv::setNumThreads(1);
  std::vector<cv::Mat> vga, vga_shift, sxga, sxga_shift;
  for (int i = 0;; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d.png", i);
    if (!std::filesystem::exists(dir / name)) break;
    cv::Mat m = cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) break;
    const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 1.5, 0, 1, -1.0);
    cv::Mat ms;
    cv::warpAffine(m, ms, shift, m.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    vga.push_back(m);
    vga_shift.push_back(ms);
    cv::Mat big, big_s, padded, padded_s;
    cv::resize(m, big, cv::Size(1280, 960), 0, 0, cv::INTER_LINEAR);
    cv::resize(ms, big_s, cv::Size(1280, 960), 0, 0, cv::INTER_LINEAR);
    cv::copyMakeBorder(big, padded, 32, 32, 0, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(big_s, padded_s, 32, 32, 0, 0, cv::BORDER_REPLICATE);
    sxga.push_back(padded);
    sxga_shift.push_back(padded_s);
  }
  if (vga.empty()) {
    std::fprintf(stderr, "no frame_00000.png in %s\n", dir.string().c_str());
    return 1;
  }
  BlobExtractorConfig cfg_vga;
  BlobExtractorConfig cfg_sxga;
  cfg_sxga.width_px = 1280;
  cfg_sxga.height_px = 1024;
  cfg_sxga.cross = hpt::blob_extractor::CrossTemplate::k9x9;
  cfg_sxga.min_area_px = 120;
  cfg_sxga.track_margin_px = 20;
  const Case a = Run(vga, vga_shift, cfg_vga, reps);
  const Case b = Run(sxga, sxga_shift, cfg_sxga, reps);
  std::printf("blob stage, %zu frames x %d repetitions, one thread\n", vga.size(), reps);
  std::printf("%-10s %-26s %9s %9s %9s %9s %8s\n", "image", "case", "p50_us", "p99_us", "p50/cv", "p99/cv", "blobs");
  Print("640x480", a);
  Print("1280x1024", b);
  return 0;
}
