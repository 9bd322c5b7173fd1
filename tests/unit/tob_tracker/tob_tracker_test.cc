#include "hpt/tob_tracker/tob_tracker.h"

#include <gtest/gtest.h>

#include <string>

#include <random>

#include "hpt/testing/eigen.h"
#include "hpt/tob_tracker/tob_tracker_component.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::tob_tracker {
namespace {

using triangulator::BlobCentroid;
using triangulator::Triangulator;
using triangulator::TriangulatorConfig;

TobTracker DefaultTracker() { return *TobTracker::Create(TobTrackerConfig{}); }

Pose RandomFacingPose(std::mt19937& rng, double max_tilt_deg) {
  std::uniform_real_distribution<double> spin(-kPi, kPi), az(-kPi, kPi), tilt(0.0, DegToRad(max_tilt_deg));
  std::uniform_real_distribution<double> z(450.0, 750.0), f(-0.08, 0.08);
  const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const double a = az(rng);
  const Eigen::Matrix3d R = RotationExp(tilt(rng) * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)) * R0 *
                            RotationExp({0.0, 0.0, spin(rng)});
  const double zz = z(rng);
  return MakePose(R, {f(rng) * zz - 0.07 * zz, f(rng) * zz, zz});
}

std::vector<PointObservation> ToObservations(const triangulator::TriangulationResult& r) {
  std::vector<PointObservation> out;
  for (const auto& p : r.points) out.push_back(PointObservation{p.p_C_mm, p.cov_mm2, p.rectified});
  return out;
}

/// Blobs at the exact projected centres plus Gaussian noise, shuffled; `source_of[i]` the truth.
std::vector<BlobCentroid> NoisyBlobs(const Triangulator& tri, const models::TobModel& tob, const Pose& X_C_G,
                                     double sigma_px, std::mt19937& rng, const std::array<bool, 3>& hidden = {}) {
  std::normal_distribution<double> n(0.0, sigma_px);
  std::vector<BlobCentroid> out;
  for (int s = 0; s < 3; ++s) {
    if (hidden[static_cast<std::size_t>(s)]) continue;
    const auto px = tri.camera().ProjectDistorted(X_C_G * tob.sources_G()[static_cast<std::size_t>(s)]);
    for (const Eigen::Vector2d& q : {px->right_px, px->left_px}) {
      const Eigen::Vector2d m = q + Eigen::Vector2d(n(rng), n(rng));
      out.push_back(BlobCentroid{m.x(), m.y(), 50.0, m.x(), m.y()});
    }
  }
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

TEST(FlangePoseHistoryTest, InterpolatesAtTheCaptureTimeAndRefusesOldStamps) {
  FlangePoseHistory h(4);
  const Pose a = MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0});
  const Pose b = MakePose(RotationExp({0, 0, 0.2}), {10, 0, 0});
  EXPECT_TRUE(h.Add(1000, a));
  EXPECT_TRUE(h.Add(2000, b));
  EXPECT_FALSE(h.Add(1500, a));
  const auto mid = h.At(1250, 0);
  ASSERT_TRUE(mid);
  EXPECT_EIGEN_NEAR(mid->translation(), Eigen::Vector3d(2.5, 0, 0), 1e-12);
  EXPECT_NEAR(RotationLog(mid->linear()).z(), 0.05, 1e-12);
  EXPECT_FALSE(h.At(2600, 500));
  EXPECT_TRUE(h.At(2400, 500));
  EXPECT_FALSE(h.At(100, 500));
  for (int i = 3; i < 10; ++i) h.Add(i * 1000, b);
  EXPECT_EQ(h.size(), 4u);
}

