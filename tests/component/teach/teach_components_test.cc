// Component tests of the blob extractor, the PBVS controller and the path store over Fast DDS
// shared memory: the input message in, the expected output out (two participants, intraprocess
// delivery off, a per-process domain and topic suffix).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "hpt/blob_extractor/blob_extractor_component.h"
#include "hpt/core/state_vector.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/path_store/path_store_component.h"
#include "hpt/pbvs_controller/pbvs_component.h"
#include "hpt/testing/component_harness.h"
#include "synthetic_discs.h"

namespace hpt {
namespace {

using framework::PoseFromMsg;
using framework::PoseToMsg;

using testing::AllMatched;
using testing::Collector;
using testing::ComponentHarness;
using testing::PublishUntil;
using testing::WaitUntil;

// A mono8 complex image of `width` x `height` pixels (row-major) with header seq `seq`.
template <typename Image>
std::unique_ptr<Image> MonoImage(const std::vector<std::uint8_t>& pixels, std::uint32_t width, std::uint32_t height,
                                 std::uint64_t seq) {
  auto img = std::make_unique<Image>();
  img->header().seq(seq);
  img->width(width);
  img->height(height);
  img->encoding(msg::kEncodingMono8);
  std::copy(pixels.begin(), pixels.end(), img->data().begin());
  return img;
}

TEST(BlobExtractorComponentTest, ComplexImageInGivesSixBlobsOutWithTheImageStamp) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  blob_extractor::BlobExtractorComponentConfig cfg;
  auto* comp = h.Start<blob_extractor::BlobExtractorComponent>(cfg);
  ASSERT_NE(comp, nullptr);

  Collector<msg::BlobSet> got;
  auto sub = h.Collect(framework::topics::kBlobs, got);
  auto pub = h.Writer<msg::ComplexImageVga>(framework::topics::kComplexImageVga);
  ASSERT_TRUE(AllMatched(pub, sub));

  const std::vector<blob_extractor::testing::Disc> discs = {
      {100.3, 200.7, 6.0}, {150.1, 190.2, 6.5}, {146.8, 240.4, 7.0},
      {300.6, 200.9, 6.0}, {350.4, 190.1, 6.5}, {347.2, 240.6, 7.0}};
  const auto pixels = blob_extractor::testing::RenderDiscs(discs, {});
  auto img = MonoImage<msg::ComplexImageVga>(pixels, 640, 480, 7);
  img->header().stamp_ns(123'456'789);
  // Images are best effort: the first one may be dropped while the shared-memory ports open, so
  // it is sent again until a blob set comes back.
  ASSERT_TRUE(PublishUntil(**pub, *img, [&] { return got.size() >= 1; })) << "no blob set for the image";
  const msg::BlobSet s = got.samples()[0];
  EXPECT_EQ(s.header().stamp_ns(), 123'456'789);
  EXPECT_EQ(s.header().seq(), 7u);
  EXPECT_EQ(s.width(), 640u);
  EXPECT_FALSE(s.overflow());
  ASSERT_EQ(s.blobs().size(), 6u);
  for (const auto& d : discs) {
    double best = 1e9;
    for (const auto& b : s.blobs()) best = std::min(best, std::hypot(b.u_grey_px() - d.u_px, b.v_grey_px() - d.v_px));
    EXPECT_LT(best, 0.05);
  }

  // A wrong size: an empty set for that frame, and the reason kept.
  img->width(320);
  img->header().seq(8);
  const std::size_t before = got.samples().size();
  ASSERT_TRUE((*pub)->Publish(*img));
  ASSERT_TRUE(got.WaitFor(before + 1));
  const msg::BlobSet bad = got.samples()[before];
  EXPECT_EQ(bad.header().seq(), 8u);
  EXPECT_TRUE(bad.blobs().empty());
  EXPECT_EQ(comp->bad_images(), 1u);
  EXPECT_NE(comp->last_error().find("320x480"), std::string::npos) << comp->last_error();
  h.ShutdownComponents();
}

TEST(BlobExtractorComponentTest, LiveSettingsAreAppliedOrRefusedAndReportedBack) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  auto* comp = h.Start<blob_extractor::BlobExtractorComponent>(blob_extractor::BlobExtractorComponentConfig{});
  ASSERT_NE(comp, nullptr);
  Collector<msg::ExtractorSettings> applied;
  auto sub = h.Collect(framework::topics::kExtractorSettingsApplied, applied);
  auto pub = h.Writer<msg::ExtractorSettings>(framework::topics::kExtractorSettings);
  ASSERT_TRUE(AllMatched(pub, sub));
  // The report of Activate() (transient local): the config's settings, no request answered.
  ASSERT_TRUE(applied.WaitFor(1));
  EXPECT_EQ(applied.samples()[0].header().seq(), 0u);
  EXPECT_EQ(applied.samples()[0].threshold_dn(), 128);

  msg::ExtractorSettings req;
  req.header().seq(1);
  req.threshold_dn(300);
  req.invert(true);
  ASSERT_TRUE((*pub)->Publish(req));
  ASSERT_TRUE(applied.WaitFor(2));
  const msg::ExtractorSettings refused = applied.samples()[1];
  EXPECT_EQ(refused.header().seq(), 1u);
  EXPECT_EQ(refused.threshold_dn(), 128) << "nothing of a refused request is applied";
  EXPECT_FALSE(refused.invert());
  EXPECT_NE(refused.refused().to_string().find("threshold_dn"), std::string::npos) << refused.refused().to_string();

