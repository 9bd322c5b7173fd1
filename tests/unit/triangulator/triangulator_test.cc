#include "hpt/triangulator/triangulator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "hpt/testing/eigen.h"

namespace hpt::triangulator {
namespace {

Triangulator Default() { return *Triangulator::Create(TriangulatorConfig{}); }

BlobCentroid At(const Eigen::Vector2d& px) { return BlobCentroid{px.x(), px.y(), 50.0, px.x(), px.y()}; }

Pose FacingPose(double spin_rad, const Eigen::Vector3d& t, double tilt_x_rad = 0.0) {
  return MakePose(RotationExp({tilt_x_rad, 0.0, 0.0}) * Eigen::Vector3d(1, -1, -1).asDiagonal() *
                      RotationExp({0.0, 0.0, spin_rad}),
                  t);
}

/// The six distorted blob positions of the TOB at X_C_G, shuffled; truth[i] = source of blob i
/// (0..2) and view (0 right, 1 left).
std::vector<BlobCentroid> Blobs(const Triangulator& tri, const models::TobModel& tob, const Pose& X_C_G,
                                std::mt19937& rng, std::vector<std::pair<int, int>>* truth) {
  std::vector<std::pair<BlobCentroid, std::pair<int, int>>> all;
  for (int s = 0; s < 3; ++s) {
    const auto px = tri.camera().ProjectDistorted(X_C_G * tob.sources_G()[static_cast<std::size_t>(s)]);
    all.push_back({At(px->right_px), {s, 0}});
    all.push_back({At(px->left_px), {s, 1}});
  }
  std::shuffle(all.begin(), all.end(), rng);
  std::vector<BlobCentroid> out;
  truth->clear();
  for (auto& [b, t] : all) {
    out.push_back(b);
    truth->push_back(t);
  }
  return out;
}

TEST(TriangulatorTest, ExactBlobsGiveTheSourcesToANanometre) {
  const Triangulator tri = Default();
  const auto tob = *models::TobModel::Create(models::TobModelConfig{});
  std::mt19937 rng(5);
  const Pose X_C_G = FacingPose(0.4, {-30.0, 15.0, 620.0}, 0.3);
  std::vector<std::pair<int, int>> truth;
  const auto blobs = Blobs(tri, tob, X_C_G, rng, &truth);
  const TriangulationResult r = tri.Process(blobs);
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_EQ(r.unpaired_blobs, 0);
  EXPECT_FALSE(r.too_many_blobs);
  EXPECT_NEAR(r.side_rms_mm, 0.0, 1e-6);
  for (const StereoPoint& p : r.points) {
    const auto [sr, vr] = truth[static_cast<std::size_t>(p.right_blob)];
    const auto [sl, vl] = truth[static_cast<std::size_t>(p.left_blob)];
    EXPECT_EQ(sr, sl);
    EXPECT_EQ(vr, 0);
    EXPECT_EQ(vl, 1);
    EXPECT_EIGEN_NEAR(p.p_C_mm, X_C_G * tob.sources_G()[static_cast<std::size_t>(sr)], 1e-9);
    EXPECT_LT(std::abs(p.scanline_residual_px), 1e-9);
  }
}

TEST(TriangulatorTest, TwoSourcesOnOneScanLineArePairedByTheTobModel) {
  // Spins that line up two sources on one image row: every pairing of those four blobs passes
  // the scan-line test; the triangle decides.
  const Triangulator tri = Default();
  const auto tob = *models::TobModel::Create(models::TobModelConfig{});
  std::mt19937 rng(17);
  int tested = 0;
  for (double spin_deg = 0.0; spin_deg < 360.0; spin_deg += 0.5) {
    const Pose X_C_G = FacingPose(DegToRad(spin_deg), {-45.0, 5.0, 650.0});
    std::array<double, 3> v{};
    for (int s = 0; s < 3; ++s) v[static_cast<std::size_t>(s)] = tri.camera().ProjectDistorted(X_C_G * tob.sources_G()[static_cast<std::size_t>(s)])->right_px.y();
    const bool aligned = std::abs(v[0] - v[1]) < 0.5 || std::abs(v[1] - v[2]) < 0.5 || std::abs(v[0] - v[2]) < 0.5;
    if (!aligned) continue;
    ++tested;
    std::vector<std::pair<int, int>> truth;
    const auto blobs = Blobs(tri, tob, X_C_G, rng, &truth);
    const TriangulationResult r = tri.Process(blobs);
    ASSERT_EQ(r.points.size(), 3u) << spin_deg;
    for (const StereoPoint& p : r.points) {
      EXPECT_EQ(truth[static_cast<std::size_t>(p.right_blob)].first, truth[static_cast<std::size_t>(p.left_blob)].first)
          << "spin " << spin_deg;
    }
  }
  EXPECT_GE(tested, 6);
}

TEST(TriangulatorTest, MoreThanMaxBlobsIsFlaggedWithoutPoints) {
  const Triangulator tri = Default();
  ASSERT_EQ(tri.config().max_blobs, 12);
  std::vector<BlobCentroid> blobs;
  for (int i = 0; i < 13; ++i) blobs.push_back(At({20.0 + 45 * i, 240.0}));
  const TriangulationResult r = tri.Process(blobs);
  EXPECT_TRUE(r.too_many_blobs);
  EXPECT_TRUE(r.points.empty());
  EXPECT_EQ(r.unpaired_blobs, 13);
}

TEST(TriangulatorTest, AtMostThreePairsAreChosenAndSuspectOnesDropped) {
  // Seven pairs on separate scan lines at one depth: the choice keeps three (one per source).
  const Triangulator tri = Default();
  std::vector<BlobCentroid> blobs;
  for (int i = 0; i < 4; ++i) {
    blobs.push_back(At({200.0, 100.0 + 60 * i}));
    blobs.push_back(At({360.0, 100.0 + 60 * i}));
  }
  TriangulationResult r = tri.Process(blobs);
  EXPECT_EQ(r.points.size(), 3u);
  EXPECT_EQ(r.unpaired_blobs, 2);
  // A blob flagged not_disc: its pair is taken and dropped; one touching the border: its
  // point's sigma is inflated by border_sigma_factor.
  blobs.resize(4);
  blobs[0].not_disc = true;
  blobs[2].touches_border = true;
  r = tri.Process(blobs);
  ASSERT_EQ(r.points.size(), 1u);
  EXPECT_EQ(r.merged_pairs, 1);
  EXPECT_EQ(r.border_pairs, 1);
  EXPECT_DOUBLE_EQ(r.points[0].sigma_scale, tri.config().border_sigma_factor);
  const auto plain = tri.TriangulatePair(r.points[0].measured.right_px, r.points[0].measured.left_px);
  ASSERT_TRUE(plain);
  EXPECT_NEAR(r.points[0].cov_mm2(2, 2), plain->cov_mm2(2, 2) * std::pow(tri.config().border_sigma_factor, 2),
              1e-9 * plain->cov_mm2(2, 2));
}

TEST(TriangulatorTest, PairOffTheScanLineGivesNoPointAndCountsTheBlobs) {
  const Triangulator tri = Default();
  const auto px = tri.camera().ProjectDistorted({-20.0, 10.0, 600.0});
  const auto ok = tri.Process(std::vector<BlobCentroid>{At(px->right_px), At(px->left_px)});
  ASSERT_EQ(ok.points.size(), 1u);
  const auto off = tri.Process(std::vector<BlobCentroid>{At(px->right_px), At(px->left_px + Eigen::Vector2d(0, 2.5))});
  EXPECT_TRUE(off.points.empty());
  EXPECT_EQ(off.unpaired_blobs, 2);
}

TEST(TriangulatorTest, DisparityOutsideTheWorkingRangeGivesNoPoint) {
  const Triangulator tri = Default();
  const auto px = tri.camera().ProjectDistorted({-20.0, 10.0, 3000.0});  // beyond max_z_mm
  const auto r = tri.Process(std::vector<BlobCentroid>{At(px->right_px), At(px->left_px)});
  EXPECT_TRUE(r.points.empty());
  EXPECT_EQ(r.unpaired_blobs, 2);
}

TEST(TriangulatorTest, ExtraGlintIsLeftUnpaired) {
  const Triangulator tri = Default();
  const auto tob = *models::TobModel::Create(models::TobModelConfig{});
  std::mt19937 rng(3);
  std::vector<std::pair<int, int>> truth;
  const auto all = Blobs(tri, tob, FacingPose(1.0, {-30.0, 0.0, 600.0}), rng, &truth);
  std::vector<BlobCentroid> blobs;  // source C hidden, a glint instead
  for (std::size_t i = 0; i < all.size(); ++i)
    if (truth[i].first != 2) blobs.push_back(all[i]);
  blobs.push_back(At({600.0, 30.0}));
  const TriangulationResult r = tri.Process(blobs);
  EXPECT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.unpaired_blobs, 1);
}

TEST(TriangulatorTest, PropagatedCovarianceMatchesMonteCarloScatter) {
  TriangulatorConfig cfg;
  cfg.centroid_sigma_px = 0.05;
  const Triangulator tri = *Triangulator::Create(cfg);
  std::mt19937 rng(2024);
  std::normal_distribution<double> noise(0.0, cfg.centroid_sigma_px);
  std::uniform_real_distribution<double> z(450.0, 750.0), xy(-0.15, 0.15);
  Eigen::Vector3d err2 = Eigen::Vector3d::Zero(), var = Eigen::Vector3d::Zero();
  double mahalanobis = 0.0;
  constexpr int kTrials = 4000;
  for (int i = 0; i < kTrials; ++i) {
    const double zz = z(rng);
    const Eigen::Vector3d p(xy(rng) * zz - 0.07 * zz, xy(rng) * zz, zz);
    const auto px = tri.camera().ProjectDistorted(p);
    const Eigen::Vector2d r = px->right_px + Eigen::Vector2d(noise(rng), noise(rng));
    const Eigen::Vector2d l = px->left_px + Eigen::Vector2d(noise(rng), noise(rng));
    const auto sp = tri.TriangulatePair(r, l);
    ASSERT_TRUE(sp);
    const Eigen::Vector3d e = sp->p_C_mm - p;
    err2 += e.cwiseProduct(e);
    var += sp->cov_mm2.diagonal();
    mahalanobis += e.dot(sp->cov_mm2.inverse() * e);
  }
  const Eigen::Vector3d ratio = (err2.array() / var.array()).sqrt();
  std::printf("3D error RMS / propagated sigma: x %.3f y %.3f z %.3f; mean Mahalanobis^2 %.3f (3 expected)\n",
              ratio.x(), ratio.y(), ratio.z(), mahalanobis / kTrials);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(ratio(k), 1.1);
    EXPECT_GT(ratio(k), 0.9);
  }
  EXPECT_NEAR(mahalanobis / kTrials, 3.0, 0.25);
}