TEST(FlangePoseHistoryTest, ExtrapolatesAtConstantVelocityWithinTheBoundOnly) {
  // 28 ms cycles at 100 mm/s along x and 60 deg/s about z: the ALTER limits.
  constexpr TimeNs kT = 28'000'000;
  const auto pose_at = [](TimeNs t) {
    const double s = NsToSeconds(t);
    return MakePose(RotationExp({0, 0, DegToRad(60.0) * s}), {100.0 * s, 5.0, -2.0});
  };
  FlangePoseHistory h;
  for (int k = 0; k < 3; ++k) h.Add(k * kT, pose_at(k * kT));
  const TimeNs bound = 30'000'000;
  // Beyond the newest: the motion continued (not the zero-order hold: 1.6 mm at 16 ms).
  for (const TimeNs dt : {TimeNs{1'000'000}, TimeNs{16'000'000}, bound}) {
    const auto X = h.At(2 * kT + dt, bound);
    ASSERT_TRUE(X) << dt;
    EXPECT_EIGEN_NEAR(X->matrix(), pose_at(2 * kT + dt).matrix(), 1e-9);
  }
  // Before the oldest, the same within the bound.
  const auto before = h.At(-10'000'000, bound);
  ASSERT_TRUE(before);
  EXPECT_EIGEN_NEAR(before->matrix(), pose_at(-10'000'000).matrix(), 1e-9);
  // Past the bound on either side: no flange pose (the one meaning), never a stale one.
  EXPECT_FALSE(h.At(2 * kT + bound + 1, bound));
  EXPECT_FALSE(h.At(-bound - 1, bound));
  EXPECT_EQ(h.NewestStamp().value(), 2 * kT);
  // One sample, or two too far apart for a velocity: the end pose is held within the bound.
  FlangePoseHistory one;
  one.Add(0, pose_at(0));
  EXPECT_EIGEN_NEAR(one.At(10'000'000, bound)->matrix(), pose_at(0).matrix(), 1e-12);
  FlangePoseHistory gap;
  gap.Add(0, pose_at(0));
  gap.Add(FlangePoseHistory::kMaxVelocityBaseNs + 1, pose_at(kT));
  EXPECT_EIGEN_NEAR(gap.At(FlangePoseHistory::kMaxVelocityBaseNs + 10'000'000, bound)->matrix(),
                    pose_at(kT).matrix(), 1e-12);
  EXPECT_FALSE(FlangePoseHistory().At(0, bound));
}

TEST(TobTrackerTest, ExactPointsGiveThePoseAndTheTip) {
  TobTrackerConfig cfg;
  cfg.x_f_c_mm = {5.0, -10.0, 120.0};
  cfg.x_f_c_ypr_deg = {0.0, 0.0, 180.0};
  const TobTracker tracker = *TobTracker::Create(cfg);
  const auto tri = *Triangulator::Create(TriangulatorConfig{});
  std::mt19937 rng(1);
  const Pose X_C_G = RandomFacingPose(rng, 40.0);
  const Pose X_W_F0 = MakePose(RotationExp({0.1, 0.2, -0.3}), {900, 100, 400});
  const Pose X_W_F1 = MakePose(RotationExp({0.1, 0.25, -0.3}), {910, 100, 400});
  TobTracker t = tracker;
  t.AddFlangePose(0, X_W_F0);
  t.AddFlangePose(28'000'000, X_W_F1);
  const auto r = tri.Process(NoisyBlobs(tri, t.tob(), X_C_G, 0.0, rng));
  const auto obs = ToObservations(r);
  const TobEstimate e = t.Process(14'000'000, obs);
  ASSERT_EQ(e.status, TobStatus::kFull);
  EXPECT_EQ(e.sources_seen, 3);
  EXPECT_EQ(e.source_mask, 7u);
  // The tilted-disc correction is a no-op for exact centres only to its own size (< 0.03 px).
  EXPECT_EIGEN_NEAR(e.X_C_G.matrix(), X_C_G.matrix(), 0.3);
  TobTrackerConfig no_bias = cfg;
  no_bias.bias_iterations = 0;
  TobTracker t0 = *TobTracker::Create(no_bias);
  t0.AddFlangePose(0, X_W_F0);
  t0.AddFlangePose(28'000'000, X_W_F1);
  const TobEstimate e0 = t0.Process(14'000'000, obs);
  EXPECT_EIGEN_NEAR(e0.X_C_G.matrix(), X_C_G.matrix(), 1e-8);
  ASSERT_TRUE(e0.world_valid);
  const Pose X_W_F = InterpolatePose(X_W_F0, X_W_F1, 0.5);
  EXPECT_EIGEN_NEAR(e0.X_W_F.matrix(), X_W_F.matrix(), 1e-9);
  EXPECT_EIGEN_NEAR(e0.X_W_G.matrix(), (X_W_F * t0.X_F_C() * X_C_G).matrix(), 1e-8);
  EXPECT_EIGEN_NEAR(e0.X_W_P.translation(), (X_W_F * t0.X_F_C() * X_C_G * Eigen::Vector3d(0, 0, -120)), 1e-8);
  const StateVector sv = ToStateVector(e0.X_W_G);
  EXPECT_NEAR(e0.w_g.yaw_deg, sv.yaw_deg, 1e-9);
  EXPECT_NEAR(e0.c_p.z_mm, (X_C_G * Eigen::Vector3d(0, 0, -120)).z(), 1e-8);
}

