// Component tests of the grabber, the triangulator and the TOB tracker over Fast DDS shared
// memory (two participants, intraprocess delivery off, a per-process domain and topic suffix),
// and the chain grabber -> blob extractor -> triangulator -> tracker.

#include <gtest/gtest.h>

#include <memory>

#include "hpt/blob_extractor/blob_extractor_component.h"
#include "hpt/core/state_vector.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/msg/sim.h"
#include "hpt/psvs_grabber/psvs_grabber_component.h"
#include "hpt/testing/component_harness.h"
#include "hpt/tob_tracker/tob_tracker_component.h"
#include "hpt/triangulator/triangulator_component.h"

namespace hpt {
namespace {

using framework::PoseFromMsg;
using framework::PoseToMsg;

using testing::AllMatched;
using testing::Collector;
using testing::ComponentHarness;
using testing::PublishUntil;
using testing::SendUntil;

const Pose kXCG = MakePose(RotationExp({0.3, 0.0, 0.0}) * Eigen::Vector3d(1, -1, -1).asDiagonal() *
                               RotationExp({0.0, 0.0, 0.5}),
                           {-40.0, 8.0, 620.0});

// The TOB's three sources at kXCG as triangulated points in C (sigma 0.1 mm across, 0.2 mm in
// depth), as the triangulator would publish them.
msg::StereoPoints SourcesAtTheTruth(const models::TobModelConfig& tob_config) {
  const auto tob = *models::TobModel::Create(tob_config);
  msg::StereoPoints in;
  for (const auto& s : tob.sources_G()) {
    const Eigen::Vector3d p = kXCG * s;
    msg::StereoPoint m;
    m.x_mm(p.x());
    m.y_mm(p.y());
    m.z_mm(p.z());
    m.cov_mm2({0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.04});
    in.points().push_back(m);
  }
  return in;
}

// The TOB at kXCG in front of the twin's camera, seen from a flange pose away from the origin.
msg::SimTruth TruthInFrontOfTheCamera(const psvs_grabber::PsvsGrabberComponentConfig& cfg, TimeNs stamp_ns) {
  const Pose X_W_F = MakePose(RotationExp({0.0, 0.0, 0.4}), {700.0, 200.0, 600.0});
  const Eigen::Vector3d ypr = cfg.twin.x_f_c_ypr_deg * (kPi / 180.0);
  const Pose X_F_C = MakePose(RotationFromEulerZYX(ypr.x(), ypr.y(), ypr.z()), cfg.twin.x_f_c_mm);
  msg::SimTruth truth;
  truth.header().stamp_ns(stamp_ns);
  truth.w_f(PoseToMsg(X_W_F));
  truth.w_g(PoseToMsg(X_W_F * X_F_C * kXCG));
  return truth;
}

TEST(PsvsGrabberComponentTest, SyntheticFrameArrivesWithItsStampAndDiscs) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  psvs_grabber::PsvsGrabberComponentConfig cfg;
  cfg.source_id = 4;
  auto* comp = h.Start<psvs_grabber::PsvsGrabberComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  auto got = std::make_shared<Collector<std::shared_ptr<msg::ComplexImageVga>>>();
  auto sub = h.rig->CreateSubscriber<msg::ComplexImageVga>(
      h.T(framework::topics::kComplexImageVga),
      [got](const msg::ComplexImageVga& m, const framework::SampleMeta&) { got->Add(std::make_shared<msg::ComplexImageVga>(m)); });
  ASSERT_TRUE(AllMatched(sub));
  psvs_grabber::TwinTruth truth;
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>(comp->PublishSyntheticInCamera(kXCG, 555, &truth)); },
                        [&] { return got->size() >= 1; }));
  const auto img = got->samples()[0];
  EXPECT_EQ(img->header().stamp_ns(), 555);
  EXPECT_EQ(img->header().source_id(), 4u);
  EXPECT_EQ(img->width(), 640u);
  EXPECT_EQ(img->encoding(), msg::kEncodingMono8);
  for (const auto& s : truth.discs)
    for (const auto& d : s) {
      const int u = static_cast<int>(std::lround(d.area_centroid_px.x())), v = static_cast<int>(std::lround(d.area_centroid_px.y()));
      EXPECT_GT(img->data()[static_cast<std::size_t>(v * 640 + u)], 200);
    }
  EXPECT_LT(img->data()[0], 40);
  // A frame of the wrong size is refused with the origin named.
  const Status bad = comp->PublishFrame(cv::Mat(240, 320, CV_8UC1), 1, "cam0.png");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("cam0.png: size is 320x240"), std::string::npos) << bad.error().message;
  h.ShutdownComponents();
}

