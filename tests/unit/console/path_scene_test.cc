// hpt_console's taught-path scene (bridge.h TaughtPathScene): a line strip per segment, the
// 2-sigma ellipsoid of each vector's position rebuilt exactly from its pose and size, none for an
// unknown covariance, and each break labelled with its reason where the path resumes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>

#include "hpt/console/bridge.h"
#include "hpt/core/pose.h"

namespace hpt::console {
namespace {

using nlohmann::json;

msg::PathPoint Point(std::uint32_t index, std::uint32_t segment, const Eigen::Vector3d& at_mm,
                     const Eigen::Matrix3d& position_cov_mm2) {
  msg::PathPoint p;
  p.index(index);
  p.segment(segment);
  p.header().stamp_ns(1'000'000'000 + 100'000'000 * static_cast<std::int64_t>(index));
  p.w().x_mm(at_mm.x());
  p.w().y_mm(at_mm.y());
  p.w().z_mm(at_mm.z());
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      // The rotation block is set too, so that the ellipsoid is seen to take the position's alone.
      p.cov_w()[static_cast<std::size_t>(6 * i + j)] =
          i < 3 && j < 3 ? position_cov_mm2(i, j) : (i == j ? 1e-4 : 0.0);
    }
  }
  return p;
}

msg::PathBreak Break(std::uint32_t number, std::uint32_t before_index, std::uint32_t reason, bool open) {
  msg::PathBreak b;
  b.number(number);
  b.before_index(before_index);
  b.reason(reason);
  b.open(open);
  return b;
}

// The covariance an ellipsoid primitive stands for: R diag((size / 4)^2) R^T, mm^2.
Eigen::Matrix3d CovarianceOf(const json& sphere) {
  const json& q = sphere["pose"]["orientation"];
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(q["w"].get<double>(), q["x"].get<double>(), q["y"].get<double>(), q["z"].get<double>())
          .toRotationMatrix();
  const Eigen::Vector3d sigma_mm(sphere["size"]["x"].get<double>() * 250.0, sphere["size"]["y"].get<double>() * 250.0,
                                 sphere["size"]["z"].get<double>() * 250.0);
  return R * sigma_mm.cwiseAbs2().asDiagonal() * R.transpose();
}

TEST(TaughtPathSceneTest, EachSegmentIsOneLineStripInMetres) {
  std::map<std::uint32_t, msg::PathPoint> path;
  const Eigen::Matrix3d cov = Eigen::Vector3d(1e-4, 2e-4, 3e-4).asDiagonal();
  for (std::uint32_t i = 0; i < 5; ++i) path[i] = Point(i, i < 3 ? 0 : 1, {500.0 + 10.0 * i, -20.0, 300.0}, cov);
  const json scene = TaughtPathScene(path, {});
  const json& e = scene["entities"][0];
  EXPECT_EQ(e["frame_id"], "W");
  ASSERT_EQ(e["lines"].size(), 2u);
  EXPECT_EQ(e["lines"][0]["points"].size(), 3u);
  EXPECT_EQ(e["lines"][1]["points"].size(), 2u);
  EXPECT_DOUBLE_EQ(e["lines"][1]["points"][0]["x"].get<double>(), 0.530);
  EXPECT_DOUBLE_EQ(e["lines"][1]["points"][0]["z"].get<double>(), 0.300);
  EXPECT_EQ(e["metadata"][0]["value"], "[0,0,0,1,1]");
  EXPECT_EQ(e["timestamp"]["sec"], 1);
  EXPECT_EQ(e["timestamp"]["nsec"], 400'000'000);
  EXPECT_EQ(e["spheres"].size(), 5u);
}

TEST(TaughtPathSceneTest, TheEllipsoidIsTwoSigmaAlongThePrincipalAxes) {
  // sigma 0.02, 0.01, 0.005 mm along three turned axes.
  const Eigen::Matrix3d Q = RotationExp({0.4, -0.7, 1.1});
  const Eigen::Matrix3d cov = Q * Eigen::Vector3d(4e-4, 1e-4, 0.25e-4).asDiagonal() * Q.transpose();
  std::map<std::uint32_t, msg::PathPoint> path{{0, Point(0, 0, {600.0, 10.0, 250.0}, cov)}};
  const json sphere = TaughtPathScene(path, {})["entities"][0]["spheres"][0];
  EXPECT_DOUBLE_EQ(sphere["pose"]["position"]["x"].get<double>(), 0.600);
  EXPECT_TRUE(CovarianceOf(sphere).isApprox(cov, 1e-9)) << CovarianceOf(sphere) << "\nagainst\n" << cov;
  // The diameters, ascending: 4 sigma = 0.02, 0.04, 0.08 mm.
  EXPECT_NEAR(sphere["size"]["x"].get<double>(), 0.02e-3, 1e-12);
  EXPECT_NEAR(sphere["size"]["y"].get<double>(), 0.04e-3, 1e-12);
  EXPECT_NEAR(sphere["size"]["z"].get<double>(), 0.08e-3, 1e-12);
}

TEST(TaughtPathSceneTest, AnUnknownOrInvalidCovarianceGivesAnEmptyEllipsoid) {
  Eigen::Matrix3d negative = Eigen::Matrix3d::Identity();
  negative(2, 2) = -1.0;
  std::map<std::uint32_t, msg::PathPoint> path{{0, Point(0, 0, {1, 2, 3}, Eigen::Matrix3d::Zero())},
                                               {1, Point(1, 0, {2, 2, 3}, negative)}};
  const json spheres = TaughtPathScene(path, {})["entities"][0]["spheres"];
  ASSERT_EQ(spheres.size(), 2u);
  for (const json& s : spheres) {
    EXPECT_EQ(s["size"]["x"].get<double>() + s["size"]["y"].get<double>() + s["size"]["z"].get<double>(), 0.0) << s;
  }
}

TEST(TaughtPathSceneTest, EachBreakIsLabelledWithItsReasonWhereThePathResumes) {
  std::map<std::uint32_t, msg::PathPoint> path;
  for (std::uint32_t i = 0; i < 6; ++i) {
    path[i] = Point(i, i < 2 ? 0 : (i < 4 ? 1 : 2), {10.0 * i, 0.0, 0.0}, Eigen::Matrix3d::Zero());
  }
  const std::map<std::uint32_t, msg::PathBreak> breaks{{0, Break(0, 2, msg::kBreakOperatorStop, false)},
                                                       {1, Break(1, 4, msg::kBreakLinkLost, false)},
                                                       {2, Break(2, 6, msg::kBreakTobLost, true)}};
  const json texts = TaughtPathScene(path, breaks)["entities"][0]["texts"];
  ASSERT_EQ(texts.size(), 3u);
  EXPECT_EQ(texts[0]["text"], "break 1: operator_stop");
  EXPECT_DOUBLE_EQ(texts[0]["pose"]["position"]["x"].get<double>(), 0.020);  // at vector 2
  EXPECT_EQ(texts[1]["text"], "break 2: link_lost");
  EXPECT_DOUBLE_EQ(texts[1]["pose"]["position"]["x"].get<double>(), 0.040);
  EXPECT_EQ(texts[2]["text"], "break 3: tob_lost (open)");  // after the last vector: at it
  EXPECT_DOUBLE_EQ(texts[2]["pose"]["position"]["x"].get<double>(), 0.050);
  // An empty path: an entity without primitives, whatever the breaks.
  const json empty = TaughtPathScene({}, breaks)["entities"][0];
  EXPECT_TRUE(empty["lines"].empty() && empty["spheres"].empty() && empty["texts"].empty()) << empty;
}

}  // namespace
}  // namespace hpt::console