TEST(TobTrackerTest, LatestModeUsesTheNewestFlangePose) {
  TobTrackerConfig cfg;
  cfg.flange_mode = FlangeMode::kLatest;
  cfg.bias_iterations = 0;
  TobTracker t = *TobTracker::Create(cfg);
  const auto tri = *Triangulator::Create(TriangulatorConfig{});
  std::mt19937 rng(2);
  t.AddFlangePose(0, MakeTranslation(0, 0, 0));
  t.AddFlangePose(1000, MakeTranslation(100, 0, 0));
  const auto obs = ToObservations(tri.Process(NoisyBlobs(tri, t.tob(), RandomFacingPose(rng, 30.0), 0.0, rng)));
  const TobEstimate e = t.Process(0, obs);
  ASSERT_TRUE(e.world_valid);
  EXPECT_NEAR(e.X_W_F.translation().x(), 100.0, 1e-12);
}

TEST(TobTrackerTest, NoFlangePoseNearTheCaptureTimeLeavesTheWorldPoseInvalid) {
  TobTracker t = DefaultTracker();
  const auto tri = *Triangulator::Create(TriangulatorConfig{});
  std::mt19937 rng(3);
  t.AddFlangePose(0, MakeTranslation(0, 0, 0));
  const auto obs = ToObservations(tri.Process(NoisyBlobs(tri, t.tob(), RandomFacingPose(rng, 30.0), 0.0, rng)));
  const TobEstimate e = t.Process(SecondsToNs(1.0), obs);
  EXPECT_EQ(e.status, TobStatus::kFull);
  EXPECT_FALSE(e.world_valid);
  EXPECT_NE(e.note.find("no flange pose within 48"), std::string::npos) << e.note;
  // On the wire: seen, but without world poses (never kTobFull with identity world poses).
  EXPECT_EQ(TobStatusCode(e), msg::kTobNoWorldPose);
  // Before any flange pose: the same, and the note says so.
  const TobEstimate first = DefaultTracker().Process(0, obs);
  EXPECT_FALSE(first.world_valid);
  EXPECT_EQ(TobStatusCode(first), msg::kTobNoWorldPose);
  EXPECT_NE(first.note.find("no flange pose received yet"), std::string::npos) << first.note;
  // Position only without a flange pose is also no world pose; a lost TOB stays lost.
  TobEstimate po = e;
  po.status = TobStatus::kPositionOnly;
  EXPECT_EQ(TobStatusCode(po), msg::kTobNoWorldPose);
  po.status = TobStatus::kLost;
  EXPECT_EQ(TobStatusCode(po), msg::kTobLost);
  // With the flange pose at the capture time: full, with the world pose.
  t.AddFlangePose(SecondsToNs(1.0) - 10 * kNsPerMs, MakeTranslation(0, 0, 0));
  const TobEstimate w = t.Process(SecondsToNs(1.0), obs);
  EXPECT_TRUE(w.world_valid);
  EXPECT_EQ(TobStatusCode(w), msg::kTobFull);
}