TEST(PsvsGrabberComponentTest, SimTruthTriggerRendersOneExposurePerTruthSample) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  psvs_grabber::PsvsGrabberComponentConfig cfg;
  cfg.trigger = psvs_grabber::GrabberTrigger::kSimTruth;
  cfg.source_id = 1;
  auto* comp = h.Start<psvs_grabber::PsvsGrabberComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  auto got = std::make_shared<Collector<std::shared_ptr<msg::ComplexImageVga>>>();
  auto sub = h.rig->CreateSubscriber<msg::ComplexImageVga>(
      h.T(framework::topics::kComplexImageVga),
      [got](const msg::ComplexImageVga& m, const framework::SampleMeta&) { got->Add(std::make_shared<msg::ComplexImageVga>(m)); });
  auto truth_pub = h.Writer<msg::SimTruth>(framework::topics::kSimTruth);
  ASSERT_TRUE(AllMatched(sub, truth_pub));
  const msg::SimTruth truth = TruthInFrontOfTheCamera(cfg, 4'242);
  ASSERT_TRUE(PublishUntil(**truth_pub, truth, [&] { return got->size() >= 1; }));
  const auto img = got->samples()[0];
  EXPECT_EQ(img->header().stamp_ns(), 4'242);  // the exposure instant is the truth's
  EXPECT_EQ(img->header().source_id(), 1u);
  // Bright at both images of every source of the TOB at kXCG (the camera model's projection).
  const auto cam = *models::PsvsCamera::Create(cfg.twin.camera);
  const auto tob = *models::TobModel::Create(cfg.twin.tob);
  for (const auto& src : tob.sources_G()) {
    const auto px = cam.ProjectDistorted(kXCG * src);
    ASSERT_TRUE(px.has_value());
    for (const Eigen::Vector2d& q : {px->left_px, px->right_px}) {
      const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
      EXPECT_GT(img->data()[static_cast<std::size_t>(v * 640 + u)], 200) << "at " << u << ", " << v;
    }
  }
  EXPECT_LT(img->data()[0], 40);
  EXPECT_EQ(comp->failed(), 0u);
  h.ShutdownComponents();
}

TEST(PsvsGrabberComponentTest, TimedExposureIsStampedAtMidExposureAndArrivesAfterTheTransfer) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  psvs_grabber::PsvsGrabberComponentConfig cfg;
  cfg.trigger = psvs_grabber::GrabberTrigger::kSimTruth;
  cfg.timing_enabled = true;
  cfg.timing.stamp_jitter_ms = 0.0;  // the stamp is then exactly the mid-exposure time
  auto* comp = h.Start<psvs_grabber::PsvsGrabberComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  auto got = std::make_shared<Collector<std::pair<std::int64_t, TimeNs>>>();
  auto sub = h.rig->CreateSubscriber<msg::ComplexImageVga>(
      h.T(framework::topics::kComplexImageVga), [got](const msg::ComplexImageVga& m, const framework::SampleMeta&) {
        got->Add({static_cast<std::int64_t>(m.header().stamp_ns()), MonotonicNowNs()});
      });
  auto truth_pub = h.Writer<msg::SimTruth>(framework::topics::kSimTruth);
  ASSERT_TRUE(AllMatched(sub, truth_pub));
  const TimeNs trigger_ns = MonotonicNowNs();
  const msg::SimTruth truth = TruthInFrontOfTheCamera(cfg, trigger_ns);
  // Repeats of the same truth are one trigger (a stamp not after the newest is ignored).
  ASSERT_TRUE(PublishUntil(**truth_pub, truth, [&] { return got->size() >= 1; }));
  const auto [stamp, received] = got->samples()[0];
  EXPECT_EQ(stamp, trigger_ns + cfg.timing.MidAfterTriggerNs());  // 0.1 ms delay + half of 1 ms
  // Not on the host before the exposure has ended and the transfer is over.
  EXPECT_GE(received, stamp + cfg.timing.ArrivalAfterMidNs());
  EXPECT_EQ(comp->failed(), 0u);
  // The component counts the image once its write has returned, which can be after the reader
  // has it.
  EXPECT_TRUE(testing::WaitUntil([&] { return comp->published() >= 1u; })) << "published " << comp->published();
  EXPECT_EQ(comp->published(), 1u);
  h.ShutdownComponents();
}

