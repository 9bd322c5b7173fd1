#include "hpt/pbvs_controller/pbvs_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hpt/core/state_vector.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/pbvs_controller/pbvs_component.h"
#include "hpt/testing/eigen.h"

namespace hpt::pbvs_controller {
namespace {

constexpr double kCycleS = 0.028;  // the ALTER cycle
constexpr TimeNs kCycleNs = 28 * kNsPerMs;

// Exact rigid motion of a constant body twist (v mm/s, w deg/s, both in F) over dt:
// X' = X * exp([w, v] dt) (the SE(3) exponential; Lynch & Park, eq. 3.88).
Pose IntegrateBodyTwist(const Pose& X, const Vector6d& screw, double dt) {
  const Eigen::Vector3d phi = screw.tail<3>() * (kPi / 180.0) * dt;
  const Eigen::Vector3d rho = screw.head<3>() * dt;
  const double th = phi.norm();
  const Eigen::Matrix3d K = Skew(phi);
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();
  if (th > 1e-12) V += (1.0 - std::cos(th)) / (th * th) * K + (th - std::sin(th)) / (th * th * th) * K * K;
  Pose step = MakePose(RotationExp(phi), V * rho);
  return X * step;
}

// A simulated cell: a still (or stepped) TOB, the camera on the flange, exact kinematics.
struct Cell {
  Pose X_F_C = MakePose(RotationFromEulerZYX(DegToRad(90.0), DegToRad(5.0), 0.0), Eigen::Vector3d(0.0, 80.0, 120.0));
  Pose X_W_G = MakePose(RotationFromEulerZYX(DegToRad(-2.6), DegToRad(-0.9), DegToRad(175.0)),
                        Eigen::Vector3d(236.1, 1248.8, 85.3));
  Pose X_W_F = Pose::Identity();
  TimeNs now_ns = 0;

  // Puts the flange where the TOB sits exactly at D: X_W_F = X_W_G * X_F_D^-1.
  void Settle(const PbvsController& c) { X_W_F = X_W_G * (X_F_C * c.DesiredInCamera()).inverse(); }

  Pose MeasuredX_C_G() const { return (X_W_F * X_F_C).inverse() * X_W_G; }

  ControllerOutput Cycle(PbvsController& c, bool seen = true, bool position_only = false) {
    ControllerInput in;
    in.now_ns = now_ns;
    in.X_W_F = X_W_F;
    in.X_F_C = X_F_C;
    if (seen) in.target = Measurement{MeasuredX_C_G(), position_only, now_ns, X_W_F};
    in.target_lost = !seen;
    const ControllerOutput out = c.Step(in);
    X_W_F = IntegrateBodyTwist(X_W_F, out.screw_f, kCycleS);
    now_ns += kCycleNs;
    return out;
  }

