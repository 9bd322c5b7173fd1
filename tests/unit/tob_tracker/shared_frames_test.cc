// The chain on the independently rendered frames of tests/data/psvs_frames: a plain
// threshold + grey-weighted centroid written here, then the project's triangulator and tracker,
// against truth.csv (X_C_G of each frame).

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "hpt/testing/env.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"
#include "simple_centroids.h"
#include "vision_fixtures.h"

namespace hpt::tob_tracker {
namespace {

// The README's plain chain reaches 0.013 / 0.015 / 0.13 mm (x / y / z) and 0.6 deg RMS.
constexpr double kPlainChainXMm = 0.013;
constexpr double kPlainChainYMm = 0.015;
constexpr double kPlainChainZMm = 0.13;
constexpr double kPlainChainAngleDeg = 0.6;

struct ChainResult {
  Eigen::Vector3d pos_rms_mm;
  double angle_rms_deg;
  int frames;
};

ChainResult RunOnSharedFrames(int bias_iterations) {
  const auto dir = testing::FixtureDir() / "psvs_frames";
  const auto rows = testing::ReadCsv(dir / "truth.csv");
  const std::string rig = testing::ReadAll(dir / "rig.json");
  triangulator::TriangulatorConfig tcfg;
  tcfg.camera.m_mm = testing::JsonNumber(rig, "m");
  tcfg.camera.l_mm = testing::JsonNumber(rig, "l");
  TobTrackerConfig kcfg;
  kcfg.camera = tcfg.camera;
  kcfg.bias_iterations = bias_iterations;
  const auto tri = *triangulator::Triangulator::Create(tcfg);
  const auto tracker = *TobTracker::Create(kcfg);
  const double bg = testing::JsonNumber(rig, "bg");
  Eigen::Vector3d e2 = Eigen::Vector3d::Zero();
  double a2 = 0.0;
  int n = 0;
  for (const auto& r : rows) {
    const cv::Mat img = cv::imread((dir / r.at("file")).string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(img.type(), CV_8UC1);
    std::vector<triangulator::BlobCentroid> blobs;
    for (const auto& b : testing::SimpleCentroids(img, 80, bg))
      blobs.push_back(triangulator::BlobCentroid{b.u_px, b.v_px, b.area_px, b.u_grey_px, b.v_grey_px});
    EXPECT_EQ(blobs.size(), 6u) << r.at("file");
    std::vector<PointObservation> obs;
    for (const auto& p : tri.Process(blobs).points) obs.push_back(PointObservation{p.p_C_mm, p.cov_mm2, p.rectified});
    const TobEstimate e = tracker.Process(0, obs);
    EXPECT_EQ(e.status, TobStatus::kFull) << r.at("file");
    if (e.status != TobStatus::kFull) continue;
    Eigen::Matrix3d R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const char key[4] = {'r', static_cast<char>('0' + i), static_cast<char>('0' + j), '\0'};
        R(i, j) = testing::Num(r, key);
      }
    const Eigen::Vector3d t(testing::Num(r, "x"), testing::Num(r, "y"), testing::Num(r, "z"));
    const Eigen::Vector3d d = e.X_C_G.translation() - t;
    e2 += d.cwiseProduct(d);
    a2 += std::pow(RotationAngleBetween(e.X_C_G.linear(), R), 2);
    ++n;
  }
  return {(e2 / n).cwiseSqrt(), RadToDeg(std::sqrt(a2 / n)), n};
}

TEST(SharedFramesTest, ChainRecoversTheTruthPosesBetterThanThePlainChain) {
  const ChainResult with = RunOnSharedFrames(2);
  const ChainResult without = RunOnSharedFrames(0);
  std::printf("shared frames (%d): G RMS x %.4f y %.4f z %.4f mm, angle %.3f deg (bias correction on); "
              "x %.4f y %.4f z %.4f mm, %.3f deg (off)\n",
              with.frames, with.pos_rms_mm.x(), with.pos_rms_mm.y(), with.pos_rms_mm.z(), with.angle_rms_deg,
              without.pos_rms_mm.x(), without.pos_rms_mm.y(), without.pos_rms_mm.z(), without.angle_rms_deg);
  ASSERT_EQ(with.frames, 24);
  EXPECT_LE(with.pos_rms_mm.x(), kPlainChainXMm);
  EXPECT_LE(with.pos_rms_mm.y(), kPlainChainYMm);
  EXPECT_LE(with.pos_rms_mm.z(), kPlainChainZMm);
  EXPECT_LE(with.angle_rms_deg, kPlainChainAngleDeg);
  // The tilted-disc correction removes most of the remaining x / y error.
  EXPECT_LT(with.pos_rms_mm.head<2>().norm(), 0.7 * without.pos_rms_mm.head<2>().norm());
}

}  // namespace
}  // namespace hpt::tob_tracker
