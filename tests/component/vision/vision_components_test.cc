// Component tests of the grabber, the triangulator and the TOB tracker over Fast DDS shared
// memory (two participants, intraprocess delivery off, a per-process domain and topic suffix),
// and the chain grabber -> blob extractor -> triangulator -> tracker.

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <thread>
#include <memory>

#include "hpt/blob_extractor/blob_extractor_component.h"
#include "hpt/core/state_vector.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/psvs_grabber/psvs_grabber_component.h"
#include "hpt/testing/dds.h"
#include "hpt/tob_tracker/tob_tracker_component.h"
#include "hpt/triangulator/triangulator_component.h"

namespace hpt {
namespace {

Pose FromMsg(const msg::StateVector& s) { return framework::PoseFromMsg(s); }
msg::StateVector ToMsg(const Pose& X) { return framework::PoseToMsg(X); }

using testing::Collector;
using testing::kMatchTimeoutNs;

struct Harness {
  std::shared_ptr<framework::Participant> rig = testing::MakeTestParticipant("vision_rig");
  std::shared_ptr<framework::Participant> node = testing::MakeTestParticipant("vision_node");
  std::string suffix = testing::UniqueTopicSuffix();
  framework::Topic T(const framework::Topic& t) const { return t.WithSuffix(suffix); }
};

// Best-effort streams may drop a sample while the shared-memory ports open: `send` again until
// `arrived` holds (20 x 500 ms).
bool SendUntil(const std::function<bool()>& send, const std::function<bool()>& arrived_within_500ms) {
  for (int attempt = 0; attempt < 20; ++attempt) {
    if (!send()) return false;
    if (arrived_within_500ms()) return true;
  }
  return false;
}

const Pose kXCG = MakePose(RotationExp({0.3, 0.0, 0.0}) * Eigen::Vector3d(1, -1, -1).asDiagonal() *
                               RotationExp({0.0, 0.0, 0.5}),
                           {-40.0, 8.0, 620.0});



TEST(PsvsGrabberComponentTest, SyntheticFrameArrivesWithItsStampAndDiscs) {
  Harness h;
  ASSERT_TRUE(h.rig && h.node);
  psvs_grabber::PsvsGrabberComponentConfig cfg;
  cfg.topic_suffix = h.suffix;
  cfg.source_id = 4;
  auto comp = psvs_grabber::PsvsGrabberComponent::Create(cfg, h.node);
  ASSERT_TRUE(comp) << comp.error().ToString();
  ASSERT_TRUE((*comp)->Configure());
  ASSERT_TRUE((*comp)->Activate());
  auto got = std::make_shared<Collector<std::shared_ptr<msg::ComplexImageVga>>>();
  auto sub = h.rig->CreateSubscriber<msg::ComplexImageVga>(
      h.T(framework::topics::kComplexImageVga),
      [got](const msg::ComplexImageVga& m, const framework::SampleMeta&) { got->Add(std::make_shared<msg::ComplexImageVga>(m)); });
  ASSERT_TRUE(sub);
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs));
  psvs_grabber::TwinTruth truth;
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>((*comp)->PublishSyntheticInCamera(kXCG, 555, &truth)); },
                        [&] { return got->WaitFor(1, std::chrono::milliseconds(500)); }));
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
  const Status bad = (*comp)->PublishFrame(cv::Mat(240, 320, CV_8UC1), 1, "cam0.png");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("cam0.png: size is 320x240"), std::string::npos) << bad.error().message;
  (*comp)->Shutdown();
}

TEST(TriangulatorComponentTest, BlobSetInGivesThreePointsOut) {
  Harness h;
  ASSERT_TRUE(h.rig && h.node);
  triangulator::TriangulatorComponentConfig cfg;
  cfg.topic_suffix = h.suffix;
  auto comp = triangulator::TriangulatorComponent::Create(cfg, h.node);
  ASSERT_TRUE(comp) << comp.error().ToString();
  ASSERT_TRUE((*comp)->Configure());
  ASSERT_TRUE((*comp)->Activate());
  Collector<msg::StereoPoints> got;
  auto sub = h.rig->CreateSubscriber<msg::StereoPoints>(h.T(framework::topics::kStereoPoints), got.Handler());
  auto pub = h.rig->CreatePublisher<msg::BlobSet>(h.T(framework::topics::kBlobs));
  ASSERT_TRUE(sub && pub);
  ASSERT_TRUE((*pub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs));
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
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>((*pub)->Publish(in)); },
                        [&] { return got.WaitFor(1, std::chrono::milliseconds(500)); }));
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
  (*comp)->Shutdown();
}

