#include "hpt/calib/psvs_calibration.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "hpt/calib/psvs_tool.h"
#include "hpt/calib/synthetic_board.h"

namespace hpt::calib {
namespace {

models::PsvsCameraConfig TrueConfig() { return SyntheticPsvsTruth(); }

const ChessboardSpec kBoard{7, 5, 20.0};

// Board poses in C seen whole by both virtual views, then the measured (distorted) corners.
std::vector<PsvsBoardView> MakeViews(const models::PsvsCamera& cam, int n, double noise_px, std::mt19937_64* rng,
                                     std::vector<Pose>* truth_poses = nullptr) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  const auto corners = BoardCorners(kBoard);
  const Eigen::Vector3d centre_B(0.5 * (kBoard.cols - 1) * kBoard.square_mm, 0.5 * (kBoard.rows - 1) * kBoard.square_mm, 0);
  std::vector<PsvsBoardView> out;
  while (static_cast<int>(out.size()) < n) {
    const Eigen::Matrix3d R = RotationExp(Eigen::Vector3d(DegToRad(30.0) * u(*rng), DegToRad(30.0) * u(*rng), DegToRad(15.0) * u(*rng)));
    const Eigen::Vector3d c(30.0 * u(*rng), 60.0 * u(*rng), 450.0 + 250.0 * u01(*rng));
    const Pose X = MakePose(R, c - R * centre_B);
    PsvsBoardView v;
    v.board_points = corners;
    bool ok = true;
    for (const auto& p : corners) {
      const auto px = cam.ProjectDistorted(X * p);
      if (!px) { ok = false; break; }
      for (const Eigen::Vector2d& q : {px->right_px, px->left_px})
        ok &= q.x() > 20 && q.y() > 20 && q.x() < 619 && q.y() < 459;
      v.right_px.push_back(px->right_px + Eigen::Vector2d(noise(*rng), noise(*rng)));
      v.left_px.push_back(px->left_px + Eigen::Vector2d(noise(*rng), noise(*rng)));
    }
    if (!ok) continue;
    out.push_back(std::move(v));
    if (truth_poses) truth_poses->push_back(X);
  }
  return out;
}

TEST(PsvsCalibrationTest, NoiseFreeViewsRecoverTheModelExactly) {
  const auto cam = models::PsvsCamera::Create(TrueConfig());
  ASSERT_TRUE(cam.has_value());
  std::mt19937_64 rng(51);
  const auto views = MakeViews(*cam, 10, 0.0, &rng);
  PsvsCalibrationOptions opt;
  opt.nominal = TrueConfig();
  const auto r = CalibratePsvs(views, opt);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_LT(r->rms_px, 1e-6);
  EXPECT_NEAR(r->config.baseline_mm, 100.0, 1e-5);
  EXPECT_NEAR(*r->config.l_mm, cam->l_mm(), 1e-5);
  EXPECT_NEAR(r->config.u0_left_px - r->config.u0_right_px, 7.0, 1e-5);
  EXPECT_NEAR(r->config.a_u_px, 1000.0, 1e-5);
}

TEST(PsvsCalibrationTest, TheJointModelBeatsEachViewOnItsOwnAndItsSigmasAreHonest) {
  constexpr int kTrials = 30;
  constexpr double kNoisePx = 0.3;
  const auto cam = models::PsvsCamera::Create(TrueConfig());
  ASSERT_TRUE(cam.has_value());
  std::mt19937_64 rng(52);
  double joint_b = 0, sep_b = 0, joint_du = 0, sep_du = 0, joint_dv = 0, sep_dv = 0, joint_l = 0, sep_l = 0;
  double zb2 = 0, zl2 = 0;
  int aligned = 0;
  for (int t = 0; t < kTrials; ++t) {
    const auto views = MakeViews(*cam, 12, kNoisePx, &rng);
    PsvsCalibrationOptions opt;
    opt.nominal = TrueConfig();
    const auto r = CalibratePsvs(views, opt);
    ASSERT_TRUE(r.has_value()) << r.error().ToString();
    ASSERT_TRUE(r->covariance_valid);
    const double eb = r->config.baseline_mm - 100.0, el = *r->config.l_mm - cam->l_mm();
    joint_b += std::abs(eb) / kTrials;
    sep_b += std::abs(r->separate_b_mm - 100.0) / kTrials;
    joint_l += std::abs(el) / kTrials;
    sep_l += std::abs(r->separate_l_mm - cam->l_mm()) / kTrials;
    joint_du += std::abs(r->config.u0_left_px - r->config.u0_right_px - 7.0) / kTrials;
    sep_du += std::abs(r->separate_u0L_px - r->separate_u0R_px - 7.0) / kTrials;
    joint_dv += std::abs(r->config.v0_left_px - r->config.v0_right_px + 1.8) / kTrials;
    sep_dv += std::abs(r->separate_v0L_px - r->separate_v0R_px + 1.8) / kTrials;
    zb2 += std::pow(eb / r->b_std_mm, 2) / kTrials;
    zl2 += std::pow(el / r->l_std_mm, 2) / kTrials;
    aligned += r->alignment.aligned ? 1 : 0;
  }
  std::printf("mean |error|: b joint %.4f vs separate %.4f mm; l joint %.4f vs separate %.4f mm;\n"
              "  u0L-u0R joint %.4f vs separate %.4f px; v0L-v0R joint %.4f vs separate %.4f px;\n"
              "  RMS z-score b %.3f, l %.3f; aligned %d/%d\n",
              joint_b, sep_b, joint_l, sep_l, joint_du, sep_du, joint_dv, sep_dv, std::sqrt(zb2), std::sqrt(zl2), aligned,
              kTrials);
  EXPECT_LT(joint_b, sep_b);
  EXPECT_LT(joint_du, sep_du);
  EXPECT_LT(joint_dv, sep_dv);
  // "Recovered within the reported uncertainty": the normalised errors have unit RMS (+-35% for
  // 30 trials).
  EXPECT_NEAR(std::sqrt(zb2), 1.0, 0.35);
  EXPECT_NEAR(std::sqrt(zl2), 1.0, 0.35);
  EXPECT_GE(aligned, kTrials * 8 / 10);
}

TEST(PsvsCalibrationTest, AMirrorTiltedAboutTheOpticalAxisFailsTheAlignmentCheck) {
  const auto cam = models::PsvsCamera::Create(TrueConfig());
  ASSERT_TRUE(cam.has_value());
  std::mt19937_64 rng(54);
  std::vector<Pose> poses;
  auto views = MakeViews(*cam, 12, 0.1, &rng, &poses);
  // The left virtual camera rolled by 0.6 deg about its optical axis.
  const Eigen::Matrix3d roll = RotationExp(Eigen::Vector3d(0, 0, DegToRad(0.6)));
  const Eigen::Vector3d O_L = cam->left().centre_mm;
  std::normal_distribution<double> noise(0.0, 0.1);
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t i = 0; i < views[v].board_points.size(); ++i) {
      const Eigen::Vector3d p = roll * (poses[v] * views[v].board_points[i] - O_L) + O_L;
      views[v].left_px[i] = cam->Distort(*cam->left().Project(p)) + Eigen::Vector2d(noise(rng), noise(rng));
    }
  }
  PsvsCalibrationOptions opt;
  opt.nominal = TrueConfig();
  const auto r = CalibratePsvs(views, opt);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  std::printf("%s", r->alignment.text.c_str());
  EXPECT_FALSE(r->alignment.aligned);
}

TEST(PsvsCalibrationTest, TooFewViewsAreRefused) {
  const auto cam = models::PsvsCamera::Create(TrueConfig());
  ASSERT_TRUE(cam.has_value());
  std::mt19937_64 rng(53);
  PsvsCalibrationOptions opt;
  opt.nominal = TrueConfig();
  const auto r = CalibratePsvs(MakeViews(*cam, 2, 0.0, &rng), opt);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("at least 3"), std::string::npos);
}

}  // namespace
}  // namespace hpt::calib
