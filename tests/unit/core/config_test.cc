#include "hpt/core/config.h"

#include <gtest/gtest.h>

#include "hpt/testing/env.h"

namespace hpt {
namespace {

enum class Mode { kFast, kSlow };
std::span<const EnumName<Mode>> EnumNames(Mode) {
  static constexpr EnumName<Mode> kNames[] = {{Mode::kFast, "fast"}, {Mode::kSlow, "slow"}};
  return kNames;
}

struct InnerConfig {
  double gain = 1.5;              ///< unitless, > 0
  std::array<double, 3> offset_mm{0.0, 0.0, 0.0};
  template <typename A>
  void Serialize(A* a) {
    a->Visit("gain", &gain);
    a->Visit("offset_mm", &offset_mm);
  }
  Status Validate() const {
    ConfigProblems p;
    p.Check(gain > 0.0, "gain", ValueToString(gain) + " must be > 0");
    return p.ToStatus("inner");
  }
};

struct TestConfig {
  int threshold_dn = 200;          ///< [0, 255]
  double zcamera_offset_mm = 600;  ///< > 0
  std::string name = "tob";
  Mode mode = Mode::kFast;
  bool enabled = true;
  std::vector<int> ids{1, 2};
  Eigen::Vector3d tip_mm{0, 0, -120};
  std::optional<double> limit_mm;
  InnerConfig inner;
  template <typename A>
  void Serialize(A* a) {
    a->Visit("threshold_dn", &threshold_dn);
    a->Visit("zcamera_offset_mm", &zcamera_offset_mm);
    a->Visit("name", &name);
    a->Visit("mode", &mode);
    a->Visit("enabled", &enabled);
    a->Visit("ids", &ids);
    a->Visit("tip_mm", &tip_mm);
    a->Visit("limit_mm", &limit_mm);
    a->Visit("inner", &inner);
  }
  Status Validate() const {
    ConfigProblems p;
    p.Check(threshold_dn >= 0 && threshold_dn <= 255, "threshold_dn", ValueToString(threshold_dn) + " is outside [0, 255]");
    p.Check(zcamera_offset_mm > 0, "zcamera_offset_mm", ValueToString(zcamera_offset_mm) + " must be > 0");
    p.Merge("inner", inner.Validate());
    return p.ToStatus("test config");
  }
};

TEST(ConfigTest, DefaultsAreValid) { EXPECT_TRUE(TestConfig{}.Validate()); }

TEST(ConfigTest, EmptyDocumentGivesDefaults) {
  auto cfg = LoadConfigFromString<TestConfig>("");
  ASSERT_TRUE(cfg) << cfg.error().ToString();
  EXPECT_EQ(cfg->threshold_dn, 200);
}

TEST(ConfigTest, EveryInvalidValueIsNamedAtOnce) {
  auto cfg = LoadConfigFromString<TestConfig>("threshold_dn: 300\nzcamera_offset_mm: -1\ninner: {gain: 0}\n", "cfg.yaml");
  ASSERT_FALSE(cfg);
  const std::string& msg = cfg.error().message;
  EXPECT_EQ(cfg.error().code, ErrorCode::kInvalidConfig);
  EXPECT_NE(msg.find("cfg.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("threshold_dn: 300"), std::string::npos) << msg;
  EXPECT_NE(msg.find("zcamera_offset_mm: -1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("inner.gain: 0"), std::string::npos) << msg;
}

TEST(ConfigTest, UnknownKeysAreRejectedWithTheirPath) {
  auto cfg = LoadConfigFromString<TestConfig>("threshold_dn: 10\ninner: {gian: 2}\nbogus: 1\n");
  ASSERT_FALSE(cfg);
  EXPECT_NE(cfg.error().message.find("inner.gian: unknown key"), std::string::npos) << cfg.error().message;
  EXPECT_NE(cfg.error().message.find("bogus: unknown key"), std::string::npos) << cfg.error().message;
}

TEST(ConfigTest, WrongTypesNameTheFieldAndValue) {
  auto cfg = LoadConfigFromString<TestConfig>("threshold_dn: high\nmode: medium\ntip_mm: [1, 2]\nenabled: maybe\n");
  ASSERT_FALSE(cfg);
  const std::string& msg = cfg.error().message;
  EXPECT_NE(msg.find("threshold_dn: 'high' is not a valid integer"), std::string::npos) << msg;
  EXPECT_NE(msg.find("mode: 'medium' is not one of {fast, slow}"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tip_mm: expected a list of 3 numbers"), std::string::npos) << msg;
  EXPECT_NE(msg.find("enabled: 'maybe'"), std::string::npos) << msg;
}

TEST(ConfigTest, MalformedYamlReportsLine) {
  auto cfg = LoadConfigFromString<TestConfig>("a: [1, 2\nb: 3\n", "bad.yaml");
  ASSERT_FALSE(cfg);
  EXPECT_NE(cfg.error().message.find("bad.yaml: malformed YAML at line"), std::string::npos) << cfg.error().message;
}

TEST(ConfigTest, MissingFileIsNotFound) {
  auto cfg = LoadConfig<TestConfig>("/nonexistent/dir/x.yaml");
  ASSERT_FALSE(cfg);
  EXPECT_EQ(cfg.error().code, ErrorCode::kNotFound);
  EXPECT_NE(cfg.error().message.find("/nonexistent/dir/x.yaml"), std::string::npos);
}

TEST(ConfigTest, SaveThenLoadRoundTrips) {
  TestConfig c;
  c.threshold_dn = 17;
  c.zcamera_offset_mm = 0.1 + 0.2;  // not exactly representable in short decimal
  c.name = "a b: c";
  c.mode = Mode::kSlow;
  c.enabled = false;
  c.ids = {5, 6, 7};
  c.tip_mm = {1.25, -2.5, 1e-7};
  c.limit_mm = 3.0;
  c.inner.gain = 2.0;
  c.inner.offset_mm = {1, 2, 3};
  const auto path = testing::MakeTempDir() / "c.yaml";
  ASSERT_TRUE(SaveConfig(path, c));
  auto back = LoadConfig<TestConfig>(path);
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->threshold_dn, c.threshold_dn);
  EXPECT_EQ(back->zcamera_offset_mm, c.zcamera_offset_mm);
  EXPECT_EQ(back->name, c.name);
  EXPECT_EQ(back->mode, c.mode);
  EXPECT_EQ(back->enabled, c.enabled);
  EXPECT_EQ(back->ids, c.ids);
  EXPECT_EQ(back->tip_mm, c.tip_mm);
  EXPECT_EQ(back->limit_mm, c.limit_mm);
  EXPECT_EQ(back->inner.gain, c.inner.gain);
  EXPECT_EQ(back->inner.offset_mm, c.inner.offset_mm);
}

}  // namespace
}  // namespace hpt
