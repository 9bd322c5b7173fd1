// Seeded Monte Carlo of the vision chain on the complex-image twin at the default rig (2 DN read
// noise, 0.8 px blur, lens distortion, tilts up to 45 deg, 450-750 mm): renderer -> a plain
// threshold + grey-weighted centroid (simple_centroids.h) -> triangulator -> tracker, against
// the renderer's truths (area centroids for the blobs and points, X_C_G for the pose).

#include <gtest/gtest.h>

#include <random>

#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/testing/eigen.h"
#include "hpt/testing/env.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"
#include "simple_centroids.h"

namespace hpt::tob_tracker {
namespace {

using psvs_grabber::ComplexImageTwin;
using psvs_grabber::TwinConfig;
using psvs_grabber::TwinTruth;
using triangulator::BlobCentroid;
using triangulator::Triangulator;
using triangulator::TriangulatorConfig;

constexpr int kThresholdDn = 80;
constexpr double kBackgroundDn = 20.0;
constexpr int kCalibrationFrames = 200;
// 300 seeded frames by default, the 1000 of docs/validation.md with HPT_FULL_MONTE_CARLO=1: the
// error / sigma ratios (about 1.03-1.06) have a standard error near 4 % at 300 frames.
const int kFrames = hpt::testing::MonteCarloCount(300, 1000);
constexpr double kCovarianceRatioBound = 1.2;

Pose RandomFacingPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> spin(-kPi, kPi), az(-kPi, kPi), tilt(0.0, DegToRad(45.0));
  std::uniform_real_distribution<double> z(450.0, 750.0), f(-0.07, 0.07);
  const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const double a = az(rng);
  const Eigen::Matrix3d R = RotationExp(tilt(rng) * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)) * R0 *
                            RotationExp({0.0, 0.0, spin(rng)});
  const double zz = z(rng);
  return MakePose(R, {f(rng) * zz - 0.07 * zz, f(rng) * zz, zz});
}

/// A frame is usable when all six discs are inside the image and well apart.
bool Usable(const TwinTruth& t, const std::array<bool, 3>& occluded) {
  for (int s = 0; s < 6; ++s) {
    if (occluded[static_cast<std::size_t>(s / 2)]) continue;
    const auto& a = t.discs[static_cast<std::size_t>(s / 2)][static_cast<std::size_t>(s % 2)];
    if (!a.rendered || !a.inside_image) return false;
    for (int q = s + 1; q < 6; ++q) {
      if (occluded[static_cast<std::size_t>(q / 2)]) continue;
      const auto& b = t.discs[static_cast<std::size_t>(q / 2)][static_cast<std::size_t>(q % 2)];
      if (!(a.bbox_px[2] + 6 < b.bbox_px[0] || b.bbox_px[2] + 6 < a.bbox_px[0] || a.bbox_px[3] + 6 < b.bbox_px[1] ||
            b.bbox_px[3] + 6 < a.bbox_px[1]))
        return false;
    }
  }
  return true;
}

struct Frame {
  TwinTruth truth;
  std::vector<BlobCentroid> blobs;
  std::vector<testing::SimpleBlob> simple;
};

class TwinMonteCarlo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    twin_ = std::move(*ComplexImageTwin::Create(TwinConfig{}));
  }
  static void TearDownTestSuite() { twin_.reset(); }

  /// Renders until a usable frame, measures its blobs.
  Frame Next(std::mt19937& rng, ComplexImageTwin* twin = nullptr) {
    ComplexImageTwin* tw = twin ? twin : twin_.get();
    Frame f;
    int attempts = 0;
    do {
      f.truth = tw->Render(RandomFacingPose(rng), &image_);
      ++attempts;
    } while (!Usable(f.truth, tw->config().occluded) && attempts < 1000);
    rejected_ += attempts - 1;
    f.simple = testing::SimpleCentroids(image_, kThresholdDn, kBackgroundDn);
    for (const auto& b : f.simple) f.blobs.push_back(BlobCentroid{b.u_px, b.v_px, b.area_px, b.u_grey_px, b.v_grey_px});
    return f;
  }

  static std::unique_ptr<ComplexImageTwin> twin_;
  cv::Mat image_;
  int rejected_ = 0;
};
std::unique_ptr<ComplexImageTwin> TwinMonteCarlo::twin_;