TEST(TriangulatorTest, UndistortionOffIsMeasurablyWorseOnADistortedImage) {
  TriangulatorConfig off_cfg;
  off_cfg.camera.undistortion = false;
  const Triangulator on = Default();
  const Triangulator off = *Triangulator::Create(off_cfg);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> z(450.0, 750.0), xy(-0.15, 0.15);
  double e_on = 0.0, e_off = 0.0;
  int n_off = 0;
  for (int i = 0; i < 300; ++i) {
    const double zz = z(rng);
    const Eigen::Vector3d p(xy(rng) * zz - 0.07 * zz, xy(rng) * zz, zz);
    const auto px = on.camera().ProjectDistorted(p);
    e_on += (on.TriangulatePair(px->right_px, px->left_px)->p_C_mm - p).squaredNorm();
    if (auto q = off.TriangulatePair(px->right_px, px->left_px)) {
      e_off += (q->p_C_mm - p).squaredNorm();
      ++n_off;
    }
  }
  const double rms_on = std::sqrt(e_on / 300), rms_off = std::sqrt(e_off / n_off);
  std::printf("Undistortion on: %.2e mm RMS, off: %.3f mm RMS\n", rms_on, rms_off);
  EXPECT_LT(rms_on, 1e-8);
  EXPECT_GT(rms_off, 0.5);
}

TEST(TriangulatorConfigTest, DefaultsAreValidAndInvalidValuesAreNamed) {
  EXPECT_TRUE(TriangulatorConfig{}.Validate());
  TriangulatorConfig c;
  c.y_disp_px = 0.0;
  c.max_z_mm = 100.0;
  c.max_blobs = 20;
  c.camera.a_v_px = 0.0;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  for (const char* f : {"y_disp_px: 0", "max_z_mm: 100", "max_blobs: 20", "camera.a_v_px: 0"})
    EXPECT_NE(s.error().message.find(f), std::string::npos) << f << " in " << s.error().message;
}

TEST(TriangulatorConfigTest, SaveThenLoadRoundTrips) {
  TriangulatorConfig c;
  c.y_disp_px = 1.5;
  c.camera.undistortion = false;
  const auto text = ConfigToString(c);
  const auto back = LoadConfigFromString<TriangulatorConfig>(text);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(ConfigToString(*back), text);
}

}  // namespace
}  // namespace hpt::triangulator
