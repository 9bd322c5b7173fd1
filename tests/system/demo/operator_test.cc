// The virtual operator of the simulated world (apps/world/operator.h): the trapezium of section 6,
// the speed profile and the cut, against hand-computed geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "operator.h"

namespace hpt::world {
namespace {

VirtualOperator Make(OperatorConfig c) {
  auto op = VirtualOperator::Create(c);
  EXPECT_TRUE(op) << op.error().ToString();
  op->Anchor(Pose::Identity(), Eigen::Matrix3d::Identity(), MakeTranslation(0, 0, -120));
  return *op;
}

TEST(VirtualOperatorTest, TheTrapeziumHasThePapersSidesAndPerimeter) {
  OperatorConfig c;
  c.jitter_mm = 0;
  c.jitter_deg = 0;
  const VirtualOperator op = Make(c);
  // 451 + 361 + two legs of sqrt(45^2 + 45^2) (the legs run in by (451 - 361) / 2 = 45 mm).
  EXPECT_NEAR(op.length_mm(), 451.0 + 361.0 + 2.0 * std::hypot(45.0, 45.0), 1e-9);
  ASSERT_EQ(op.vertices().size(), 6u);
  EXPECT_NEAR(op.vertices()[2].x(), 180.5, 1e-12);
  EXPECT_NEAR(op.vertices()[2].y(), 45.0, 1e-12);
  // It ends where it started, and says so after the final hold.
  const auto end = op.At(op.duration_s() + 0.1);
  EXPECT_TRUE(end.done);
  EXPECT_LT((end.X_W_P.translation() - op.At(0).X_W_P.translation()).norm(), 1e-9);
}

TEST(VirtualOperatorTest, TheTipNeverExceedsTheCruiseSpeedAndStopsAtEveryVertex) {
  OperatorConfig c;
  c.jitter_mm = 0;
  c.jitter_deg = 0;
  c.speed_mm_s = 25;
  const VirtualOperator op = Make(c);
  const double dt = 0.002;
  double max_v = 0;
  for (double t = 0; t < op.duration_s(); t += dt) {
    const double v = (op.At(t + dt).X_W_P.translation() - op.At(t).X_W_P.translation()).norm() / dt;
    max_v = std::max(max_v, v);
  }
  EXPECT_LE(max_v, 25.0 + 1e-6);
  EXPECT_GT(max_v, 24.9);
  // At the first vertex (451/2, 0) the tip comes to rest (within a 2 ms sample: a * dt = 0.12 mm/s).
  double t_vertex = -1;
  for (double t = 0; t < op.duration_s(); t += dt) {
    if ((op.At(t).X_W_P.translation() - Eigen::Vector3d(225.5, 0, -120)).norm() < 1e-3) {
      t_vertex = t;
      break;
    }
  }
  ASSERT_GT(t_vertex, 0);
  EXPECT_LT((op.At(t_vertex + dt).X_W_P.translation() - op.At(t_vertex).X_W_P.translation()).norm() / dt, 1.0);
}

TEST(VirtualOperatorTest, ACutPathStopsAfterItsLengthAndTheTobKeepsItsOrientation) {
  OperatorConfig c;
  c.length_mm = 60;
  c.jitter_mm = 0;
  c.jitter_deg = 0;
  const VirtualOperator op = Make(c);
  EXPECT_NEAR(op.length_mm(), 60.0, 1e-9);
  const auto s = op.At(op.duration_s());
  EXPECT_NEAR(s.X_W_P.translation().x(), 60.0, 1e-9);
  EXPECT_NEAR(s.X_W_P.translation().z(), -120.0, 1e-9);
  EXPECT_TRUE(s.X_W_G.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  // G sits 120 mm from the tip along G's w (X_G_P = (0, 0, -120)).
  EXPECT_NEAR(s.X_W_G.translation().z(), 0.0, 1e-9);
}

TEST(VirtualOperatorTest, HandJitterHasTheConfiguredRms) {
  OperatorConfig c;
  c.path = OperatorPathKind::kStationary;
  c.hold_start_s = 60;
  c.jitter_mm = 0.1;
  c.jitter_deg = 0;
  const VirtualOperator op = Make(c);
  double sum2 = 0;
  int n = 0;
  for (double t = 0; t < 60; t += 0.01, ++n) sum2 += std::pow(op.At(t).X_W_P.translation().x(), 2);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.1, 0.01);
}

TEST(VirtualOperatorTest, AnInvalidScriptIsRefusedNamingTheField) {
  OperatorConfig c;
  c.speed_mm_s = -1;
  auto op = VirtualOperator::Create(c);
  ASSERT_FALSE(op);
  EXPECT_NE(op.error().message.find("speed_mm_s"), std::string::npos);
}

}  // namespace
}  // namespace hpt::world