/// The truth disc (source, view) nearest a blob, within 1.5 px.
std::optional<std::pair<int, int>> Match(const TwinTruth& t, const Eigen::Vector2d& px) {
  for (int s = 0; s < 3; ++s)
    for (int v = 0; v < 2; ++v)
      if ((t.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(v)].area_centroid_px - px).norm() < 1.5)
        return std::make_pair(s, v);
  return std::nullopt;
}

/// Per-coordinate RMS of the grey and binary centroid errors against the area centroids.
std::pair<double, double> CentroidRms(const std::vector<Frame>& frames) {
  double g2 = 0, b2 = 0;
  int n = 0;
  for (const auto& f : frames)
    for (const auto& b : f.simple) {
      const auto m = Match(f.truth, {b.u_grey_px, b.v_grey_px});
      if (!m) continue;
      const Eigen::Vector2d truth = f.truth.discs[static_cast<std::size_t>(m->first)][static_cast<std::size_t>(m->second)].area_centroid_px;
      g2 += (Eigen::Vector2d(b.u_grey_px, b.v_grey_px) - truth).squaredNorm();
      b2 += (Eigen::Vector2d(b.u_px, b.v_px) - truth).squaredNorm();
      ++n;
    }
  return {std::sqrt(g2 / (2 * n)), std::sqrt(b2 / (2 * n))};
}

