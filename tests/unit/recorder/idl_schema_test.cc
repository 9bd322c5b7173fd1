#include "hpt/recorder/idl_schema.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace hpt::recorder {
namespace {

TEST(IdlSchemaTest, TypeSchemaInlinesItsIncludesAndKeepsModules) {
  auto idl = IdlSchemaFor("hpt::msg::TobState");
  ASSERT_TRUE(idl) << idl.error().message;
  EXPECT_NE(idl->find("struct TobState"), std::string::npos);
  EXPECT_NE(idl->find("struct Header"), std::string::npos) << "common.idl must be inlined";
  EXPECT_NE(idl->find("struct StateVector"), std::string::npos);
  EXPECT_EQ(idl->find("#include"), std::string::npos);
  EXPECT_NE(idl->find("module hpt"), std::string::npos);
  // The dependency comes before its user.
  EXPECT_LT(idl->find("struct Header"), idl->find("struct TobState"));
}

TEST(IdlSchemaTest, EveryFileIsInlinedOnlyOnce) {
  auto idl = IdlSchemaFor("hpt::msg::RobotState");
  ASSERT_TRUE(idl);
  const size_t first = idl->find("struct Header");
  EXPECT_EQ(idl->find("struct Header", first + 1), std::string::npos);
}

TEST(IdlSchemaTest, TypesOfCommonIdlAreFoundToo) {
  auto idl = IdlSchemaFor("hpt::msg::Header");
  ASSERT_TRUE(idl);
  EXPECT_NE(idl->find("struct Header"), std::string::npos);
}

TEST(IdlSchemaTest, UnknownTypeIsNotFoundAndNamed) {
  auto idl = IdlSchemaFor("std_msgs::msg::String");
  ASSERT_FALSE(idl);
  EXPECT_EQ(idl.error().code, ErrorCode::kNotFound);
  EXPECT_NE(idl.error().message.find("std_msgs::msg::String"), std::string::npos);
  EXPECT_FALSE(IdlSchemaFor("TobState")) << "unqualified names are not types";
}

TEST(IdlSchemaTest, KnownTypesListEveryWireType) {
  const auto types = KnownIdlTypes();
  for (const char* t : {"hpt::msg::ComplexImageVga", "hpt::msg::BlobSet", "hpt::msg::StereoPoints",
                        "hpt::msg::RobotState", "hpt::msg::FlangeScrew", "hpt::msg::CorrectionReport", "hpt::msg::PathPoint",
                        "hpt::msg::PathBreak",
                        "hpt::msg::SimTruth", "hpt::msg::RecorderCommand", "hpt::msg::FrameReport"}) {
    EXPECT_NE(std::find(types.begin(), types.end(), t), types.end()) << t;
  }
}

}  // namespace
}  // namespace hpt::recorder