TEST(TriangulatorComponentTest, BlobSetInGivesThreePointsOut) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  triangulator::TriangulatorComponentConfig cfg;
  auto* comp = h.Start<triangulator::TriangulatorComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::StereoPoints> got;
  auto sub = h.Collect(framework::topics::kStereoPoints, got);
  auto pub = h.Writer<msg::BlobSet>(framework::topics::kBlobs);
  ASSERT_TRUE(AllMatched(pub, sub));
  const auto cam = *models::PsvsCamera::Create(cfg.triangulator.camera);
  const auto tob = *models::TobModel::Create(cfg.triangulator.tob);
  msg::BlobSet in;
  in.header().stamp_ns(999);
  in.header().seq(3);
  for (const auto& s : tob.sources_G()) {
    const auto px = cam.ProjectDistorted(kXCG * s);
    for (const Eigen::Vector2d& q : {px->left_px, px->right_px}) {
      msg::Blob b;
      b.u_px(q.x());
      b.v_px(q.y());
      b.u_grey_px(q.x());
      b.v_grey_px(q.y());
      b.area_px(60);
      in.blobs().push_back(b);
    }
  }
  ASSERT_TRUE(PublishUntil(**pub, in, [&] { return got.size() >= 1; }));
  const msg::StereoPoints out = got.samples()[0];
  EXPECT_EQ(out.header().stamp_ns(), 999);
  EXPECT_EQ(out.header().seq(), 3u);
  EXPECT_EQ(out.header().frame_id(), 3u);
  EXPECT_EQ(out.unpaired_blobs(), 0u);
  ASSERT_EQ(out.points().size(), 3u);
  for (const auto& p : out.points()) {
    double best = 1e9;
    for (const auto& s : tob.sources_G()) best = std::min(best, (Eigen::Vector3d(p.x_mm(), p.y_mm(), p.z_mm()) - kXCG * s).norm());
    EXPECT_LT(best, 1e-6);
    EXPECT_GT(p.cov_mm2()[8], 0.0);
  }
  h.ShutdownComponents();
}

