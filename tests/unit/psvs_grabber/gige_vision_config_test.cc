#include "hpt/psvs_grabber/gige_vision_source.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "hpt/core/config.h"
#include "hpt/psvs_grabber/psvs_grabber_component.h"

namespace hpt::psvs_grabber {
namespace {

using ::testing::HasSubstr;

TEST(GigeVisionConfigTest, DefaultsAreValid) { EXPECT_TRUE(GigeVisionConfig{}.Validate()); }

TEST(GigeVisionConfigTest, BadValuesAreRejectedNamingFieldAndValue) {
  GigeVisionConfig c;
  c.address = "camera.local";
  c.interface_address = "127.0.0.300";
  c.width_px = 0;
  c.height_px = 20000;
  c.offset_x_px = -1;
  c.trigger = GigeTrigger::kLine;
  c.trigger_line = "";
  c.exposure_us = 0.0;
  c.frame_rate_hz = 2000.0;
  c.stamp_offset_us = 2e6;
  c.n_buffers = 1;
  c.frame_timeout_ms = 5;
  c.reconnect_interval_ms = 100000;
  c.clock.max_points = 0;
  const Status st = c.Validate();
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidConfig);
  const std::string& m = st.error().message;
  for (const char* part : {"address: 'camera.local' is not a dotted IPv4 address", "interface_address: '127.0.0.300'",
                           "width_px: 0", "height_px: 20000", "offset_x_px: -1", "trigger_line: is empty",
                           "exposure_us: 0", "frame_rate_hz: 2000", "stamp_offset_us: 2e+06", "n_buffers: 1",
                           "frame_timeout_ms: 5", "reconnect_interval_ms: 100000", "clock.max_points: 0"}) {
    EXPECT_THAT(m, HasSubstr(part)) << "missing '" << part << "' in:\n" << m;
  }
}

TEST(GigeVisionConfigTest, GrabberSelectsTheCameraFromItsConfig) {
  auto c = LoadConfigFromString<PsvsGrabberComponentConfig>(
      "source: gige\n"
      "gige:\n"
      "  address: 127.0.0.1\n"
      "  trigger: free_running\n"
      "  exposure_us: 1500\n"
      "  frame_rate_hz: 50\n");
  ASSERT_TRUE(c) << c.error().ToString();
  EXPECT_EQ(c->source, GrabberSource::kGige);
  EXPECT_EQ(c->gige.trigger, GigeTrigger::kFreeRunning);
  EXPECT_DOUBLE_EQ(c->gige.exposure_us, 1500.0);
  auto alias = LoadConfigFromString<PsvsGrabberComponentConfig>("source: aravis\n");
  ASSERT_TRUE(alias) << alias.error().ToString();
  EXPECT_EQ(alias->source, GrabberSource::kGige);
}

TEST(GigeVisionConfigTest, GrabberRejectsBadCameraValuesNamingTheField) {
  auto bad_trigger = LoadConfigFromString<PsvsGrabberComponentConfig>("source: gige\ngige:\n  trigger: sometimes\n");
  ASSERT_FALSE(bad_trigger);
  EXPECT_THAT(bad_trigger.error().message, HasSubstr("gige.trigger")) << bad_trigger.error().message;
  EXPECT_THAT(bad_trigger.error().message, HasSubstr("sometimes")) << bad_trigger.error().message;

  auto bad_source = LoadConfigFromString<PsvsGrabberComponentConfig>("source: usb\n");
  ASSERT_FALSE(bad_source);
  EXPECT_THAT(bad_source.error().message, HasSubstr("source")) << bad_source.error().message;
  EXPECT_THAT(bad_source.error().message, HasSubstr("usb")) << bad_source.error().message;

  auto bad_exposure = LoadConfigFromString<PsvsGrabberComponentConfig>("source: gige\ngige:\n  exposure_us: -5\n");
  ASSERT_FALSE(bad_exposure);
  EXPECT_THAT(bad_exposure.error().message, HasSubstr("gige.exposure_us: -5")) << bad_exposure.error().message;

  auto unknown = LoadConfigFromString<PsvsGrabberComponentConfig>("source: gige\ngige:\n  exposure: 5\n");
  ASSERT_FALSE(unknown);
  EXPECT_THAT(unknown.error().message, HasSubstr("gige.exposure")) << unknown.error().message;

  PsvsGrabberComponentConfig c;
  c.source = GrabberSource::kGige;
  c.gige.width_px = 800;
  c.gige.height_px = 600;
  c.trigger = GrabberTrigger::kSimTruth;
  const Status st = c.Validate();
  ASSERT_FALSE(st);
  EXPECT_THAT(st.error().message, HasSubstr("gige.width_px: 800x600 differs")) << st.error().message;
  EXPECT_THAT(st.error().message, HasSubstr("trigger: sim_truth")) << st.error().message;
  // The same values are fine with the twin, which ignores `gige`.
  c.source = GrabberSource::kTwin;
  c.trigger = GrabberTrigger::kCall;
  EXPECT_TRUE(c.Validate()) << c.Validate().error().message;
}

TEST(GigeVisionConfigTest, InvalidConfigIsRefusedBeforeAnyCameraIsTouched) {
  GigeVisionConfig c;
  c.exposure_us = -1.0;
  auto cam = OpenGigeVisionCamera(c);
  ASSERT_FALSE(cam);
  EXPECT_EQ(cam.error().code, ErrorCode::kInvalidConfig);
  EXPECT_THAT(cam.error().message, HasSubstr("exposure_us: -1")) << cam.error().message;
}

}  // namespace
}  // namespace hpt::psvs_grabber