  req.header().seq(2);
  req.threshold_dn(200);
  ASSERT_TRUE((*pub)->Publish(req));
  ASSERT_TRUE(applied.WaitFor(3));
  const msg::ExtractorSettings ok = applied.samples()[2];
  EXPECT_EQ(ok.header().seq(), 2u);
  EXPECT_EQ(ok.threshold_dn(), 200);
  EXPECT_TRUE(ok.invert());
  EXPECT_EQ(ok.refused().to_string(), "");
  EXPECT_EQ(comp->extractor_config().threshold_dn, 200);
  EXPECT_TRUE(comp->extractor_config().invert);
  h.ShutdownComponents();
}

TEST(BlobExtractorComponentTest, SxgaConfigListensToTheSxgaImageTopic) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  blob_extractor::BlobExtractorComponentConfig cfg;
  cfg.extractor.width_px = 1280;
  cfg.extractor.height_px = 1024;
  cfg.extractor.cross = blob_extractor::CrossTemplate::k9x9;
  auto* comp = h.Start<blob_extractor::BlobExtractorComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::BlobSet> got;
  auto sub = h.Collect(framework::topics::kBlobs, got);
  auto pub = h.Writer<msg::ComplexImageSxga>(framework::topics::kComplexImageSxga);
  ASSERT_TRUE(AllMatched(pub, sub));
  blob_extractor::testing::RenderOptions opt;
  opt.width_px = 1280;
  opt.height_px = 1024;
  const std::vector<blob_extractor::testing::Disc> discs = {{400.4, 500.6, 14.0}, {800.7, 510.2, 13.0}};
  const auto pixels = blob_extractor::testing::RenderDiscs(discs, opt);
  auto img = MonoImage<msg::ComplexImageSxga>(pixels, 1280, 1024, 3);
  ASSERT_TRUE(PublishUntil(**pub, *img, [&] { return got.size() >= 1; })) << "no blob set for the image";
  const msg::BlobSet s = got.samples()[0];
  EXPECT_EQ(s.width(), 1280u);
  ASSERT_EQ(s.blobs().size(), 2u);
  EXPECT_NEAR(s.blobs()[0].u_grey_px(), 400.4, 0.02);
  EXPECT_NEAR(s.blobs()[1].v_grey_px(), 510.2, 0.02);
  h.ShutdownComponents();
}