TEST(TobTrackerTest, IdentificationThroughTheChainIsCorrectOnTenThousandRandomPoses) {
  // Noisy centroids (0.02 px) of random poses (tilt <= 45 deg, any spin, 450-750 mm), blobs
  // shuffled; spins that put two sources on one scan line are counted.
  const TobTracker t = DefaultTracker();
  const auto tri = *Triangulator::Create(TriangulatorConfig{});
  std::mt19937 rng(10000);
  int wrong = 0, aligned = 0, not_full = 0;
  for (int i = 0; i < 10000; ++i) {
    const Pose X_C_G = RandomFacingPose(rng, 45.0);
    std::array<double, 3> v{};
    for (int s = 0; s < 3; ++s)
      v[static_cast<std::size_t>(s)] = tri.camera().ProjectDistorted(X_C_G * t.tob().sources_G()[static_cast<std::size_t>(s)])->right_px.y();
    if (std::abs(v[0] - v[1]) < 1.0 || std::abs(v[1] - v[2]) < 1.0 || std::abs(v[0] - v[2]) < 1.0) ++aligned;
    const auto obs = ToObservations(tri.Process(NoisyBlobs(tri, t.tob(), X_C_G, 0.02, rng)));
    const TobEstimate e = t.Process(0, obs);
    if (e.status != TobStatus::kFull) {
      ++not_full;
      continue;
    }
    // A wrong labelling turns the frame by >= 30 deg; a right one is within a degree.
    if (RotationAngleBetween(e.X_C_G.linear(), X_C_G.linear()) > DegToRad(5.0)) ++wrong;
  }
  std::printf("identification: %d wrong, %d not full, %d poses with two sources on one scan line\n", wrong,
              not_full, aligned);
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(not_full, 0);
  EXPECT_GT(aligned, 50);
}

TEST(TobTrackerTest, HiddenSourcesGiveTheFlaggedPositionOnlyOutput) {
  const TobTracker t = DefaultTracker();
  const auto tri = *Triangulator::Create(TriangulatorConfig{});
  std::mt19937 rng(4);
  const Pose X_C_G = RandomFacingPose(rng, 30.0);
  for (const std::array<bool, 3>& hidden : {std::array<bool, 3>{true, false, false}, {false, true, true}, {true, true, false}}) {
    const auto obs = ToObservations(tri.Process(NoisyBlobs(tri, t.tob(), X_C_G, 0.0, rng, hidden)));
    const TobEstimate e = t.Process(0, obs);
    const int seen = 3 - (hidden[0] + hidden[1] + hidden[2]);
    EXPECT_EQ(e.status, TobStatus::kPositionOnly);
    EXPECT_EQ(e.sources_seen, seen);
    EXPECT_EQ(e.source_mask, 0u);
    EXPECT_FALSE(e.note.empty());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int s = 0; s < 3; ++s)
      if (!hidden[static_cast<std::size_t>(s)]) mean += X_C_G * t.tob().sources_G()[static_cast<std::size_t>(s)];
    EXPECT_EIGEN_NEAR(e.X_C_G.translation(), mean / seen, 1e-8);
  }
  const TobEstimate none = t.Process(0, std::vector<PointObservation>{});
  EXPECT_EQ(none.status, TobStatus::kLost);
  EXPECT_EQ(none.sources_seen, 0);
}