TEST(TobTrackerComponentTest, PointsAndFlangePoseInGiveTheWorldPoseOut) {
  Harness h;
  ASSERT_TRUE(h.rig && h.node);
  tob_tracker::TobTrackerComponentConfig cfg;
  cfg.topic_suffix = h.suffix;
  cfg.tracker.bias_iterations = 0;
  cfg.tracker.x_f_c_mm = {0.0, 0.0, 100.0};
  auto comp = tob_tracker::TobTrackerComponent::Create(cfg, h.node);
  ASSERT_TRUE(comp) << comp.error().ToString();
  ASSERT_TRUE((*comp)->Configure());
  ASSERT_TRUE((*comp)->Activate());
  Collector<msg::TobState> got;
  auto sub = h.rig->CreateSubscriber<msg::TobState>(h.T(framework::topics::kTobState), got.Handler());
  auto robot = h.rig->CreatePublisher<msg::RobotState>(h.T(framework::topics::kRobotState));
  auto pts = h.rig->CreatePublisher<msg::StereoPoints>(h.T(framework::topics::kStereoPoints));
  ASSERT_TRUE(sub && robot && pts);
  ASSERT_TRUE((*robot)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*pts)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs));
  const Pose X_W_F = MakePose(RotationExp({0.0, 0.0, 0.4}), {700.0, 200.0, 600.0});
  msg::RobotState rs;
  rs.w_f(ToMsg(X_W_F));
  TimeNs robot_stamp = 990'000;
  ASSERT_TRUE(SendUntil(
      [&] {
        rs.header().stamp_ns(robot_stamp += 1000);
        return static_cast<bool>((*robot)->Publish(rs));
      },
      [&] {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
        while ((*comp)->robot_states() == 0 && std::chrono::steady_clock::now() < deadline)
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        return (*comp)->robot_states() > 0;
      }));
  const auto tob = *models::TobModel::Create(cfg.tracker.tob);
  msg::StereoPoints in;
  in.header().stamp_ns(1'000'000);
  for (const auto& s : tob.sources_G()) {
    const Eigen::Vector3d p = kXCG * s;
    msg::StereoPoint m;
    m.x_mm(p.x());
    m.y_mm(p.y());
    m.z_mm(p.z());
    m.cov_mm2({0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.04});
    in.points().push_back(m);
  }
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>((*pts)->Publish(in)); },
                        [&] { return got.WaitFor(1, std::chrono::milliseconds(500)); }));
  const msg::TobState out = got.samples()[0];
  EXPECT_EQ(out.status(), msg::kTobFull);
  EXPECT_EQ(out.sources_seen(), 3u);
  EXPECT_EQ(out.header().frame_id(), 1u);
  const Pose X_F_C = MakeTranslation(0.0, 0.0, 100.0);
  const Pose X_W_G = X_W_F * X_F_C * kXCG;
  EXPECT_LT((FromMsg(out.w_g()).translation() - X_W_G.translation()).norm(), 1e-6);
  EXPECT_LT(RotationAngleBetween(FromMsg(out.w_g()).linear(), X_W_G.linear()), 1e-8);
  EXPECT_LT((FromMsg(out.c_g()).translation() - kXCG.translation()).norm(), 1e-6);
  EXPECT_LT((FromMsg(out.w_p()).translation() - X_W_G * Eigen::Vector3d(0, 0, -120)).norm(), 1e-6);
  EXPECT_NEAR(out.position_sigma_mm()[2], std::sqrt(0.04 * 3) / 3, 1e-6);
  (*comp)->Shutdown();
}

TEST(VisionChainComponentTest, GrabberToTrackerOverSharedMemoryRecoversTheTobPose) {
  Harness h;
  ASSERT_TRUE(h.rig && h.node);
  psvs_grabber::PsvsGrabberComponentConfig gcfg;
  gcfg.topic_suffix = h.suffix;
  blob_extractor::BlobExtractorComponentConfig ecfg;
  ecfg.topic_suffix = h.suffix;
  triangulator::TriangulatorComponentConfig tcfg;
  tcfg.topic_suffix = h.suffix;
  tob_tracker::TobTrackerComponentConfig kcfg;
  kcfg.topic_suffix = h.suffix;
  auto grabber = psvs_grabber::PsvsGrabberComponent::Create(gcfg, h.rig);
  auto extractor = blob_extractor::BlobExtractorComponent::Create(ecfg, h.node);
  auto tri = triangulator::TriangulatorComponent::Create(tcfg, h.node);
  auto tracker = tob_tracker::TobTrackerComponent::Create(kcfg, h.node);
  ASSERT_TRUE(grabber && extractor && tri && tracker);
  for (framework::Component* c : std::initializer_list<framework::Component*>{grabber->get(), extractor->get(), tri->get(), tracker->get()}) {
    ASSERT_TRUE(c->Configure()) << c->name();
    ASSERT_TRUE(c->Activate()) << c->name();
  }
  Collector<msg::TobState> got;
  auto sub = h.rig->CreateSubscriber<msg::TobState>(h.T(framework::topics::kTobState), got.Handler());
  ASSERT_TRUE(sub);
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE(SendUntil([&] { return static_cast<bool>((*grabber)->PublishSyntheticInCamera(kXCG, 42)); },
                        [&] { return got.WaitFor(1, std::chrono::milliseconds(500)); }));
  const msg::TobState out = got.samples()[0];
  EXPECT_EQ(out.header().stamp_ns(), 42);
  ASSERT_EQ(out.status(), msg::kTobFull);
  const Pose X = FromMsg(out.c_g());
  EXPECT_LT((X.translation() - kXCG.translation()).norm(), 0.3);
  EXPECT_LT(RotationAngleBetween(X.linear(), kXCG.linear()), DegToRad(1.0));
  for (framework::Component* c : std::initializer_list<framework::Component*>{tracker->get(), tri->get(), extractor->get(), grabber->get()}) c->Shutdown();
}

}  // namespace
}  // namespace hpt