TEST(PbvsComponentTest, TobAndRobotStatesInGiveTheScrewOfTheAlgorithmOut) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  pbvs_controller::PbvsComponentConfig cfg;
  cfg.hand_eye_xyz_mm = {0.0, 80.0, 120.0};
  cfg.hand_eye_ypr_deg = {90.0, 5.0, 0.0};
  auto* comp = h.Start<pbvs_controller::PbvsComponent>(cfg);
  ASSERT_NE(comp, nullptr);

  Collector<msg::FlangeScrew> screws;
  Collector<msg::ControllerStatus> status;
  auto screw_sub = h.Collect(framework::topics::kFlangeScrew, screws);
  auto status_sub = h.Collect(framework::topics::kControllerStatus, status);
  auto tob_pub = h.Writer<msg::TobState>(framework::topics::kTobState);
  auto robot_pub = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  auto settings_pub = h.Writer<msg::ControllerSettings>(framework::topics::kControllerSettings);
  ASSERT_TRUE(AllMatched(tob_pub, robot_pub, settings_pub, screw_sub, status_sub));

  // The TOB 12 mm off D sideways and turned by 4 deg.
  const Pose X_W_F = MakePose(RotationFromEulerZYX(0.2, -0.1, 3.0), Eigen::Vector3d(200.0, 1200.0, 400.0));
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix() *
                                  RotationFromEulerZYX(DegToRad(4.0), 0.0, 0.0),
                              Eigen::Vector3d(12.0, 0.0, 600.0));
  msg::TobState tob;
  tob.header().stamp_ns(1'000'000'000);
  tob.status(msg::kTobFull);
  tob.sources_seen(3);
  tob.c_g(PoseToMsg(X_C_G));
  tob.w_f(PoseToMsg(X_W_F));
  ASSERT_TRUE(PublishUntil(**tob_pub, tob, [&] { return comp->tob_samples() >= 1; }));
  msg::RobotState robot;
  robot.header().stamp_ns(1'010'000'000);
  robot.w_f(PoseToMsg(X_W_F));
  // The component's writers may complete their side of a match a moment after ours: the one
  // cycle is stepped only once they have matched our readers, so that its screw is the first
  // we get (a resend would step again, without the image).
  ASSERT_TRUE(WaitUntil([&] { return comp->screw_readers() >= 1 && comp->status_readers() >= 1; }));
  ASSERT_TRUE(PublishUntil(**robot_pub, robot, [&] { return screws.size() >= 1 && status.size() >= 1; }));

  // The same cycle through the algorithm directly (the message round trip of the poses is exact
  // to about 1e-12).
  auto direct = std::move(pbvs_controller::PbvsController::Create(cfg.controller)).value();
  pbvs_controller::ControllerInput in;
  in.now_ns = 1'010'000'000;
  in.X_W_F = PoseFromMsg(PoseToMsg(X_W_F));
  in.X_F_C = cfg.X_F_C();
  in.target = pbvs_controller::Measurement{PoseFromMsg(PoseToMsg(X_C_G)), false, 1'000'000'000, PoseFromMsg(PoseToMsg(X_W_F))};
  const auto expected = direct->Step(in);
  const msg::FlangeScrew s = screws.samples()[0];
  EXPECT_EQ(s.header().stamp_ns(), 1'000'000'000);  // the image's capture time
  EXPECT_EQ(s.frame(), msg::kScrewFlange);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.v_mm_s()[static_cast<std::size_t>(i)], expected.screw_f[i], 1e-9);
    EXPECT_NEAR(s.w_deg_s()[static_cast<std::size_t>(i)], expected.screw_f[i + 3], 1e-9);
  }
  EXPECT_GT(expected.screw_f.norm(), 1.0);
  EXPECT_EQ(status.samples()[0].mode(), msg::kControlTracking);
  EXPECT_NEAR(status.samples()[0].error_f()[0], expected.error_f[0], 1e-9);

  // Lost: zero screw in the very next cycle.
  tob.status(msg::kTobLost);
  tob.sources_seen(0);
  ASSERT_TRUE(PublishUntil(**tob_pub, tob, [&] { return comp->tob_samples() >= 2; }));
  robot.header().stamp_ns(1'038'000'000);
  const std::size_t screws_before = screws.samples().size();
  const std::size_t status_before = status.samples().size();
  ASSERT_TRUE((*robot_pub)->Publish(robot));
  ASSERT_TRUE(screws.WaitFor(screws_before + 1));
  ASSERT_TRUE(status.WaitFor(status_before + 1));
  const msg::FlangeScrew z = screws.samples()[screws_before];
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(z.v_mm_s()[static_cast<std::size_t>(i)], 0.0);
    EXPECT_EQ(z.w_deg_s()[static_cast<std::size_t>(i)], 0.0);
  }
  EXPECT_EQ(status.samples()[status_before].mode(), msg::kControlLostHold);

  // Live settings: a zcamera offset of 550 mm makes the same TOB 50 mm too far.
  msg::ControllerSettings settings;
  settings.zcamera_offset_mm(550.0);
  settings.stop_on_current_location(true);
  ASSERT_TRUE((*settings_pub)->Publish(settings));
  ASSERT_TRUE(WaitUntil([&] { return comp->settings_applied() >= 1; }));
  tob.status(msg::kTobFull);
  tob.sources_seen(3);
  tob.header().stamp_ns(1'050'000'000);
  ASSERT_TRUE(PublishUntil(**tob_pub, tob, [&] { return comp->tob_samples() >= 3; }));
  robot.header().stamp_ns(1'066'000'000);
  const std::size_t status_tracking = status.samples().size();
  ASSERT_TRUE((*robot_pub)->Publish(robot));
  ASSERT_TRUE(status.WaitFor(status_tracking + 1));
  const msg::ControllerStatus st = status.samples()[status_tracking];
  EXPECT_EQ(st.mode(), msg::kControlTracking);
  // E_F in F; its norm is what D's move changed: |(12, 0, 50)| mm.
  const double e = std::sqrt(st.error_f()[0] * st.error_f()[0] + st.error_f()[1] * st.error_f()[1] +
                             st.error_f()[2] * st.error_f()[2]);
  EXPECT_NEAR(e, std::hypot(12.0, 50.0), 1e-6);
  h.ShutdownComponents();
}

TEST(PathStoreComponentTest, TenTobStatesGiveOneFilteredPathPointAndPlaybackStreamsSetPoints) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  path_store::PathStoreComponentConfig cfg;
  cfg.record_on_start = true;
  cfg.recorder.record_of = path_store::PathOf::kP;
  cfg.playback.tool_xyz_mm = {0.0, 0.0, 200.0};
  auto* comp = h.Start<path_store::PathStoreComponent>(cfg);
  ASSERT_NE(comp, nullptr);

  Collector<msg::PathPoint> points;
  Collector<msg::PathSetPoint> set_points;
  auto point_sub = h.Collect(framework::topics::kPathPoint, points);
  auto sp_sub = h.Collect(framework::topics::kPathSetPoint, set_points);
  auto tob_pub = h.Writer<msg::TobState>(framework::topics::kTobState);
  auto robot_pub = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  ASSERT_TRUE(AllMatched(tob_pub, robot_pub, point_sub, sp_sub));

  // Ten frames of a tip at x = 100 + 0.1 k mm: one vector at the mean, x = 100.45.
  for (int k = 0; k < 10; ++k) {
    msg::TobState tob;
    tob.header().stamp_ns(k * 28 * kNsPerMs);
    tob.status(msg::kTobFull);
    tob.sources_seen(3);
    const Pose X_W_P = MakePose(RotationFromEulerZYX(0.1, 0.0, 3.1), Eigen::Vector3d(100.0 + 0.1 * k, 1300.0, 200.0));
    tob.w_p(PoseToMsg(X_W_P));
    tob.w_g(PoseToMsg(X_W_P * MakeTranslation(0, 0, 120)));
    ASSERT_TRUE(PublishUntil(**tob_pub, tob, [&] { return comp->tob_samples() >= static_cast<std::uint64_t>(k + 1); }));
  }
  ASSERT_TRUE(points.WaitFor(1));
  const msg::PathPoint p = points.samples()[0];
  EXPECT_EQ(p.index(), 0u);
  EXPECT_EQ(p.of(), msg::kPathOfP);
  EXPECT_EQ(p.frames_used(), 10u);
  EXPECT_EQ(p.sources_seen(), 3u);
  EXPECT_NEAR(p.w().x_mm(), 100.45, 1e-9);
  EXPECT_NEAR(p.w().y_mm(), 1300.0, 1e-9);
  ASSERT_EQ(comp->path().points.size(), 1u);

  // Playback of a 2-point path from the current tool pose: set points every RobotState, ending
  // on the last point.
  path_store::Path path;
  path.points.resize(2);
  path.points[0].w = {100.0, 1300.0, 200.0, 0.0, 0.0, 180.0};
  path.points[1].w = {105.6, 1300.0, 200.0, 0.0, 0.0, 180.0};  // 5.6 mm at 50 mm/s: 4 cycles
  const Pose X_W_T0 = ToPose(path.points[0].w);
  ASSERT_TRUE(comp->StartPlayback(path));
  msg::RobotState robot;
  robot.w_f(PoseToMsg(X_W_T0 * cfg.playback.X_F_T().inverse()));  // the tool already on point 0
  // The start, point 0 (no move: no cycle), then 4 cycles to point 1: 5 set points.
  constexpr std::size_t kSetPoints = 5;
  for (std::size_t cycle = 0; cycle < kSetPoints; ++cycle) {
    robot.header().stamp_ns(static_cast<TimeNs>(cycle) * 28 * kNsPerMs);
    ASSERT_TRUE((*robot_pub)->Publish(robot));
    ASSERT_TRUE(set_points.WaitFor(cycle + 1)) << "cycle " << cycle;
  }
  robot.header().stamp_ns(static_cast<TimeNs>(kSetPoints) * 28 * kNsPerMs);
  ASSERT_TRUE((*robot_pub)->Publish(robot));
  ASSERT_TRUE(WaitUntil([&] { return !comp->playing(); }));
  const auto sps = set_points.samples();
  ASSERT_EQ(sps.size(), kSetPoints);
  EXPECT_NEAR(sps.front().w_t().x_mm(), 100.0, 1e-9);
  EXPECT_NEAR(sps[2].w_t().x_mm(), 100.0 + 5.6 * 2.0 / 4.0, 1e-9);
  EXPECT_NEAR(sps.back().w_t().x_mm(), 105.6, 1e-9);
  EXPECT_EQ(sps.back().index(), 1u);
  // The start is the approach (a transit, no torch), then one segment welded.
  EXPECT_EQ(sps.front().move(), msg::kMoveTransit);
  EXPECT_EQ(sps.back().move(), msg::kMoveWeld);
  EXPECT_EQ(sps.back().segment(), 0u);
  h.ShutdownComponents();
}

// The TOB 12 mm off D sideways, seen in C; with the world pose of the flange at `X_W_F` or, for
// kTobNoWorldPose, without one (zero world state vectors, frame C), as the tracker sends it.
msg::TobState TobSeen(TimeNs stamp_ns, std::uint32_t status, const Pose& X_W_F) {
  msg::TobState tob;
  tob.header().stamp_ns(stamp_ns);
  tob.status(status);
  tob.sources_seen(3);
  tob.source_mask(7);
  tob.c_g(PoseToMsg(MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d(12.0, 0.0, 600.0))));
  if (status == msg::kTobNoWorldPose) {
    tob.header().frame_id(3);
  } else {
    tob.header().frame_id(1);
    tob.w_f(PoseToMsg(X_W_F));
  }
  return tob;
}

double Norm3(const std::array<double, 3>& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

// A PBVS component on the test domain with its screw and status readers and its TOB and robot
// state writers, every endpoint matched (`ok`), and the flange pose the tests publish.
struct PbvsRig {
  explicit PbvsRig(const pbvs_controller::PbvsComponentConfig& cfg)
      : comp(h.Start<pbvs_controller::PbvsComponent>(cfg)),
        screw_sub(h.Collect(framework::topics::kFlangeScrew, screws)),
        status_sub(h.Collect(framework::topics::kControllerStatus, status)),
        tob_pub(h.Writer<msg::TobState>(framework::topics::kTobState)),
        robot_pub(h.Writer<msg::RobotState>(framework::topics::kRobotState)),
        ok(h.ok() && comp != nullptr && AllMatched(tob_pub, robot_pub, screw_sub, status_sub) &&
           // the component's writers complete their side of the match too (see the test above)
           WaitUntil([this] { return comp->screw_readers() >= 1 && comp->status_readers() >= 1; })) {}
  ComponentHarness h{"teach"};
  pbvs_controller::PbvsComponent* comp;
  Collector<msg::FlangeScrew> screws;
  Collector<msg::ControllerStatus> status;
  Expected<std::unique_ptr<framework::Subscriber<msg::FlangeScrew>>> screw_sub;
  Expected<std::unique_ptr<framework::Subscriber<msg::ControllerStatus>>> status_sub;
  Expected<std::unique_ptr<framework::Publisher<msg::TobState>>> tob_pub;
  Expected<std::unique_ptr<framework::Publisher<msg::RobotState>>> robot_pub;
  bool ok;
  const Pose X_W_F = MakePose(RotationFromEulerZYX(0.2, -0.1, 3.0), Eigen::Vector3d(200.0, 1200.0, 400.0));
};

TEST(PbvsComponentTest, StateWithoutAWorldPoseMovesNothing) {
  pbvs_controller::PbvsComponentConfig cfg;
  cfg.hand_eye_xyz_mm = {0.0, -80.0, 60.0};
  PbvsRig rig(cfg);
  ASSERT_TRUE(rig.ok);
  msg::RobotState robot;
  robot.w_f(PoseToMsg(rig.X_W_F));

  // First state: seen but no world pose. The next cycle: zero screw, still idle.
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, TobSeen(1'000'000'000, msg::kTobNoWorldPose, rig.X_W_F),
                           [&] { return rig.comp->tob_samples() >= 1; }));
  robot.header().stamp_ns(1'010'000'000);
  ASSERT_TRUE(PublishUntil(**rig.robot_pub, robot, [&] { return rig.screws.size() >= 1 && rig.status.size() >= 1; }));
  EXPECT_EQ(Norm3(rig.screws.samples()[0].v_mm_s()), 0.0);
  EXPECT_EQ(Norm3(rig.screws.samples()[0].w_deg_s()), 0.0);
  EXPECT_EQ(rig.status.samples()[0].mode(), msg::kControlIdle);

  // Tracking with a world pose, then a state without one: zero screw in the next cycle (hold).
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, TobSeen(1'020'000'000, msg::kTobFull, rig.X_W_F), [&] { return rig.comp->tob_samples() >= 2; }));
  std::size_t n = rig.status.size();
  robot.header().stamp_ns(1'030'000'000);
  ASSERT_TRUE((*rig.robot_pub)->Publish(robot));
  ASSERT_TRUE(rig.status.WaitFor(n + 1));
  ASSERT_TRUE(rig.screws.WaitFor(n + 1));
  EXPECT_EQ(rig.status.samples()[n].mode(), msg::kControlTracking);
  EXPECT_GT(Norm3(rig.screws.samples()[n].v_mm_s()), 1.0);
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, TobSeen(1'040'000'000, msg::kTobNoWorldPose, rig.X_W_F), [&] { return rig.comp->tob_samples() >= 3; }));
  n = rig.status.size();
  robot.header().stamp_ns(1'050'000'000);
  ASSERT_TRUE((*rig.robot_pub)->Publish(robot));
  ASSERT_TRUE(rig.status.WaitFor(n + 1));
  ASSERT_TRUE(rig.screws.WaitFor(n + 1));
  EXPECT_EQ(rig.status.samples()[n].mode(), msg::kControlLostHold);
  EXPECT_FALSE(rig.status.samples()[n].saturated());
  EXPECT_EQ(Norm3(rig.screws.samples()[n].v_mm_s()), 0.0);
  EXPECT_EQ(Norm3(rig.screws.samples()[n].w_deg_s()), 0.0);
  rig.h.ShutdownComponents();
}

TEST(PbvsComponentTest, StepOnEachImageLatchesOnlyAValidFlangePose) {
  pbvs_controller::PbvsComponentConfig cfg;
  cfg.hand_eye_xyz_mm = {0.0, -80.0, 60.0};
  cfg.step_on = pbvs_controller::StepTrigger::kTobState;
  cfg.controller.stop_on_current_location = false;  // lost: return to the initial flange pose
  PbvsRig rig(cfg);
  ASSERT_TRUE(rig.ok);

  // An image without a flange pose, before any robot state: one zero screw per image, idle,
  // and the identity is not latched as the initial flange pose.
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, TobSeen(1'000'000'000, msg::kTobNoWorldPose, rig.X_W_F),
                           [&] { return rig.screws.size() >= 1 && rig.status.size() >= 1; }));
  EXPECT_EQ(rig.screws.samples()[0].header().stamp_ns(), 1'000'000'000);
  EXPECT_EQ(Norm3(rig.screws.samples()[0].v_mm_s()), 0.0);
  EXPECT_EQ(rig.status.samples()[0].mode(), msg::kControlIdle);
  EXPECT_FALSE(rig.comp->initial_flange_pose().has_value());

  // An image with its flange pose: stepped at once, as the algorithm steps it; that pose latched.
  std::size_t n = rig.status.size();
  ASSERT_TRUE((*rig.tob_pub)->Publish(TobSeen(1'028'000'000, msg::kTobFull, rig.X_W_F)));
  ASSERT_TRUE(rig.status.WaitFor(n + 1));
  ASSERT_TRUE(rig.screws.WaitFor(n + 1));
  auto direct = std::move(pbvs_controller::PbvsController::Create(cfg.controller)).value();
  pbvs_controller::ControllerInput in;
  in.now_ns = 1'028'000'000;
  in.X_W_F = PoseFromMsg(PoseToMsg(rig.X_W_F));
  in.X_F_C = cfg.X_F_C();
  in.target = pbvs_controller::MeasurementFromTob(TobSeen(1'028'000'000, msg::kTobFull, rig.X_W_F));
  const auto expected = direct->Step(in);
  EXPECT_EQ(rig.status.samples()[n].mode(), msg::kControlTracking);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(rig.screws.samples()[n].v_mm_s()[i], expected.screw_f[static_cast<Eigen::Index>(i)], 1e-9);
  ASSERT_TRUE(rig.comp->initial_flange_pose().has_value());
  EXPECT_LT((rig.comp->initial_flange_pose()->translation() - rig.X_W_F.translation()).norm(), 1e-9);

  // The robot moves on; an image without a flange pose is lost: the return policy drives from the
  // robot's latest flange pose back to the latched one (not toward the world origin).
  const Pose X_W_F2 = rig.X_W_F * MakeTranslation(30.0, 0.0, 0.0);
  msg::RobotState robot;
  robot.header().stamp_ns(1'040'000'000);
  robot.w_f(PoseToMsg(X_W_F2));
  ASSERT_TRUE(PublishUntil(**rig.robot_pub, robot, [&] { return rig.comp->robot_samples() >= 1; }));
  n = rig.status.size();
  ASSERT_TRUE((*rig.tob_pub)->Publish(TobSeen(1'056'000'000, msg::kTobNoWorldPose, rig.X_W_F)));
  ASSERT_TRUE(rig.status.WaitFor(n + 1));
  const msg::ControllerStatus back = rig.status.samples()[n];
  EXPECT_EQ(back.mode(), msg::kControlLostReturn);
  EXPECT_NEAR(back.error_f()[0], -30.0, 1e-6);  // X_F_I = X_W_F2^-1 rig.X_W_F: 30 mm back along F's x
  EXPECT_NEAR(back.error_f()[1], 0.0, 1e-6);
  EXPECT_NEAR(back.error_f()[2], 0.0, 1e-6);
  rig.h.ShutdownComponents();
}

TEST(PathStoreComponentTest, StatesWithoutAWorldPoseAreNeverRecorded) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  path_store::PathStoreComponentConfig cfg;
  cfg.record_on_start = true;
  cfg.recorder.recording_delay_cycles = 1;  // every usable frame is a path point
  cfg.recorder.record_of = path_store::PathOf::kG;
  cfg.recorder.accept_position_only = true;  // even position-only frames would be recorded
  auto* comp = h.Start<path_store::PathStoreComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::PathPoint> points;
  auto point_sub = h.Collect(framework::topics::kPathPoint, points);
  auto tob_pub = h.Writer<msg::TobState>(framework::topics::kTobState);
  ASSERT_TRUE(AllMatched(tob_pub, point_sub));
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(PublishUntil(**tob_pub, TobSeen(k * 28 * kNsPerMs, msg::kTobNoWorldPose, Pose::Identity()),
                             [&] { return comp->tob_samples() >= static_cast<std::uint64_t>(k + 1); }));
  }
  msg::TobState full = TobSeen(3 * 28 * kNsPerMs, msg::kTobFull, Pose::Identity());
  full.w_g(PoseToMsg(MakePose(RotationFromEulerZYX(0.1, 0.0, 3.1), Eigen::Vector3d(100.0, 1300.0, 200.0))));
  ASSERT_TRUE(PublishUntil(**tob_pub, full, [&] { return comp->tob_samples() >= 4; }));
  ASSERT_TRUE(points.WaitFor(1));
  // The one point is the state with a world pose; none at the world origin.
  const msg::PathPoint p = points.samples()[0];
  EXPECT_EQ(p.index(), 0u);
  EXPECT_NEAR(p.w().x_mm(), 100.0, 1e-9);
  EXPECT_NEAR(p.w().y_mm(), 1300.0, 1e-9);
  const path_store::Path path = comp->path();
  ASSERT_EQ(path.points.size(), 1u);
  EXPECT_NEAR(path.points[0].w.x_mm, 100.0, 1e-9);
  h.ShutdownComponents();
}

// A full TobState of the TOB at x = x_mm (G and P), stamped `stamp_ns`.
msg::TobState FullAt(TimeNs stamp_ns, double x_mm) {
  msg::TobState s = TobSeen(stamp_ns, msg::kTobFull, Pose::Identity());
  const Pose X_W_G = MakePose(RotationFromEulerZYX(0.1, 0.0, 3.1), Eigen::Vector3d(x_mm, 1300.0, 200.0));
  s.w_g(PoseToMsg(X_W_G));
  s.w_p(PoseToMsg(X_W_G * MakeTranslation(0, 0, -120)));
  return s;
}

TEST(PathStoreComponentTest, GapsInTheStatesAndTheSessionsBreaksGiveSegmentsWithTheirTimes) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  path_store::PathStoreComponentConfig cfg;
  cfg.record_on_start = true;
  cfg.recorder.recording_delay_cycles = 1;  // every frame is a point
  auto* comp = h.Start<path_store::PathStoreComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::PathPoint> points;
  auto point_sub = h.Collect(framework::topics::kPathPoint, points);
  auto tob_pub = h.Writer<msg::TobState>(framework::topics::kTobState);
  ASSERT_TRUE(AllMatched(tob_pub, point_sub));
  std::uint64_t sent = 0;
  auto send = [&](TimeNs t, double x) {
    ++sent;
    return PublishUntil(**tob_pub, FullAt(t, x), [&] { return comp->tob_samples() >= sent; });
  };
  constexpr TimeNs kCycle = 28 * kNsPerMs;
  // Segment 0: 5 states; then no state for 2 s (the link down); segment 1: 5 states.
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(send(k * kCycle, 100.0 + k));
  const TimeNs resume = 4 * kCycle + 2 * kNsPerSecond;
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(send(resume + k * kCycle, 150.0 + k));
  // The session's watchdog holds a break (states still arrive: the servo re-acquiring), then
  // resumes: segment 2.
  comp->BeginBreak(path_store::BreakReason::kLinkLost);
  for (int k = 5; k < 8; ++k) ASSERT_TRUE(send(resume + k * kCycle, 150.0 + k));
  comp->EndBreak(path_store::BreakReason::kLinkLost);
  for (int k = 8; k < 10; ++k) ASSERT_TRUE(send(resume + k * kCycle, 150.0 + k));
  comp->FinishPath(path_store::BreakReason::kEnd);
  ASSERT_TRUE(points.WaitFor(12));
  const auto got = points.samples();
  ASSERT_EQ(got.size(), 12u);
  EXPECT_EQ(got[4].segment(), 0u);
  EXPECT_EQ(got[5].segment(), 1u);
  EXPECT_EQ(got[9].segment(), 1u);
  EXPECT_EQ(got[10].segment(), 2u);
  EXPECT_NEAR(got[10].w().x_mm(), 158.0, 1e-9);  // the states during the held break are not recorded
  const path_store::Path path = comp->path();
  ASSERT_EQ(path.breaks.size(), 3u);
  EXPECT_EQ(path.breaks[0].reason, path_store::BreakReason::kLinkLost);
  EXPECT_EQ(path.breaks[0].before_index, 5);
  EXPECT_NEAR(path.breaks[0].start_time_s, NsToSeconds(4 * kCycle), 1e-9);
  EXPECT_NEAR(path.breaks[0].end_time_s, NsToSeconds(resume), 1e-9);
  EXPECT_EQ(path.breaks[1].before_index, 10);
  EXPECT_NEAR(path.breaks[1].start_time_s, NsToSeconds(resume + 4 * kCycle), 1e-9);
  EXPECT_NEAR(path.breaks[1].end_time_s, NsToSeconds(resume + 8 * kCycle), 1e-9);
  EXPECT_EQ(path.breaks[2].reason, path_store::BreakReason::kEnd);
  EXPECT_EQ(path.breaks[2].before_index, 12);
  EXPECT_EQ(path_store::SegmentCount(path), 3);
  h.ShutdownComponents();
}

TEST(PathStoreComponentTest, TheArmAtItsLimitBreaksThePathAndEveryBreakGoesOutOnDds) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  path_store::PathStoreComponentConfig cfg;
  cfg.record_on_start = true;
  cfg.recorder.recording_delay_cycles = 1;  // every frame is a point
  cfg.recorder.reach_limit_break_cycles = 3;
  auto* comp = h.Start<path_store::PathStoreComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::PathPoint> points;
  Collector<msg::PathBreak> breaks;
  auto point_sub = h.Collect(framework::topics::kPathPoint, points);
  auto break_sub = h.Collect(framework::topics::kPathBreak, breaks);
  auto tob_pub = h.Writer<msg::TobState>(framework::topics::kTobState);
  auto robot_pub = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  ASSERT_TRUE(AllMatched(tob_pub, point_sub));
  ASSERT_TRUE(AllMatched(robot_pub, break_sub));
  std::uint64_t sent = 0, robot_sent = 0;
  auto send = [&](TimeNs t, double x) {
    ++sent;
    return PublishUntil(**tob_pub, FullAt(t, x), [&] { return comp->tob_samples() >= sent; });
  };
  auto robot = [&](TimeNs t, bool limit) {
    msg::RobotState r;
    r.header().stamp_ns(t);
    r.flags(msg::kRobotInAlter | (limit ? msg::kRobotLimitHit : 0u));
    ++robot_sent;
    return PublishUntil(**robot_pub, r, [&] { return comp->robot_samples() >= robot_sent; });
  };
  constexpr TimeNs kCycle = 28 * kNsPerMs;
  int k = 0;
  for (; k < 4; ++k) ASSERT_TRUE(robot(k * kCycle, false) && send(k * kCycle, 100.0 + k));
  // Three cycles at the limit: the break opens before point 4 at the last cycle recorded.
  for (; k < 7; ++k) ASSERT_TRUE(robot(k * kCycle, true) && send(k * kCycle, 100.0 + k));
  ASSERT_TRUE(breaks.WaitFor(1));
  EXPECT_EQ(breaks.samples()[0].reason(), msg::kBreakReachLimit);
  EXPECT_TRUE(breaks.samples()[0].open());
  EXPECT_EQ(breaks.samples()[0].before_index(), 6u);
  // Free again: the next cycle resumes, the break closes.
  for (; k < 10; ++k) ASSERT_TRUE(robot(k * kCycle, false) && send(k * kCycle, 100.0 + k));
  comp->FinishPath(path_store::BreakReason::kEnd);
  ASSERT_TRUE(points.WaitFor(9));
  ASSERT_TRUE(breaks.WaitFor(3));
  const auto got = breaks.samples();
  ASSERT_EQ(got.size(), 3u) << "the reach limit opened and closed, then the end";
  EXPECT_EQ(got[1].number(), 0u);
  EXPECT_FALSE(got[1].open());
  EXPECT_EQ(got[1].reason(), msg::kBreakReachLimit);
  EXPECT_NEAR(got[1].start_time_s(), NsToSeconds(5 * kCycle), 1e-9);
  EXPECT_NEAR(got[1].end_time_s(), NsToSeconds(7 * kCycle), 1e-9);
  EXPECT_EQ(got[2].number(), 1u);
  EXPECT_EQ(got[2].reason(), msg::kBreakEnd);
  EXPECT_FALSE(got[2].open());
  EXPECT_EQ(got[2].before_index(), 9u);
  const path_store::Path path = comp->path();
  EXPECT_EQ(got[2].origin_ns(), path.origin_ns);
  ASSERT_EQ(path.breaks.size(), 2u);
  EXPECT_EQ(path.breaks[0].reason, path_store::BreakReason::kReachLimit);
  EXPECT_EQ(path_store::SegmentCount(path), 2);
  EXPECT_EQ(points.samples()[6].segment(), 1u);
  h.ShutdownComponents();
}

TEST(PbvsComponentTest, LinkLostSendsAZeroScrewAndTheLinkLostStatusAtOnce) {
  pbvs_controller::PbvsComponentConfig cfg;
  cfg.step_on = pbvs_controller::StepTrigger::kTobState;
  PbvsRig rig(cfg);
  ASSERT_TRUE(rig.ok);
  auto latest = [&] {
    const auto v = rig.screws.samples();
    return v.empty() ? msg::FlangeScrew() : v.back();
  };
  auto latest_mode = [&] {
    const auto v = rig.status.samples();
    return v.empty() ? 0xffffffffu : v.back().mode();
  };
  // Tracking a TOB 30 mm off D: a non-zero screw.
  msg::TobState tob = TobSeen(0, msg::kTobFull, rig.X_W_F);
  tob.c_g(PoseToMsg(MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d(30.0, 0.0, 600.0))));
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, tob, [&] { return Norm3(latest().v_mm_s()) > 10.0; }));
  rig.comp->LinkLost();
  ASSERT_TRUE(WaitUntil([&] { return latest_mode() == msg::kControlLinkLost; }));
  const msg::FlangeScrew at_loss = latest();
  EXPECT_EQ(Norm3(at_loss.v_mm_s()), 0.0);
  EXPECT_EQ(Norm3(at_loss.w_deg_s()), 0.0);
  // A state arriving while the link is lost steps, and holds.
  tob.header().stamp_ns(28 * kNsPerMs);
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, tob, [&] { return latest().header().seq() > at_loss.header().seq(); }));
  EXPECT_EQ(Norm3(latest().v_mm_s()), 0.0);
  EXPECT_EQ(latest_mode(), msg::kControlLinkLost);
  // Restored, after a 2 s gap: the screw resumes on the ramp (at most resume_accel * cycle from
  // zero; repeated states of one stamp add nothing).
  rig.comp->LinkRestored();
  const std::uint64_t held_seq = latest().header().seq();
  tob.header().stamp_ns(2 * kNsPerSecond);
  ASSERT_TRUE(PublishUntil(**rig.tob_pub, tob, [&] { return latest().header().seq() > held_seq; }));
  const double v = Norm3(latest().v_mm_s());
  EXPECT_GT(v, 0.0);
  EXPECT_LE(v, cfg.controller.resume_accel_mm_s2 * cfg.controller.cycle_ms * 1e-3 + 1e-9);
  EXPECT_TRUE(WaitUntil([&] { return latest_mode() == msg::kControlTracking; })) << latest_mode();
  rig.h.ShutdownComponents();
}

TEST(PbvsComponentTest, WithAClockMappingRobotStampsComeInOnThisClockAndScrewStampsGoOutOnTheRobots) {
  ComponentHarness h("teach");
  ASSERT_TRUE(h.ok());
  pbvs_controller::PbvsComponentConfig cfg;  // step_on robot_state: the robot state's stamp is the cycle time
  cfg.hand_eye_xyz_mm = {0.0, 80.0, 120.0};
  auto* comp = h.Start<pbvs_controller::PbvsComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  // The robot host's clock three hours ahead; set before any sample can arrive.
  constexpr TimeNs kRobotAheadNs = 3 * 3600 * kNsPerSecond;
  comp->SetClockMapping(std::make_shared<framework::ClockMapping>(kRobotAheadNs));
  Collector<msg::FlangeScrew> screws;
  Collector<msg::ControllerStatus> status;
  auto screw_sub = h.Collect(framework::topics::kFlangeScrew, screws);
  auto status_sub = h.Collect(framework::topics::kControllerStatus, status);
  auto tob_pub = h.Writer<msg::TobState>(framework::topics::kTobState);
  auto robot_pub = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  ASSERT_TRUE(AllMatched(tob_pub, robot_pub, screw_sub, status_sub));

  const Pose X_W_F = MakeTranslation(200.0, 1200.0, 400.0);
  const Pose X_C_G = MakePose(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d(12.0, 0.0, 600.0));
  msg::TobState tob;
  tob.header().stamp_ns(1'000'000'000);  // the image: this host's clock
  tob.status(msg::kTobFull);
  tob.sources_seen(3);
  tob.c_g(PoseToMsg(X_C_G));
  tob.w_f(PoseToMsg(X_W_F));
  ASSERT_TRUE(PublishUntil(**tob_pub, tob, [&] { return comp->tob_samples() >= 1; }));
  msg::RobotState robot;
  robot.header().stamp_ns(1'010'000'000 + kRobotAheadNs);  // 10 ms later, on the robot's clock
  robot.w_f(PoseToMsg(X_W_F));
  // As above: step once the component's writers have matched our readers, so that the screw of
  // the image is the first we get (a resend steps again without it, stamped with the cycle).
  ASSERT_TRUE(WaitUntil([&] { return comp->screw_readers() >= 1 && comp->status_readers() >= 1; }));
  ASSERT_TRUE(PublishUntil(**robot_pub, robot, [&] { return screws.size() >= 1 && status.size() >= 1; }));
  // The measurement is 10 ms old, not three hours (max_measurement_age_ms 100): it is tracked.
  EXPECT_EQ(status.samples()[0].mode(), msg::kControlTracking);
  EXPECT_EQ(status.samples()[0].header().stamp_ns(), 1'010'000'000);  // the cycle, on this host's clock
  EXPECT_GT(Norm3(screws.samples()[0].v_mm_s()), 1.0);
  // The screw carries its image's stamp on the robot's clock, where the adapter checks it.
  EXPECT_EQ(screws.samples()[0].header().stamp_ns(), 1'000'000'000 + kRobotAheadNs);

  // The link-lost zero screw is stamped now, on the robot's clock too.
  const TimeNs before = MonotonicNowNs();
  const std::size_t n = screws.size();
  comp->LinkLost();
  const TimeNs after = MonotonicNowNs();
  ASSERT_TRUE(screws.WaitFor(n + 1));
  const TimeNs lost_stamp = screws.samples()[n].header().stamp_ns() - kRobotAheadNs;
  EXPECT_GE(lost_stamp, before);
  EXPECT_LE(lost_stamp, after);
  h.ShutdownComponents();
}

}  // namespace
}  // namespace hpt