TEST(TobTrackerTest, TriangleThatIsNotTheTobIsNotAFullPose) {
  const TobTracker t = DefaultTracker();
  std::vector<PointObservation> obs(3);
  obs[0].p_C_mm = {0, 0, 600};
  obs[1].p_C_mm = {60, 0, 600};
  obs[2].p_C_mm = {0, 60, 590};
  const TobEstimate e = t.Process(0, obs);
  EXPECT_EQ(e.status, TobStatus::kPositionOnly);
  EXPECT_NE(e.note.find("misses the TOB model"), std::string::npos) << e.note;
}

TEST(TobTrackerTest, PropagatedPoseUncertaintyMatchesMonteCarloScatter) {
  // Point noise from centroid noise through the triangulator's covariance, then eqs. (7)-(9).
  TriangulatorConfig tcfg;
  tcfg.centroid_sigma_px = 0.05;
  const auto tri = *Triangulator::Create(tcfg);
  TobTrackerConfig cfg;
  cfg.bias_iterations = 0;
  const TobTracker t = *TobTracker::Create(cfg);
  std::mt19937 rng(77);
  constexpr int kTrials = 3000;
  double pos_err2 = 0, pos_var = 0, ang_err2 = 0, ang_var = 0, tip_err2 = 0, tip_var = 0;
  for (int i = 0; i < kTrials; ++i) {
    const Pose X_C_G = RandomFacingPose(rng, 45.0);
    const auto obs = ToObservations(tri.Process(NoisyBlobs(tri, t.tob(), X_C_G, tcfg.centroid_sigma_px, rng)));
    const TobEstimate e = t.Process(0, obs);
    ASSERT_EQ(e.status, TobStatus::kFull);
    pos_err2 += (e.X_C_G.translation() - X_C_G.translation()).squaredNorm();
    pos_var += e.position_cov_C_mm2.trace();
    ang_err2 += RotationLog(e.X_C_G.linear() * X_C_G.linear().transpose()).squaredNorm();
    ang_var += e.angle_cov_C_rad2.trace();
    tip_err2 += (e.X_C_P.translation() - X_C_G * Eigen::Vector3d(0, 0, -120)).squaredNorm();
    tip_var += e.tip_cov_C_mm2.trace();
  }
  const double rp = std::sqrt(pos_err2 / pos_var), ra = std::sqrt(ang_err2 / ang_var), rt = std::sqrt(tip_err2 / tip_var);
  std::printf("error / propagated: position %.3f, angle %.3f, tip %.3f (RMS angle error %.4f deg)\n", rp, ra, rt,
              RadToDeg(std::sqrt(ang_err2 / kTrials)));
  for (double r : {rp, ra, rt}) {
    EXPECT_LT(r, 1.1);
    EXPECT_GT(r, 0.9);
  }
}

// The tilted-disc bias correction re-triangulates each point; its covariance then comes from the
// tracker's own centroid_sigma_px, so that with the triangulator's sigma it matches the scatter
// of the corrected poses, and with twice that sigma the propagated sigma doubles.
TEST(TobTrackerTest, BiasCorrectedPointsCarryTheCovarianceOfTheTrackersCentroidSigma) {
  TriangulatorConfig tcfg;
  tcfg.centroid_sigma_px = 0.05;
  const auto tri = *Triangulator::Create(tcfg);
  TobTrackerConfig cfg;
  cfg.bias_iterations = 2;
  cfg.centroid_sigma_px = tcfg.centroid_sigma_px;
  const TobTracker t = *TobTracker::Create(cfg);
  cfg.centroid_sigma_px = 2.0 * tcfg.centroid_sigma_px;
  const TobTracker doubled = *TobTracker::Create(cfg);
  std::mt19937 rng(78);
  constexpr int kTrials = 1000;
  double pos_err2 = 0, pos_var = 0, pos_var_doubled = 0;
  for (int i = 0; i < kTrials; ++i) {
    const Pose X_C_G = RandomFacingPose(rng, 45.0);
    const auto obs = ToObservations(tri.Process(NoisyBlobs(tri, t.tob(), X_C_G, tcfg.centroid_sigma_px, rng)));
    const TobEstimate e = t.Process(0, obs);
    const TobEstimate d = doubled.Process(0, obs);
    ASSERT_EQ(e.status, TobStatus::kFull);
    ASSERT_EQ(d.status, TobStatus::kFull);
    pos_err2 += (e.X_C_G.translation() - X_C_G.translation()).squaredNorm();
    pos_var += e.position_cov_C_mm2.trace();
    pos_var_doubled += d.position_cov_C_mm2.trace();
  }
  const double r = std::sqrt(pos_err2 / pos_var);
  std::printf("bias-corrected: error / propagated position %.3f; doubled sigma: x%.3f\n", r,
              std::sqrt(pos_var_doubled / pos_var));
  EXPECT_GT(r, 0.9);
  EXPECT_LT(r, 1.1);
  EXPECT_NEAR(std::sqrt(pos_var_doubled / pos_var), 2.0, 0.02);
}