TEST_F(TwinMonteCarlo, ChainMeetsItsPropagatedBoundsOnSeededTwinFrames) {
  // Calibration frames fix the centroid noise the covariances assume.
  std::mt19937 cal_rng(1001);
  std::vector<Frame> cal;
  for (int i = 0; i < kCalibrationFrames; ++i) cal.push_back(Next(cal_rng));
  const auto [grey_sigma, binary_sigma] = CentroidRms(cal);
  std::printf("calibration: %d frames rejected for overlap or image bounds\n", rejected_);

  TriangulatorConfig tcfg;
  tcfg.centroid_sigma_px = grey_sigma;
  const Triangulator tri = *Triangulator::Create(tcfg);
  TobTrackerConfig kcfg;
  kcfg.centroid_sigma_px = grey_sigma;
  const TobTracker tracker = *TobTracker::Create(kcfg);
  TobTrackerConfig raw_cfg = kcfg;
  raw_cfg.bias_iterations = 0;
  const TobTracker raw_tracker = *TobTracker::Create(raw_cfg);

  std::mt19937 rng(2002);
  std::vector<Frame> frames;
  Eigen::Vector3d pt_err2 = Eigen::Vector3d::Zero(), pt_var = Eigen::Vector3d::Zero();
  double pos_err2 = 0, pos_var = 0, ang_err2 = 0, ang_var = 0, raw_pos_err2 = 0, raw_ang_err2 = 0;
  Eigen::Vector3d pos_axis_err2 = Eigen::Vector3d::Zero();
  int points = 0, full = 0;
  for (int i = 0; i < kFrames; ++i) {
    frames.push_back(Next(rng));
    const Frame& f = frames.back();
    ASSERT_EQ(f.blobs.size(), 6u) << "frame " << i;
    const auto r = tri.Process(f.blobs);
    ASSERT_EQ(r.points.size(), 3u) << "frame " << i;
    std::vector<PointObservation> obs;
    for (const auto& p : r.points) {
      obs.push_back(PointObservation{p.p_C_mm, p.cov_mm2, p.rectified});
      // 3D truth: eq. (4) on the undistorted area centroids of the pair's source.
      const auto m = Match(f.truth, tri.config().use_grey_centroid
                                        ? Eigen::Vector2d(f.blobs[static_cast<std::size_t>(p.right_blob)].u_grey_px,
                                                          f.blobs[static_cast<std::size_t>(p.right_blob)].v_grey_px)
                                        : Eigen::Vector2d::Zero());
      ASSERT_TRUE(m);
      const auto& d = f.truth.discs[static_cast<std::size_t>(m->first)];
      const auto truth = tri.camera().Triangulate(
          models::StereoPixels{*tri.camera().Undistort(d[0].area_centroid_px), *tri.camera().Undistort(d[1].area_centroid_px)});
      const Eigen::Vector3d e = p.p_C_mm - *truth;
      pt_err2 += e.cwiseProduct(e);
      pt_var += p.cov_mm2.diagonal();
      ++points;
    }
    const TobEstimate est = tracker.Process(0, obs);
    const TobEstimate raw = raw_tracker.Process(0, obs);
    ASSERT_EQ(est.status, TobStatus::kFull);
    ++full;
    const Eigen::Vector3d de = est.X_C_G.translation() - f.truth.X_C_G.translation();
    pos_err2 += de.squaredNorm();
    pos_axis_err2 += de.cwiseProduct(de);
    pos_var += est.position_cov_C_mm2.trace();
    ang_err2 += RotationLog(est.X_C_G.linear() * f.truth.X_C_G.linear().transpose()).squaredNorm();
    ang_var += est.angle_cov_C_rad2.trace();
    raw_pos_err2 += (raw.X_C_G.translation() - f.truth.X_C_G.translation()).squaredNorm();
    raw_ang_err2 += RotationLog(raw.X_C_G.linear() * f.truth.X_C_G.linear().transpose()).squaredNorm();
  }
  const auto [grey_rms, binary_rms] = CentroidRms(frames);
  const Eigen::Vector3d pt_ratio = (pt_err2.array() / pt_var.array()).sqrt();
  const double pos_ratio = std::sqrt(pos_err2 / pos_var), ang_ratio = std::sqrt(ang_err2 / ang_var);
  const Eigen::Vector3d pos_rms = (pos_axis_err2 / full).cwiseSqrt();
  std::printf(
      "twin MC, %d frames: centroid RMS per coordinate grey %.4f px, binary %.4f px (calibration %.4f / %.4f)\n"
      "  3D point error / propagated sigma: x %.3f y %.3f z %.3f (%d points)\n"
      "  G position RMS x %.4f y %.4f z %.4f mm; error / propagated: position %.3f, angle %.3f\n"
      "  angle RMS %.4f deg with bias correction, %.4f deg without; position RMS %.4f mm with, %.4f mm without\n",
      kFrames, grey_rms, binary_rms, grey_sigma, binary_sigma, pt_ratio.x(), pt_ratio.y(), pt_ratio.z(), points,
      pos_rms.x(), pos_rms.y(), pos_rms.z(), pos_ratio, ang_ratio, RadToDeg(std::sqrt(ang_err2 / full)),
      RadToDeg(std::sqrt(raw_ang_err2 / full)), std::sqrt(pos_err2 / full), std::sqrt(raw_pos_err2 / full));
  RecordProperty("grey_centroid_rms_px", std::to_string(grey_rms));
  RecordProperty("binary_centroid_rms_px", std::to_string(binary_rms));
  EXPECT_LE(grey_rms, 0.02);
  EXPECT_LE(binary_rms, 0.12);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(pt_ratio(k), kCovarianceRatioBound);
    EXPECT_GE(pt_ratio(k), 1.0 / kCovarianceRatioBound);
  }
  EXPECT_LE(pos_ratio, kCovarianceRatioBound);
  EXPECT_LE(ang_ratio, kCovarianceRatioBound);
  EXPECT_GE(pos_ratio, 1.0 / kCovarianceRatioBound);
  EXPECT_GE(ang_ratio, 1.0 / kCovarianceRatioBound);
}

