#include "hpt/puma_alter/alter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hpt/puma_alter/alter_profile.h"
#include "hpt/testing/eigen.h"

namespace hpt::puma_alter {
namespace {

TEST(AlterCodecTest, StatusRoundTripsAtWireResolution) {
  AlterStatus s;
  s.cycle = 65535;
  s.flags = {true, true, false, true, 7};
  s.joints_deg = {-159.9994, 12.3456, 0.0004, 265.9, -99.9996, 1.0};
  s.w_f = {812.345, -190.004, 1234.567, 179.9994, -45.5, 0.0015};
  std::vector<std::uint8_t> b;
  EncodeStatus(s, &b);
  ASSERT_EQ(b.size(), kAlterStatusBytes);
  EXPECT_EQ(b[0], 0xFF);
  EXPECT_EQ(b[1], 0xFF);
  EXPECT_EQ(b[2], 0x0B);  // bits 0, 1, 3
  EXPECT_EQ(b[3], 7);     // missed count in bits 8-15
  auto back = DecodeStatus(b);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->cycle, 65535);
  EXPECT_EQ(back->flags, s.flags);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(back->joints_deg[i], s.joints_deg[i], 0.0005 + 1e-12);
  EXPECT_NEAR(back->w_f.x_mm, 812.35, 1e-9);
  EXPECT_NEAR(back->w_f.y_mm, -190.00, 1e-9);
  EXPECT_NEAR(back->w_f.roll_deg, 0.002, 1e-9);
}

TEST(AlterCodecTest, StatusIsLittleEndianInItsUnits) {
  AlterStatus s;
  s.joints_deg[0] = 1.0;  // 1000 = 0x3E8 millidegrees
  s.w_f.x_mm = -0.01;     // -1 in 0.01 mm
  std::vector<std::uint8_t> b;
  EncodeStatus(s, &b);
  EXPECT_EQ(b[4], 0xE8);
  EXPECT_EQ(b[5], 0x03);
  EXPECT_EQ(b[28], 0xFF);
  EXPECT_EQ(b[31], 0xFF);
}

TEST(AlterCodecTest, CorrectionRoundTripsWithModeBits) {
  AlterCorrection c;
  c.cycle = 42;
  c.tool_frame = true;
  c.cumulative = true;
  c.enter = true;
  c.d_mm = {1.23, -2.5, 0.01};
  c.r_deg = {0.001, -1.5, 0.5};
  std::vector<std::uint8_t> b;
  EncodeCorrection(c, &b);
  ASSERT_EQ(b.size(), kAlterCorrectionBytes);
  EXPECT_EQ(b[2], 0x03);
  EXPECT_EQ(b[3], 0x40);
  auto back = DecodeCorrection(b);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->cycle, 42);
  EXPECT_TRUE(back->tool_frame && back->cumulative && back->enter && !back->leave);
  EXPECT_EIGEN_NEAR(back->d_mm, c.d_mm, 1e-9);
  EXPECT_EIGEN_NEAR(back->r_deg, c.r_deg, 1e-9);
}

TEST(AlterCodecTest, WrongSizesAndUnknownModeBitsAreProtocolErrors) {
  std::vector<std::uint8_t> b(27, 0);
  auto c = DecodeCorrection(b);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("27 bytes"), std::string::npos);
  b.assign(28, 0);
  b[2] = 0x04;
  c = DecodeCorrection(b);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("mode word at bytes 2-3 is 4"), std::string::npos) << c.error().message;
  EXPECT_FALSE(DecodeStatus(std::vector<std::uint8_t>(51, 0)));
}

TEST(AlterCompositionTest, WorldModeRotatesAboutWorldAxesAndAddsWorldTranslation) {
  const Pose X = MakePose(RotationExp(Eigen::Vector3d(0, 0, kPi / 2)), Eigen::Vector3d(100, 0, 0));
  AlterCorrection c;
  c.d_mm = {0, 0, 5};
  c.r_deg = {90, 0, 0};  // about world x
  const Pose Y = ComposeCorrection(X, c);
  EXPECT_EIGEN_NEAR(Y.translation(), Eigen::Vector3d(100, 0, 5), 1e-12);
  EXPECT_EIGEN_NEAR(Y.linear(), (RotationExp(Eigen::Vector3d(kPi / 2, 0, 0)) * X.linear()).eval(), 1e-12);
}