TEST(TobTrackerConfigTest, DefaultsAreValidAndInvalidValuesAreNamed) {
  EXPECT_TRUE(TobTrackerConfig{}.Validate());
  TobTrackerConfig c;
  c.bias_iterations = -1;
  c.max_side_error_mm = 0.0;
  c.tob.disc_diameter_mm = 0.0;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  for (const char* f : {"bias_iterations: -1", "max_side_error_mm: 0", "tob.disc_diameter_mm: 0"})
    EXPECT_NE(s.error().message.find(f), std::string::npos) << f << " in " << s.error().message;
}

TEST(TobTrackerConfigTest, SaveThenLoadRoundTrips) {
  TobTrackerConfig c;
  c.flange_mode = FlangeMode::kLatest;
  c.x_f_c_mm = {1, 2, 3};
  const auto text = ConfigToString(c);
  EXPECT_NE(text.find("flange_mode: latest"), std::string::npos) << text;
  const auto back = LoadConfigFromString<TobTrackerConfig>(text);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(ConfigToString(*back), text);
}

// G's covariance in W: the camera frame's turned with the camera (X_W_F * X_F_C).
TEST(PoseCovarianceInWTest, ACovarianceInTheCameraFrameTurnsWithTheCamera) {
  TobEstimate e;
  e.position_cov_C_mm2 = Eigen::Vector3d(1e-4, 4e-4, 9e-2).asDiagonal();  // depth the worst
  e.angle_cov_C_rad2 = Eigen::Vector3d(1e-6, 2e-6, 3e-6).asDiagonal();
  const Pose X_F_C = MakePose(RotationFromEulerZYX(0.1, 0.2, -0.3), {0.0, 80.0, 120.0});
  e.X_W_F = MakePose(RotationFromEulerZYX(0.3, -0.7, 2.0), {700.0, 200.0, 600.0});
  EXPECT_TRUE(PoseCovarianceInW(e, X_F_C).isZero(0.0)) << "no world pose, no covariance in W";
  e.world_valid = true;
  const Eigen::Matrix<double, 6, 6> c = PoseCovarianceInW(e, X_F_C);
  const Eigen::Matrix3d R = (e.X_W_F * X_F_C).linear();
  EXPECT_TRUE((c.topLeftCorner<3, 3>().isApprox(R * e.position_cov_C_mm2 * R.transpose(), 1e-12)));
  EXPECT_TRUE((c.bottomRightCorner<3, 3>().isApprox(R * e.angle_cov_C_rad2 * R.transpose(), 1e-12)));
  EXPECT_TRUE((c.topRightCorner<3, 3>().isZero(0.0)));
  // The depth's variance follows C's z into W.
  const Eigen::Vector3d z_W = R.col(2);
  EXPECT_NEAR(z_W.dot(c.topLeftCorner<3, 3>() * z_W), 9e-2, 1e-12);
}

}  // namespace
}  // namespace hpt::tob_tracker