TEST_F(TwinMonteCarlo, UndistortionOffIsMeasurablyWorseThanOn) {
  TriangulatorConfig on_cfg, off_cfg;
  off_cfg.camera.undistortion = false;
  TobTrackerConfig kon, koff;
  koff.camera.undistortion = false;
  const Triangulator on = *Triangulator::Create(on_cfg), off = *Triangulator::Create(off_cfg);
  const TobTracker ton = *TobTracker::Create(kon), toff = *TobTracker::Create(koff);
  std::mt19937 rng(3003);
  double e_on = 0, e_off = 0, a_on = 0, a_off = 0;
  int n = 0, n_off = 0;
  for (int i = 0; i < 200; ++i) {
    const Frame f = Next(rng);
    const auto run = [&](const Triangulator& tri, const TobTracker& tr) -> std::optional<TobEstimate> {
      std::vector<PointObservation> obs;
      for (const auto& p : tri.Process(f.blobs).points) obs.push_back(PointObservation{p.p_C_mm, p.cov_mm2, p.rectified});
      const TobEstimate e = tr.Process(0, obs);
      if (e.status != TobStatus::kFull) return std::nullopt;
      return e;
    };
    const auto a = run(on, ton);
    ASSERT_TRUE(a);
    e_on += (a->X_C_G.translation() - f.truth.X_C_G.translation()).squaredNorm();
    a_on += RotationLog(a->X_C_G.linear() * f.truth.X_C_G.linear().transpose()).squaredNorm();
    ++n;
    if (const auto b = run(off, toff)) {
      e_off += (b->X_C_G.translation() - f.truth.X_C_G.translation()).squaredNorm();
      a_off += RotationLog(b->X_C_G.linear() * f.truth.X_C_G.linear().transpose()).squaredNorm();
      ++n_off;
    }
  }
  ASSERT_GT(n_off, 100);
  const double rms_on = std::sqrt(e_on / n), rms_off = std::sqrt(e_off / n_off);
  std::printf("Undistortion on: G %.4f mm, %.3f deg RMS; off: G %.3f mm, %.3f deg RMS (%d of %d frames full)\n", rms_on,
              RadToDeg(std::sqrt(a_on / n)), rms_off, RadToDeg(std::sqrt(a_off / n_off)), n_off, n);
  EXPECT_GT(rms_off, 5.0 * rms_on);
}

TEST_F(TwinMonteCarlo, HiddenSourcesInTheImageGiveFlaggedPositionOnly) {
  TwinConfig cfg;
  auto twin = *ComplexImageTwin::Create(cfg);
  const Triangulator tri = *Triangulator::Create(TriangulatorConfig{});
  const TobTracker tracker = *TobTracker::Create(TobTrackerConfig{});
  std::mt19937 rng(4004);
  for (const std::array<bool, 3>& hidden : {std::array<bool, 3>{false, true, false}, {true, false, true}}) {
    twin->SetOccluded(hidden);
    for (int i = 0; i < 20; ++i) {
      const Frame f = Next(rng, twin.get());
      const int seen = 3 - (hidden[0] + hidden[1] + hidden[2]);
      ASSERT_EQ(f.blobs.size(), static_cast<std::size_t>(2 * seen));
      std::vector<PointObservation> obs;
      for (const auto& p : tri.Process(f.blobs).points) obs.push_back(PointObservation{p.p_C_mm, p.cov_mm2, p.rectified});
      const TobEstimate e = tracker.Process(0, obs);
      EXPECT_EQ(e.status, TobStatus::kPositionOnly);
      EXPECT_EQ(e.sources_seen, seen);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int s = 0; s < 3; ++s)
        if (!hidden[static_cast<std::size_t>(s)]) mean += f.truth.X_C_G * tracker.tob().sources_G()[static_cast<std::size_t>(s)];
      EXPECT_LT((e.X_C_G.translation() - mean / seen).norm(), 0.5);
    }
  }
}

}  // namespace
}  // namespace hpt::tob_tracker
