// hpt_console's blob annotations (bridge.h BlobAnnotations): with a full TOB state the blobs are
// named A, B, C and left/right by the tracker's pose projected through the PSVS model; without
// one by scan line; the desired point D is drawn in both views.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "hpt/console/bridge.h"
#include "hpt/core/pose.h"
#include "hpt/framework/msg_conversions.h"

namespace hpt::console {
namespace {

using nlohmann::json;

struct Scene {
  models::PsvsCamera camera = *models::PsvsCamera::Create({});
  models::TobModel tob = *models::TobModel::Create({});
  // The TOB facing the camera 620 mm in front of it, turned a little (the console test session's pose).
  Pose X_C_G = MakePose(RotationExp({0.3, 0.0, 0.0}) * Eigen::Vector3d(1, -1, -1).asDiagonal() *
                            RotationExp({0.0, 0.0, 0.5}),
                        {-30.0, 10.0, 620.0});
  // The six blobs at the sources' distorted projections, in the order `order` (source*2 + left).
  msg::BlobSet Blobs(const std::vector<int>& order, double noise_px = 0.0) const {
    msg::BlobSet set;
    set.header().stamp_ns(1000);
    for (int k : order) {
      const auto px = *camera.ProjectDistorted(X_C_G * tob.sources_G()[static_cast<std::size_t>(k / 2)]);
      const Eigen::Vector2d at = (k % 2 == 1 ? px.left_px : px.right_px) + Eigen::Vector2d(noise_px, -noise_px);
      msg::Blob b;
      b.u_grey_px(at.x());
      b.v_grey_px(at.y());
      b.u_px(at.x());
      b.v_px(at.y());
      b.area_px(40);
      set.blobs().push_back(b);
    }
    return set;
  }
  msg::TobState Tob(std::uint32_t status) const {
    msg::TobState t;
    t.header().stamp_ns(1000);
    t.status(status);
    t.c_g(framework::PoseToMsg(X_C_G));
    return t;
  }
};

std::vector<std::string> Labels(const json& a) {
  std::vector<std::string> out;
  for (const auto& t : a["texts"]) out.push_back(t["text"].get<std::string>());
  return out;
}

TEST(BlobAnnotationsTest, AFullTobNamesEachBlobBySourceAndView) {
  const Scene s;
  // Blobs in a scrambled order, 0.5 px off their predictions: each gets its own name.
  const std::vector<int> order = {3, 0, 5, 2, 1, 4};
  const msg::TobState tob = s.Tob(msg::kTobFull);
  const json a = BlobAnnotations(s.Blobs(order, 0.5), &tob, s.camera, s.tob, std::nullopt);
  ASSERT_EQ(a["circles"].size(), 6u);
  const auto labels = Labels(a);
  const char* kNames[6] = {"A-R", "A-L", "B-R", "B-L", "C-R", "C-L"};
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(labels[i], kNames[order[i]]) << "blob " << i;
  // A is outlined red, B green, C blue.
  EXPECT_GT(a["circles"][1]["outline_color"]["r"].get<double>(), 0.9);
  EXPECT_GT(a["circles"][3]["outline_color"]["g"].get<double>(), 0.9);
  EXPECT_GT(a["circles"][2]["outline_color"]["b"].get<double>(), 0.9);
  EXPECT_TRUE(a["points"].empty());
}

TEST(BlobAnnotationsTest, WithoutAFullTobBlobsArePairedByScanLine) {
  const Scene s;
  const std::vector<int> order = {0, 1, 2, 3, 4, 5};
  for (const std::uint32_t status : {msg::kTobPositionOnly, msg::kTobLost}) {
    const msg::TobState tob = s.Tob(status);
    auto labels = Labels(BlobAnnotations(s.Blobs(order), &tob, s.camera, s.tob, std::nullopt));
    std::sort(labels.begin(), labels.end());
    EXPECT_EQ(labels, (std::vector<std::string>{"L1", "L2", "L3", "R1", "R2", "R3"})) << "status " << status;
  }
  auto labels = Labels(BlobAnnotations(s.Blobs(order), nullptr, s.camera, s.tob, std::nullopt));
  std::sort(labels.begin(), labels.end());
  EXPECT_EQ(labels, (std::vector<std::string>{"L1", "L2", "L3", "R1", "R2", "R3"}));
  // The left view's image of a source lies at larger u.
  const json a = BlobAnnotations(s.Blobs({0, 1}), nullptr, s.camera, s.tob, std::nullopt);
  EXPECT_EQ(Labels(a), (std::vector<std::string>{"R1", "L1"}));
}

TEST(BlobAnnotationsTest, ABlobFarFromEveryPredictionKeepsItsScanLineLabel) {
  const Scene s;
  msg::BlobSet set = s.Blobs({0, 1, 2, 3, 4, 5});
  msg::Blob stray;
  stray.u_grey_px(20.0);
  stray.v_grey_px(20.0);
  stray.area_px(40);
  set.blobs().push_back(stray);
  const msg::TobState tob = s.Tob(msg::kTobFull);
  const auto labels = Labels(BlobAnnotations(set, &tob, s.camera, s.tob, std::nullopt));
  EXPECT_EQ(labels.back(), "?");
  EXPECT_EQ(labels[0], "A-R");
}

TEST(BlobAnnotationsTest, TheDesiredPointIsACrossInEachView) {
  const Scene s;
  const Eigen::Vector3d d(5.0, -3.0, 600.0);
  const json a = BlobAnnotations(s.Blobs({}), nullptr, s.camera, s.tob, d);
  ASSERT_EQ(a["points"].size(), 2u);
  const auto px = *s.camera.ProjectDistorted(d);
  std::map<std::string, Eigen::Vector2d> want = {{"D-R", px.right_px}, {"D-L", px.left_px}};
  for (std::size_t i = 0; i < 2; ++i) {
    const json& p = a["points"][i];
    EXPECT_EQ(p["type"], 4);  // LINE_LIST
    ASSERT_EQ(p["points"].size(), 4u);
    const double cu = (p["points"][0]["x"].get<double>() + p["points"][1]["x"].get<double>()) / 2;
    const double cv = p["points"][0]["y"].get<double>();
    const Eigen::Vector2d& at = want.at(a["texts"][i]["text"].get<std::string>());
    EXPECT_NEAR(cu, at.x(), 1e-9);
    EXPECT_NEAR(cv, at.y(), 1e-9);
  }
  // Behind the camera: nothing drawn, nothing thrown.
  EXPECT_TRUE(BlobAnnotations(s.Blobs({}), nullptr, s.camera, s.tob, Eigen::Vector3d(0, 0, -50))["points"].empty());
}

}  // namespace
}  // namespace hpt::console