TEST(TobTrackerComponentTest, PointsAndFlangePoseInGiveTheWorldPoseOut) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  tob_tracker::TobTrackerComponentConfig cfg;
  cfg.tracker.bias_iterations = 0;
  cfg.tracker.x_f_c_mm = {0.0, 0.0, 100.0};
  auto* comp = h.Start<tob_tracker::TobTrackerComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::TobState> got;
  auto sub = h.Collect(framework::topics::kTobState, got);
  auto robot = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  auto pts = h.Writer<msg::StereoPoints>(framework::topics::kStereoPoints);
  ASSERT_TRUE(AllMatched(robot, pts, sub));
  const Pose X_W_F = MakePose(RotationExp({0.0, 0.0, 0.4}), {700.0, 200.0, 600.0});
  msg::RobotState rs;
  rs.w_f(PoseToMsg(X_W_F));
  TimeNs robot_stamp = 990'000;
  ASSERT_TRUE(SendUntil(
      [&] {
        rs.header().stamp_ns(robot_stamp += 1000);
        return static_cast<bool>((*robot)->Publish(rs));
      },
      [&] { return comp->robot_states() > 0; }));
  msg::StereoPoints in = SourcesAtTheTruth(cfg.tracker.tob);
  in.header().stamp_ns(1'000'000);
  ASSERT_TRUE(PublishUntil(**pts, in, [&] { return got.size() >= 1; }));
  const msg::TobState out = got.samples()[0];
  EXPECT_EQ(out.status(), msg::kTobFull);
  EXPECT_EQ(out.sources_seen(), 3u);
  EXPECT_EQ(out.header().frame_id(), 1u);
  const Pose X_F_C = MakeTranslation(0.0, 0.0, 100.0);
  const Pose X_W_G = X_W_F * X_F_C * kXCG;
  EXPECT_LT((PoseFromMsg(out.w_g()).translation() - X_W_G.translation()).norm(), 1e-6);
  EXPECT_LT(RotationAngleBetween(PoseFromMsg(out.w_g()).linear(), X_W_G.linear()), 1e-8);
  EXPECT_LT((PoseFromMsg(out.c_g()).translation() - kXCG.translation()).norm(), 1e-6);
  EXPECT_LT((PoseFromMsg(out.w_p()).translation() - X_W_G * Eigen::Vector3d(0, 0, -120)).norm(), 1e-6);
  EXPECT_NEAR(out.position_sigma_mm()[2], std::sqrt(0.04 * 3) / 3, 1e-6);
  h.ShutdownComponents();
}

TEST(TobTrackerComponentTest, NoFlangePoseNearTheCaptureTimeGivesNoWorldPose) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  tob_tracker::TobTrackerComponentConfig cfg;
  cfg.tracker.bias_iterations = 0;
  auto* comp = h.Start<tob_tracker::TobTrackerComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  Collector<msg::TobState> got;
  auto sub = h.Collect(framework::topics::kTobState, got);
  auto robot = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  auto pts = h.Writer<msg::StereoPoints>(framework::topics::kStereoPoints);
  ASSERT_TRUE(AllMatched(robot, pts, sub));
  msg::StereoPoints in = SourcesAtTheTruth(cfg.tracker.tob);
  const auto expect_no_world_pose = [&](const msg::TobState& out) {
    EXPECT_EQ(out.status(), msg::kTobNoWorldPose);
    EXPECT_EQ(out.sources_seen(), 3u);
    EXPECT_EQ(out.header().frame_id(), 3u);  // C: no world frame
    EXPECT_EQ(out.w_f().x_mm(), 0.0);
    EXPECT_EQ(out.w_g().x_mm(), 0.0);
    EXPECT_EQ(out.w_p().z_mm(), 0.0);
    EXPECT_LT((PoseFromMsg(out.c_g()).translation() - kXCG.translation()).norm(), 1e-6);  // still seen in C
  };
  // Before any robot state.
  in.header().stamp_ns(1'000'000'000);
  ASSERT_TRUE(PublishUntil(**pts, in, [&] { return got.size() >= 1; }));
  expect_no_world_pose(got.samples()[0]);
  // A flange pose 200 ms before the image: beyond max_flange_extrapolation_ms (48 ms).
  msg::RobotState rs;
  rs.w_f(PoseToMsg(MakeTranslation(700.0, 200.0, 600.0)));
  TimeNs robot_stamp = 800'000'000;
  ASSERT_TRUE(SendUntil(
      [&] {
        rs.header().stamp_ns(robot_stamp += 1000);
        return static_cast<bool>((*robot)->Publish(rs));
      },
      [&] { return comp->robot_states() > 0; }));
  in.header().stamp_ns(robot_stamp + 200 * kNsPerMs);
  const std::size_t before = got.size();
  ASSERT_TRUE(PublishUntil(**pts, in, [&] { return got.size() > before; }));
  expect_no_world_pose(got.samples()[before]);
  h.ShutdownComponents();
}