TEST(AlterCompositionTest, ToolModePostMultipliesInTheToolFrame) {
  const Pose X = MakePose(RotationExp(Eigen::Vector3d(0, 0, kPi / 2)), Eigen::Vector3d(100, 0, 0));
  AlterCorrection c;
  c.tool_frame = true;
  c.d_mm = {10, 0, 0};  // along the tool x, which is world y
  const Pose Y = ComposeCorrection(X, c);
  EXPECT_EIGEN_NEAR(Y.translation(), Eigen::Vector3d(100, 10, 0), 1e-12);
}

TEST(AlterCompositionTest, CorrectionBetweenInvertsComposeInBothModes) {
  const Pose A = MakePose(RotationExp(Eigen::Vector3d(0.1, -0.2, 0.3)), Eigen::Vector3d(500, 100, 800));
  const Pose B = MakePose(RotationExp(Eigen::Vector3d(0.12, -0.19, 0.31)), Eigen::Vector3d(502, 99, 801));
  for (bool tool : {false, true}) {
    const Pose Y = ComposeCorrection(A, CorrectionBetween(A, B, tool));
    EXPECT_EIGEN_NEAR(Y.matrix(), B.matrix(), 1e-9);
  }
}

TEST(AlterCompositionTest, IncrementalAccumulatesWhileCumulativeRestatesTheWholeOffset) {
  const Pose nominal = MakeTranslation(0, 0, 0);
  AlterCorrection inc;
  inc.d_mm = {1, 0, 0};
  Pose X = nominal;
  for (int i = 0; i < 3; ++i) X = ComposeCorrection(X, inc);
  EXPECT_NEAR(X.translation().x(), 3.0, 1e-12);
  AlterCorrection cum = inc;
  cum.cumulative = true;
  Pose Z = nominal;
  for (int i = 0; i < 3; ++i) Z = ComposeCorrection(nominal, cum);
  EXPECT_NEAR(Z.translation().x(), 1.0, 1e-12);
}

TEST(AlterCompositionTest, ClampKeepsTheDirection) {
  AlterCorrection c;
  c.d_mm = {3, 4, 0};  // 5 mm
  c.r_deg = {0, 0, 1};
  EXPECT_TRUE(ClampCorrection(&c, 2.8, 1.68));
  EXPECT_NEAR(c.d_mm.norm(), 2.8, 1e-12);
  EXPECT_NEAR(c.d_mm.x() / c.d_mm.y(), 0.75, 1e-12);
  EXPECT_NEAR(c.r_deg.z(), 0.56, 1e-12);
}

TEST(AlterCompositionTest, ClampZeroesANonFiniteCorrectionAndSaysSo) {
  AlterCorrection c;
  c.d_mm = {std::nan(""), 0.5, 0};  // a NaN norm compares false with every limit
  c.r_deg = {0, 0, 0.1};
  EXPECT_TRUE(ClampCorrection(&c, 2.8, 1.68));
  EXPECT_TRUE(c.IsZero());
  c.d_mm = {0.1, 0, 0};
  c.r_deg = {0, std::numeric_limits<double>::infinity(), 0};
  EXPECT_TRUE(ClampCorrection(&c, 2.8, 1.68));
  EXPECT_TRUE(c.IsZero());
  c.d_mm = {1, 0, 0};  // within the limits: untouched
  c.r_deg = {0, 0, 1};
  EXPECT_FALSE(ClampCorrection(&c, 2.8, 1.68));
  EXPECT_EQ(c.d_mm, Eigen::Vector3d(1, 0, 0));
}

// The profile's line arithmetic (alter_profile.h): 62 + 38 bytes of 10 bits.
TEST(AlterProfileTest, ExchangeFitsTheCycleAt38400ButNotAt19200) {
  const AlterProfileConfig p;
  EXPECT_EQ(kStatusFrameBytes, 62);
  EXPECT_EQ(kCorrectionFrameBytes, 38);
  EXPECT_NEAR(NsToSeconds(ExchangeTimeNs(38400)) * 1e3, 1000.0 / 38.4, 1e-6);  // 26.04 ms
  EXPECT_LT(ExchangeTimeNs(38400), p.CycleNs());
  EXPECT_GT(ExchangeTimeNs(19200), p.CycleNs());
  EXPECT_GT(LineTimeNs(kStatusFrameBytes, 19200), p.CycleNs());  // STATUS alone: 32.3 ms
  EXPECT_NEAR(p.MaxStepMm(), 2.8, 1e-12);
  EXPECT_NEAR(p.MaxStepDeg(), 1.68, 1e-12);
}

TEST(AlterProfileTest, UnsupportedBaudRateIsNamedInValidation) {
  AlterProfileConfig p;
  p.baud_bps = 9600;
  Status s = p.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("baud_bps: 9600"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace hpt::puma_alter