  // The TOB's error to D, in F: position mm and rotation angle deg.
  double PositionError(const PbvsController& c) const {
    return ((X_F_C * c.DesiredInCamera()).inverse() * X_W_F.inverse() * X_W_G).translation().norm();
  }
  double AngleError(const PbvsController& c) const {
    return RadToDeg(RotationAngleBetween((X_W_F * X_F_C * c.DesiredInCamera()).rotation(), X_W_G.rotation()));
  }
};

std::unique_ptr<PbvsController> Make(const PbvsConfig& cfg = {}) {
  auto c = PbvsController::Create(cfg);
  EXPECT_TRUE(c) << c.error().ToString();
  return std::move(c).value();
}

TEST(PbvsConfigTest, DefaultsAreValidAndMatchThePaper) {
  const PbvsConfig c;
  EXPECT_TRUE(c.Validate());
  EXPECT_EQ(c.zcamera_offset_mm, 600.0);
  EXPECT_EQ(c.linear_limit_mm_s, 100.0);
  EXPECT_EQ(c.angular_limit_deg_s, 60.0);
  EXPECT_EQ(c.rotation_error, RotationError::kSo3Log);
}

TEST(PbvsConfigTest, EachInvalidValueIsNamed) {
  PbvsConfig c;
  c.zcamera_offset_mm = -5;
  c.gain_per_s(4, 4) = 0.0;
  c.linear_limit_mm_s = 0.0;
  c.offset_deg[1] = 200.0;
  c.reacquire_cycles = 0;
  c.cycle_ms = 0;
  c.max_step_gap_cycles = 0;
  c.resume_accel_mm_s2 = -1;
  c.resume_accel_deg_s2 = 0;
  c.dither_mm = 3.0;
  c.dither_period_ms = 0.0;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  for (const char* needle :
       {"zcamera_offset_mm: -5", "gain_per_s: 0 on diagonal entry 4", "linear_limit_mm_s: 0", "offset_deg: 200",
        "reacquire_cycles: 0", "cycle_ms: 0", "max_step_gap_cycles: 0", "resume_accel_mm_s2: -1",
        "resume_accel_deg_s2: 0", "dither_mm: 3 must be in [0, 2]", "dither_period_ms: 0 must be > 0"})
    EXPECT_NE(s.error().message.find(needle), std::string::npos) << s.error().message;
  EXPECT_FALSE(PbvsController::Create(c));
}

TEST(PbvsConfigTest, SaveThenLoadRoundTrips) {
  PbvsConfig c;
  c.rotation_error = RotationError::kEulerDifference;
  c.gain_per_s(0, 1) = 0.25;
  c.offset_mm = {1.0, 2.0, 3.0};
  c.stop_on_current_location = false;
  auto back = LoadConfigFromString<PbvsConfig>(ConfigToString(c));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->rotation_error, RotationError::kEulerDifference);
  EXPECT_EQ(back->gain_per_s(0, 1), 0.25);
  EXPECT_EIGEN_NEAR(back->offset_mm, c.offset_mm, 0.0);
  EXPECT_FALSE(back->stop_on_current_location);
}

TEST(PbvsControllerTest, DesiredPointLiesOnTheCameraAxisFacingTheCamera) {
  auto c = Make();
  const Pose X_C_D = c->DesiredInCamera();
  EXPECT_EIGEN_NEAR(X_C_D.translation(), Eigen::Vector3d(0, 0, 600), 1e-12);
  EXPECT_EIGEN_NEAR(X_C_D.rotation(), Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-12);
  PbvsConfig parallel;
  parallel.desired_faces_camera = false;
  EXPECT_EIGEN_NEAR(Make(parallel)->DesiredInCamera().rotation(), Eigen::Matrix3d::Identity(), 1e-12);
}

TEST(PbvsControllerTest, PositionStepOfTheTobDecaysGeometricallyAtTheDesignedRate) {
  // A 30 mm step (60 mm/s at K = 2/s: no saturation). With w = 0 the error obeys
  // e[n+1] = (1 - k dt) e[n] exactly, the discrete form of exp(-k t).
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(18.0, -24.0, 0.0);
  const double k = c->config().gain_per_s(0, 0);
  const double e0 = cell.PositionError(*c);
  ASSERT_NEAR(e0, 30.0, 1e-9);
  for (int n = 1; n <= 100; ++n) {
    const ControllerOutput out = cell.Cycle(*c);
    EXPECT_EQ(out.mode, Mode::kTracking);
    EXPECT_FALSE(out.saturated);
    const double expected = e0 * std::pow(1.0 - k * kCycleS, n);
    ASSERT_NEAR(cell.PositionError(*c), expected, 1e-6 * e0) << "cycle " << n;
  }
}

TEST(PbvsControllerTest, RotationStepDecaysWhileTheTobStaysOnTheAxis) {
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakePose(RotationExp(Eigen::Vector3d(1.0, -2.0, 0.5).normalized() * DegToRad(3.0)),
                                     Eigen::Vector3d::Zero());
  const double k = c->config().gain_per_s(3, 3);
  const double a0 = cell.AngleError(*c);
  ASSERT_NEAR(a0, 3.0, 1e-9);
  double worst_position_mm = 0.0;
  for (int n = 1; n <= 150; ++n) {
    const ControllerOutput out = cell.Cycle(*c);
    EXPECT_FALSE(out.saturated) << "cycle " << n;
    // Exact: R_e[n+1] = Exp((1 - k dt) theta_u[n]).
    ASSERT_NEAR(cell.AngleError(*c), a0 * std::pow(1.0 - k * kCycleS, n), 1e-6 * a0) << "cycle " << n;
    worst_position_mm = std::max(worst_position_mm, cell.PositionError(*c));
  }
  // The rotation compensation keeps G on D while the camera turns (the residual is the
  // cycle's discretisation, O(dt^2)).
  EXPECT_LT(worst_position_mm, 0.5);
  EXPECT_LT(cell.PositionError(*c), 0.01);
}

TEST(PbvsControllerTest, LargeStepRespectsTheLimitsAndConverges) {
  constexpr double kTolMm = 0.01, kTolDeg = 0.005;
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakePose(RotationFromEulerZYX(DegToRad(20.0), DegToRad(-10.0), DegToRad(8.0)),
                                     Eigen::Vector3d(60.0, -40.0, 80.0));
  bool saw_saturation = false;
  for (int n = 0; n < 500; ++n) {
    const ControllerOutput out = cell.Cycle(*c);
    EXPECT_LE(out.screw_f.head<3>().norm(), 100.0 + 1e-9) << "cycle " << n;
    EXPECT_LE(out.screw_f.tail<3>().norm(), 60.0 + 1e-9) << "cycle " << n;
    if (out.saturated) {
      saw_saturation = true;
      // Scaling keeps the direction: the unscaled screw is the output over the scale.
      EXPECT_LT(out.scale, 1.0);
    }
  }
  EXPECT_TRUE(saw_saturation);
  EXPECT_LT(cell.PositionError(*c), kTolMm);
  EXPECT_LT(cell.AngleError(*c), kTolDeg);
}

// Both rotation error forms, with and without the rotation compensation, converge from a
// moderate step (the camera mounted turned by 90 deg of yaw on the flange).
struct FormCase {
  RotationError form;
  bool compensate;
};
void PrintTo(const FormCase& c, std::ostream* os) {
  *os << (c.form == RotationError::kSo3Log ? "so3_log" : "euler_difference") << (c.compensate ? ", compensated" : "");
}
class PbvsFormTest : public ::testing::TestWithParam<FormCase> {};

TEST_P(PbvsFormTest, BothRotationErrorFormsConverge) {
  PbvsConfig cfg;
  cfg.rotation_error = GetParam().form;
  cfg.compensate_rotation = GetParam().compensate;
  auto c = Make(cfg);
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakePose(RotationFromEulerZYX(DegToRad(8.0), DegToRad(5.0), DegToRad(-6.0)),
                                     Eigen::Vector3d(15.0, 10.0, -20.0));
  double prev_angle = cell.AngleError(*c);
  for (int n = 0; n < 600; ++n) {
    const ControllerOutput out = cell.Cycle(*c);
    EXPECT_LE(out.screw_f.head<3>().norm(), 100.0 + 1e-9);
    EXPECT_LE(out.screw_f.tail<3>().norm(), 60.0 + 1e-9);
    if (n < 100) {
      EXPECT_LE(cell.AngleError(*c), prev_angle + 1e-9) << "the angle error grew at cycle " << n;
      prev_angle = cell.AngleError(*c);
    }
  }
  EXPECT_LT(cell.PositionError(*c), 0.01);
  EXPECT_LT(cell.AngleError(*c), 0.005);
}

INSTANTIATE_TEST_SUITE_P(Forms, PbvsFormTest,
                         ::testing::Values(FormCase{RotationError::kSo3Log, true},
                                           FormCase{RotationError::kEulerDifference, true},
                                           FormCase{RotationError::kSo3Log, false},
                                           FormCase{RotationError::kEulerDifference, false}),
                         [](const ::testing::TestParamInfo<FormCase>& param_info) {
                           return std::string(param_info.param.form == RotationError::kSo3Log ? "So3Log" : "EulerDifference") +
                                  (param_info.param.compensate ? "Compensated" : "Plain");
                         });

TEST(PbvsControllerTest, ErrorSignMovesTheFlangeTowardTheTob) {
  // TOB 10 mm further along the camera axis than D: the flange must move along +z of C.
  auto c = Make();
  Cell cell;
  cell.X_F_C = Pose::Identity();
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(0.0, 0.0, -10.0);  // G's z faces the camera: -z_G is +z_C
  const ControllerOutput out = cell.Cycle(*c);
  EXPECT_NEAR(out.error_f[2], 10.0, 1e-9);
  EXPECT_GT(out.screw_f[2], 0.0);
}

TEST(PbvsControllerTest, LostTargetStopsWithinOneCycle) {
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(40.0, 0.0, 0.0);
  for (int n = 0; n < 5; ++n) EXPECT_GT(cell.Cycle(*c).screw_f.norm(), 1.0);
  const ControllerOutput lost = cell.Cycle(*c, /*seen=*/false);
  EXPECT_EQ(lost.mode, Mode::kLostHold);
  EXPECT_EIGEN_NEAR(lost.screw_f, Vector6d::Zero(), 0.0);
  // A measurement that stops arriving is lost once older than max_measurement_age_ms (100 ms):
  // reused for 3 cycles (84 ms), zero at the 4th.
  auto c2 = Make();
  Cell cell2;
  cell2.Settle(*c2);
  cell2.X_W_G = cell2.X_W_G * MakeTranslation(40.0, 0.0, 0.0);
  cell2.Cycle(*c2);
  ControllerInput in;
  in.X_F_C = cell2.X_F_C;
  for (int n = 1; n <= 4; ++n) {
    in.now_ns = n * kCycleNs;
    in.X_W_F = cell2.X_W_F;
    const ControllerOutput out = c2->Step(in);
    if (n <= 3) {
      EXPECT_EQ(out.mode, Mode::kTracking) << n;
    } else {
      EXPECT_EQ(out.mode, Mode::kLostHold);
      EXPECT_EIGEN_NEAR(out.screw_f, Vector6d::Zero(), 0.0);
    }
  }
}

// The largest change of the linear (mm/s) and angular (deg/s) screw between consecutive outputs.
struct ScrewSteps {
  double lin = 0, ang = 0, v_max = 0, w_max = 0;
  void Add(const Vector6d& prev, const Vector6d& now) {
    lin = std::max(lin, (now - prev).head<3>().norm());
    ang = std::max(ang, (now - prev).tail<3>().norm());
    v_max = std::max(v_max, now.head<3>().norm());
    w_max = std::max(w_max, now.tail<3>().norm());
  }
};

TEST(PbvsControllerTest, NoScrewWhileTheLinkIsLostAndARampedScrewAfter) {
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  for (int n = 0; n < 10; ++n) EXPECT_EQ(cell.Cycle(*c).mode, Mode::kTracking);
  // The link is lost: a zero screw at once and for every step until it is restored.
  const ControllerOutput at_loss = c->LinkLost();
  EXPECT_EQ(at_loss.mode, Mode::kLinkLost);
  EXPECT_EIGEN_NEAR(at_loss.screw_f, Vector6d::Zero(), 0.0);
  EXPECT_TRUE(c->link_lost());
  // Meanwhile the operator carried the TOB 72 mm away (2 s at 36 mm/s), as in the trial.
  cell.X_W_G = cell.X_W_G * MakeTranslation(60.0, 40.0, 0.0);
  for (int n = 0; n < 5; ++n) {
    const ControllerOutput held = cell.Cycle(*c);  // a stray state still steps: it holds
    EXPECT_EQ(held.mode, Mode::kLinkLost);
    EXPECT_EIGEN_NEAR(held.screw_f, Vector6d::Zero(), 0.0);
  }
  c->LinkRestored();
  cell.now_ns += 2 * kNsPerSecond;  // the outage's time passes: the next step comes after a gap
  const PbvsConfig& k = c->config();
  const double dv = k.resume_accel_mm_s2 * kCycleS, dw = k.resume_accel_deg_s2 * kCycleS;
  Vector6d prev = Vector6d::Zero();
  ScrewSteps steps;
  int ramped = 0;
  for (int n = 0; n < 200; ++n) {
    const ControllerOutput out = cell.Cycle(*c);
    EXPECT_EQ(out.mode, Mode::kTracking) << n;
    steps.Add(prev, out.screw_f);
    if (out.ramped) ++ramped;
    prev = out.screw_f;
  }
  // From zero, at most resume_accel * cycle per step, never beyond the speed limits, ...
  EXPECT_LE(steps.lin, dv + 1e-9);
  EXPECT_LE(steps.ang, dw + 1e-9);
  EXPECT_LE(steps.v_max, k.linear_limit_mm_s + 1e-9);
  EXPECT_LE(steps.w_max, k.angular_limit_deg_s + 1e-9);
  // ... the ramp ran for the 0 -> 100 mm/s climb at least, and the loop still converges.
  EXPECT_GE(ramped, static_cast<int>(k.linear_limit_mm_s / dv) - 1);
  for (int n = 0; n < 300; ++n) cell.Cycle(*c);
  EXPECT_LT(cell.PositionError(*c), 0.01);
}

TEST(PbvsControllerTest, WithoutTheRampTheScrewWouldJumpToTheLimit) {
  // What the ramp prevents: the plain law's first screw after the TOB ran 72 mm away is the full
  // 100 mm/s (the trial's catch-up).
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(60.0, 40.0, 0.0);
  EXPECT_NEAR(cell.Cycle(*c).screw_f.head<3>().norm(), c->config().linear_limit_mm_s, 1e-6);  // from idle: no ramp
}

TEST(PbvsControllerTest, AGapBetweenStepsIsAHoldAndResumesOnTheRamp) {
  // Nobody called LinkLost(): the steps themselves are 2 s apart (no robot state, no image).
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  for (int n = 0; n < 5; ++n) cell.Cycle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(70.0, 0.0, 0.0);
  cell.now_ns += 2 * kNsPerSecond;
  const ControllerOutput first = cell.Cycle(*c);
  EXPECT_EQ(first.mode, Mode::kTracking);
  EXPECT_TRUE(first.ramped);
  EXPECT_LE(first.screw_f.head<3>().norm(), c->config().resume_accel_mm_s2 * kCycleS + 1e-9);
  const ControllerOutput second = cell.Cycle(*c);
  EXPECT_LE((second.screw_f - first.screw_f).head<3>().norm(), c->config().resume_accel_mm_s2 * kCycleS + 1e-9);
  EXPECT_GT(second.screw_f.head<3>().norm(), first.screw_f.head<3>().norm());
}

TEST(PbvsControllerTest, ALostTobResumesOnTheRampToo) {
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.Cycle(*c);
  EXPECT_EQ(cell.Cycle(*c, false).mode, Mode::kLostHold);
  cell.X_W_G = cell.X_W_G * MakeTranslation(0.0, 80.0, 0.0);
  const ControllerOutput back = cell.Cycle(*c);
  EXPECT_EQ(back.mode, Mode::kTracking);
  EXPECT_TRUE(back.ramped);
  EXPECT_LE(back.screw_f.head<3>().norm(), c->config().resume_accel_mm_s2 * kCycleS + 1e-9);
}

TEST(PbvsControllerTest, ReusedMeasurementIsCarriedToTheCurrentFlangePose) {
  // Between images the controller keeps using the last one, composed with the flange motion
  // since its capture: the error then keeps decaying as if measured every cycle.
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(20.0, 0.0, 0.0);
  const Measurement m{cell.MeasuredX_C_G(), false, 0, cell.X_W_F};
  ControllerInput in;
  in.X_F_C = cell.X_F_C;
  in.X_W_F = cell.X_W_F;
  in.target = m;
  ControllerOutput out = c->Step(in);
  cell.X_W_F = IntegrateBodyTwist(cell.X_W_F, out.screw_f, kCycleS);
  in.target.reset();
  in.now_ns = kCycleNs;
  in.X_W_F = cell.X_W_F;
  out = c->Step(in);
  EXPECT_NEAR(out.error_f.head<3>().norm(), cell.PositionError(*c), 1e-9);
}

TEST(PbvsControllerTest, LostTargetReturnsToTheInitialLocation) {
  PbvsConfig cfg;
  cfg.stop_on_current_location = false;
  auto c = Make(cfg);
  Cell cell;
  cell.Settle(*c);
  const Pose X_W_F0 = cell.X_W_F;
  cell.X_W_G = cell.X_W_G * MakePose(RotationFromEulerZYX(DegToRad(15.0), 0.0, DegToRad(5.0)),
                                     Eigen::Vector3d(80.0, 50.0, -30.0));
  for (int n = 0; n < 200; ++n) cell.Cycle(*c);
  ASSERT_GT((cell.X_W_F.translation() - X_W_F0.translation()).norm(), 50.0);
  ControllerOutput out;
  for (int n = 0; n < 600; ++n) {
    out = cell.Cycle(*c, /*seen=*/false);
    EXPECT_EQ(out.mode, Mode::kLostReturn);
    EXPECT_LE(out.screw_f.head<3>().norm(), 100.0 + 1e-9);
    EXPECT_LE(out.screw_f.tail<3>().norm(), 60.0 + 1e-9);
  }
  EXPECT_LT((cell.X_W_F.translation() - X_W_F0.translation()).norm(), 0.06);
  EXPECT_LT(RadToDeg(RotationAngleBetween(cell.X_W_F.rotation(), X_W_F0.rotation())), 0.03);
  EXPECT_EIGEN_NEAR(out.screw_f, Vector6d::Zero(), 0.0);  // arrived: resting
}

TEST(PbvsControllerTest, TargetIsReacquiredWhenItReturns) {
  PbvsConfig cfg;
  cfg.reacquire_cycles = 3;
  auto c = Make(cfg);
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakeTranslation(30.0, 0.0, 0.0);
  EXPECT_EQ(cell.Cycle(*c).mode, Mode::kTracking);
  EXPECT_EQ(cell.Cycle(*c, false).mode, Mode::kLostHold);
  EXPECT_EQ(cell.Cycle(*c).mode, Mode::kLostHold);  // 1 good
  EXPECT_EQ(cell.Cycle(*c).mode, Mode::kLostHold);  // 2 good
  const ControllerOutput back = cell.Cycle(*c);      // 3 good
  EXPECT_EQ(back.mode, Mode::kTracking);
  EXPECT_GT(back.screw_f.norm(), 1.0);
  for (int n = 0; n < 300; ++n) cell.Cycle(*c);
  EXPECT_LT(cell.PositionError(*c), 0.01);
}

TEST(PbvsControllerTest, PositionOnlyModeControlsPositionAndNotRotation) {
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  cell.X_W_G = cell.X_W_G * MakePose(RotationFromEulerZYX(DegToRad(10.0), 0.0, 0.0), Eigen::Vector3d(25.0, -15.0, 30.0));
  const double angle0 = cell.AngleError(*c);
  for (int n = 0; n < 300; ++n) {
    const ControllerOutput out = cell.Cycle(*c, true, /*position_only=*/true);
    EXPECT_EQ(out.mode, Mode::kPositionOnly);
    EXPECT_EIGEN_NEAR(out.screw_f.tail<3>(), Eigen::Vector3d::Zero(), 0.0);
  }
  EXPECT_LT(cell.PositionError(*c), 0.01);
  EXPECT_NEAR(cell.AngleError(*c), angle0, 1e-9);
  // Position-only measurements refused by config: lost.
  PbvsConfig strict;
  strict.position_only_allowed = false;
  auto c2 = Make(strict);
  Cell cell2;
  cell2.Settle(*c2);
  EXPECT_EQ(cell2.Cycle(*c2).mode, Mode::kTracking);
  const ControllerOutput out = cell2.Cycle(*c2, true, true);
  EXPECT_EQ(out.mode, Mode::kLostHold);
  EXPECT_EIGEN_NEAR(out.screw_f, Vector6d::Zero(), 0.0);
}

TEST(PbvsControllerTest, OffsetsOfTheDesiredPointAreHonoured) {
  PbvsConfig cfg;
  cfg.zcamera_offset_mm = 550.0;
  cfg.offset_mm = {10.0, -5.0, 20.0};
  cfg.offset_deg = {5.0, -3.0, 8.0};
  auto c = Make(cfg);
  Cell cell;
  // Start at the default D (600 mm, no offsets), off the offset D.
  cell.X_W_F = cell.X_W_G * (cell.X_F_C * Make()->DesiredInCamera()).inverse();
  for (int n = 0; n < 600; ++n) cell.Cycle(*c);
  const Pose X_C_G = cell.MeasuredX_C_G();
  EXPECT_EIGEN_NEAR(X_C_G.translation(), Eigen::Vector3d(10.0, -5.0, 570.0), 0.01);
  const Eigen::Matrix3d R_expected = Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix() *
                                     RotationFromEulerZYX(DegToRad(5.0), DegToRad(-3.0), DegToRad(8.0));
  EXPECT_LT(RadToDeg(RotationAngleBetween(X_C_G.rotation(), R_expected)), 0.005);
  // Live settings: a new zcamera offset moves the equilibrium.
  cfg.zcamera_offset_mm = 650.0;
  ASSERT_TRUE(c->Reconfigure(cfg));
  for (int n = 0; n < 600; ++n) cell.Cycle(*c);
  EXPECT_NEAR(cell.MeasuredX_C_G().translation().z(), 670.0, 0.01);
  cfg.zcamera_offset_mm = 0.0;
  EXPECT_FALSE(c->Reconfigure(cfg));
  EXPECT_EQ(c->config().zcamera_offset_mm, 650.0);
}

TEST(PbvsControllerTest, ADitheredDesiredPointMovesTheTobOnItsCircleInTheImage) {
  // D circles 0.3 mm in C once every 10 cycles; the velocity fed forward moves the flange so
  // that the still TOB traces the circle as seen from the camera.
  PbvsConfig cfg;
  cfg.dither_mm = 0.3;
  cfg.dither_period_ms = 10 * kCycleS * 1e3;
  auto c = Make(cfg);
  Cell cell;
  cell.Settle(*c);
  const Eigen::Vector3d centre = c->DesiredInCamera().translation();
  for (int n = 0; n < 40; ++n) cell.Cycle(*c);  // past the first cycle's jump onto the circle
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  double radius_min = 1e9, radius_max = 0.0;
  for (int n = 0; n < 20; ++n) {
    const ControllerOutput out = cell.Cycle(*c);
    ASSERT_EQ(out.mode, Mode::kTracking);
    const Eigen::Vector3d d = cell.MeasuredX_C_G().translation() - centre;
    lo = lo.cwiseMin(d);
    hi = hi.cwiseMax(d);
    radius_min = std::min(radius_min, d.head<2>().norm());
    radius_max = std::max(radius_max, d.head<2>().norm());
  }
  EXPECT_GT(hi.x() - lo.x(), 0.5);
  EXPECT_GT(hi.y() - lo.y(), 0.5);
  EXPECT_LT(hi.z() - lo.z(), 0.01);  // on C's x-y plane
  EXPECT_GT(radius_min, 0.2);
  EXPECT_LT(radius_max, 0.4);
  // Without the dither the settled TOB stays where it is.
  auto still = Make();
  Cell rest;
  rest.Settle(*still);
  for (int n = 0; n < 20; ++n) rest.Cycle(*still);
  EXPECT_LT((rest.MeasuredX_C_G().translation() - centre).norm(), 1e-9);
}

TEST(PbvsControllerTest, IdleBeforeTheFirstMeasurement) {
  auto c = Make();
  Cell cell;
  cell.Settle(*c);
  const ControllerOutput out = cell.Cycle(*c, false);
  EXPECT_EQ(out.mode, Mode::kIdle);
  EXPECT_EIGEN_NEAR(out.screw_f, Vector6d::Zero(), 0.0);
}

// A cycle stepped by an image without a flange pose at its capture time (a TobState of status
// kTobNoWorldPose in the step-on-image loop): X_W_F is unknown and left at the identity.
ControllerOutput CycleWithoutFlangePose(PbvsController& c, Cell& cell, bool with_target) {
  ControllerInput in;
  in.now_ns = cell.now_ns;
  in.flange_pose_known = false;  // X_W_F stays the identity: meaningless
  in.X_F_C = cell.X_F_C;
  if (with_target) in.target = Measurement{cell.MeasuredX_C_G(), false, cell.now_ns, Pose::Identity()};
  const ControllerOutput out = c.Step(in);
  cell.X_W_F = IntegrateBodyTwist(cell.X_W_F, out.screw_f, kCycleS);
  cell.now_ns += kCycleNs;
  return out;
}

TEST(PbvsControllerTest, UnknownFlangePoseIsNeverLatchedAsTheInitialPose) {
  PbvsConfig cfg;
  cfg.stop_on_current_location = false;  // return to the initial pose when lost
  auto c = Make(cfg);
  Cell cell;
  cell.Settle(*c);
  // The first images carry no flange pose: idle, zero screw, nothing latched.
  for (int n = 0; n < 3; ++n) {
    const ControllerOutput out = CycleWithoutFlangePose(*c, cell, /*with_target=*/true);
    EXPECT_EQ(out.mode, Mode::kIdle);
    EXPECT_EIGEN_NEAR(out.screw_f, Vector6d::Zero(), 0.0);
  }
  EXPECT_FALSE(c->initial_flange_pose().has_value());
  // The first known flange pose is the initial one.
  const Pose X_W_F0 = cell.X_W_F;
  cell.X_W_G = cell.X_W_G * MakeTranslation(40.0, -20.0, 10.0);
  for (int n = 0; n < 100; ++n) cell.Cycle(*c);
  ASSERT_TRUE(c->initial_flange_pose().has_value());
  EXPECT_LT((c->initial_flange_pose()->translation() - X_W_F0.translation()).norm(), 1e-12);
  ASSERT_GT((cell.X_W_F.translation() - X_W_F0.translation()).norm(), 30.0);
  // Lost: the return goes back to that pose, not to the world origin.
  for (int n = 0; n < 600; ++n) EXPECT_EQ(cell.Cycle(*c, /*seen=*/false).mode, Mode::kLostReturn);
  EXPECT_LT((cell.X_W_F.translation() - X_W_F0.translation()).norm(), 0.06);
}

TEST(PbvsControllerTest, UnknownFlangePoseHoldsWhateverTheTargetAndPolicy) {
  for (const bool stop : {true, false}) {
    PbvsConfig cfg;
    cfg.stop_on_current_location = stop;
    auto c = Make(cfg);
    Cell cell;
    cell.Settle(*c);
    cell.X_W_G = cell.X_W_G * MakeTranslation(60.0, 0.0, 0.0);
    ASSERT_EQ(cell.Cycle(*c).mode, Mode::kTracking);
    // A measurement arrives but the flange pose is unknown: no screw in a meaningless direction.
    const ControllerOutput out = CycleWithoutFlangePose(*c, cell, /*with_target=*/true);
    EXPECT_EQ(out.mode, Mode::kLostHold) << "stop " << stop;
    EXPECT_EIGEN_NEAR(out.screw_f, Vector6d::Zero(), 0.0);
    EXPECT_EIGEN_NEAR(out.error_f, Vector6d::Zero(), 0.0);
    // The stale measurement is forgotten: the next known-pose cycle without a target is lost too.
    EXPECT_NE(cell.Cycle(*c, /*seen=*/false).mode, Mode::kTracking);
  }
}

TEST(MeasurementFromTobTest, OnlyStatesWithAWorldPoseAreMeasurements) {
  msg::TobState s;
  s.header().stamp_ns(5 * kNsPerMs);
  s.sources_seen(3);
  s.c_g(framework::PoseToMsg(MakeTranslation(10.0, 0.0, 600.0)));
  const Pose X_W_F = MakeTranslation(500.0, 100.0, 300.0);
  s.w_f(framework::PoseToMsg(X_W_F));
  s.status(msg::kTobFull);
  const auto full = MeasurementFromTob(s);
  ASSERT_TRUE(full.has_value());
  EXPECT_FALSE(full->position_only);
  EXPECT_LT((full->X_W_F_at_capture->translation() - X_W_F.translation()).norm(), 1e-9);
  s.status(msg::kTobPositionOnly);
  ASSERT_TRUE(MeasurementFromTob(s).has_value());
  EXPECT_TRUE(MeasurementFromTob(s)->position_only);
  // Seen, but no flange pose at the capture time: w_f is zero and must not become X_W_F.
  s.status(msg::kTobNoWorldPose);
  s.w_f(msg::StateVector{});
  EXPECT_FALSE(TobHasWorldPose(s));
  EXPECT_FALSE(MeasurementFromTob(s).has_value());
  s.status(msg::kTobLost);
  EXPECT_FALSE(MeasurementFromTob(s).has_value());
  s.status(99);  // an unknown status is no measurement either
  EXPECT_FALSE(MeasurementFromTob(s).has_value());
  s.status(msg::kTobFull);
  s.sources_seen(0);
  EXPECT_FALSE(MeasurementFromTob(s).has_value());
}

}  // namespace
}  // namespace hpt::pbvs_controller