// The chain grabber -> blob extractor -> [triangulator ->] tracker on the test domain: the twin
// renders one image of kXCG stamped `stamp_ns`; with `in_tracker` the tracker triangulates the
// blob sets itself (no triangulator component). No robot state runs in this chain, so the TOB is
// seen in C only: kTobNoWorldPose, with the camera-frame pose of the truth.
void CheckChainRecoversTheTobInCamera(bool in_tracker, TimeNs stamp_ns) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  auto* grabber = h.Start<psvs_grabber::PsvsGrabberComponent>(psvs_grabber::PsvsGrabberComponentConfig{}, h.rig);
  ASSERT_NE(grabber, nullptr);
  ASSERT_NE(h.Start<blob_extractor::BlobExtractorComponent>(blob_extractor::BlobExtractorComponentConfig{}), nullptr);
  if (!in_tracker) {
    ASSERT_NE(h.Start<triangulator::TriangulatorComponent>(triangulator::TriangulatorComponentConfig{}), nullptr);
  }
  tob_tracker::TobTrackerComponentConfig cfg;
  cfg.triangulate = in_tracker;
  auto* tracker = h.Start<tob_tracker::TobTrackerComponent>(cfg);
  ASSERT_NE(tracker, nullptr);
  Collector<msg::TobState> got;
  auto sub = h.Collect(framework::topics::kTobState, got);
  ASSERT_TRUE(AllMatched(sub));
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>(grabber->PublishSyntheticInCamera(kXCG, stamp_ns)); },
                        [&] { return got.size() >= 1; }))
      << "sets handled by the tracker: " << tracker->point_sets();
  const msg::TobState out = got.samples()[0];
  EXPECT_EQ(out.header().stamp_ns(), stamp_ns);
  ASSERT_EQ(out.status(), msg::kTobNoWorldPose);
  EXPECT_EQ(out.sources_seen(), 3u);
  const Pose X = PoseFromMsg(out.c_g());
  EXPECT_LT((X.translation() - kXCG.translation()).norm(), 0.3);
  EXPECT_LT(RotationAngleBetween(X.linear(), kXCG.linear()), DegToRad(1.0));
  EXPECT_GE(tracker->point_sets(), 1u);
  h.ShutdownComponents();
}

// The tracker's verdict on a tracked image ends the tracking: a position-only TOB state for the
// last image, answered from the windows, makes the next image a full search; a full one or a
// state for another image does not.
TEST(BlobExtractorComponentTest, APositionOnlyVerdictOnATrackedImageRequestsAFullSearch) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  auto* grabber = h.Start<psvs_grabber::PsvsGrabberComponent>(psvs_grabber::PsvsGrabberComponentConfig{}, h.rig);
  ASSERT_NE(grabber, nullptr);
  auto* extractor = h.Start<blob_extractor::BlobExtractorComponent>(blob_extractor::BlobExtractorComponentConfig{});
  ASSERT_NE(extractor, nullptr);
  Collector<msg::BlobSet> got;
  auto sub = h.Collect(framework::topics::kBlobs, got);
  auto tob = h.Writer<msg::TobState>(framework::topics::kTobState);
  ASSERT_TRUE(AllMatched(sub, tob));
  TimeNs stamp = 1000;
  for (std::size_t n = 1; n <= 3; ++n) {  // the second and third images are tracked
    ASSERT_TRUE(SendUntil([&] { return static_cast<bool>(grabber->PublishSyntheticInCamera(kXCG, stamp += 1000)); },
                          [&] { return got.size() >= n; }));
  }
  const std::uint64_t last = got.samples().back().header().seq();
  msg::TobState state;
  state.status(msg::kTobFull);
  state.sources_seen(3);
  state.header().seq(last);
  ASSERT_TRUE((*tob)->Publish(state));
  state.status(msg::kTobPositionOnly);
  state.header().seq(last + 100);  // another image
  ASSERT_TRUE((*tob)->Publish(state));
  state.header().seq(last);
  // Until the extractor holds it: its reader may complete the match a moment after our writer,
  // and the verdict must be there before the next image.
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>((*tob)->Publish(state)); },
                        [&] { return extractor->wrong_verdict_seq() == static_cast<std::int64_t>(last); }));
  // The next image takes the verdict up: it is searched in full. (The verdict is only noted
  // where it arrives: in one process it comes back inside the extractor's own publish, with the
  // extractor's lock held; the full demo's playback, where the TOB leaves the view, stalled on
  // it.)
  const std::size_t before = got.size();
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>(grabber->PublishSyntheticInCamera(kXCG, stamp += 1000)); },
                        [&] { return got.size() > before; }));
  EXPECT_EQ(extractor->full_searches_requested(), 1u);
  h.ShutdownComponents();
}

TEST(VisionChainComponentTest, GrabberToTrackerOverSharedMemoryRecoversTheTobPose) {
  CheckChainRecoversTheTobInCamera(false, 42);
}

TEST(TobTrackerComponentTest, WithTriangulateOnBlobSetsInGiveTheTobStateOfTheChain) {
  CheckChainRecoversTheTobInCamera(true, 77);
}

TEST(TobTrackerComponentTest, AClockMappingPutsTheRobotStatesOnTheCamerasClock) {
  ComponentHarness h("vision");
  ASSERT_TRUE(h.ok());
  tob_tracker::TobTrackerComponentConfig cfg;
  cfg.tracker.bias_iterations = 0;
  cfg.tracker.x_f_c_mm = {0.0, 0.0, 100.0};
  auto* comp = h.Start<tob_tracker::TobTrackerComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  // The robot host's clock three hours ahead of the camera's; set before any sample can arrive.
  constexpr TimeNs kRobotAheadNs = 3 * 3600 * kNsPerSecond;
  comp->SetClockMapping(std::make_shared<framework::ClockMapping>(kRobotAheadNs));
  Collector<msg::TobState> got;
  auto sub = h.Collect(framework::topics::kTobState, got);
  auto robot = h.Writer<msg::RobotState>(framework::topics::kRobotState);
  auto pts = h.Writer<msg::StereoPoints>(framework::topics::kStereoPoints);
  ASSERT_TRUE(AllMatched(robot, pts, sub));
  const Pose X_W_F = MakePose(RotationExp({0.0, 0.0, 0.4}), {700.0, 200.0, 600.0});
  msg::RobotState rs;
  rs.w_f(PoseToMsg(X_W_F));
  TimeNs robot_stamp = 990'000 + kRobotAheadNs;  // 10 us before the image, on the robot's clock
  ASSERT_TRUE(SendUntil(
      [&] {
        rs.header().stamp_ns(robot_stamp += 1000);
        return static_cast<bool>((*robot)->Publish(rs));
      },
      [&] { return comp->robot_states() > 0; }));
  msg::StereoPoints in = SourcesAtTheTruth(cfg.tracker.tob);
  in.header().stamp_ns(1'000'000);
  ASSERT_TRUE(PublishUntil(**pts, in, [&] { return got.size() >= 1; }));
  const msg::TobState out = got.samples()[0];
  // Unmapped, the flange poses would lie three hours after the image: no world pose.
  EXPECT_EQ(out.status(), msg::kTobFull);
  EXPECT_EQ(out.header().stamp_ns(), 1'000'000);  // the image's stamp stays on the camera's clock
  const Pose X_W_G = X_W_F * MakeTranslation(0.0, 0.0, 100.0) * kXCG;
  EXPECT_LT((PoseFromMsg(out.w_g()).translation() - X_W_G.translation()).norm(), 1e-6);
  h.ShutdownComponents();
}

}  // namespace
}  // namespace hpt
