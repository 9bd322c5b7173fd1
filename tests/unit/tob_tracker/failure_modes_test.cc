// The vision chain's failure modes on the complex-image twin, through the project's own blob
// extractor, triangulator and tracker: a glint touching a source, a light at the image border,
// extra disc-sized blobs (glint pairs at the TOB's disparity, a faint reflection of the TOB),
// and the reported sigma against the true error on a seeded Monte Carlo of fresh renders.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/blob_extractor/centroids.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/testing/env.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::tob_tracker {
namespace {

using blob_extractor::BlobExtractor;
using blob_extractor::BlobExtractorConfig;
using psvs_grabber::ComplexImageTwin;
using psvs_grabber::Glint;
using psvs_grabber::TwinConfig;
using psvs_grabber::TwinTruth;

/// The chain of the live client with every default: extractor (no tracking: each render is a
/// fresh image), triangulator, tracker.
struct Chain {
  Chain() {
    BlobExtractorConfig ecfg;
    ecfg.tracking = false;
    extractor = std::move(*BlobExtractor::Create(ecfg));
  }
  struct Out {
    blob_extractor::BlobSet blobs;
    triangulator::TriangulationResult points;
    TobEstimate est;
  };
  Out Run(const cv::Mat& image) {
    Out o;
    const blob_extractor::ImageView view{image.ptr<std::uint8_t>(0), image.cols, image.rows,
                                         static_cast<int>(image.step[0])};
    EXPECT_TRUE(extractor->Extract(view, &o.blobs).has_value());
    std::vector<triangulator::BlobCentroid> c;
    blob_extractor::ToCentroids(o.blobs, &c);
    o.points = tri.Process(c);
    std::vector<PointObservation> obs;
    for (const auto& p : o.points.points) obs.push_back(PointObservation{p.p_C_mm, p.cov_mm2, p.rectified, p.sigma_scale});
    o.est = tracker.Process(0, obs);
    return o;
  }
  std::unique_ptr<BlobExtractor> extractor;
  triangulator::Triangulator tri = *triangulator::Triangulator::Create(triangulator::TriangulatorConfig{});
  TobTracker tracker = *TobTracker::Create(TobTrackerConfig{});
};

/// The TOB facing the camera (w toward it), tilted by `tilt_deg` about `axis_deg` in the image
/// plane, spun by `spin_deg` about w, at p.
Pose Facing(const Eigen::Vector3d& p, double tilt_deg = 0.0, double axis_deg = 0.0, double spin_deg = 0.0) {
  const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const double a = DegToRad(axis_deg);
  const Eigen::Matrix3d R = RotationExp(DegToRad(tilt_deg) * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0)) * R0 *
                            RotationExp({0.0, 0.0, DegToRad(spin_deg)});
  return MakePose(R, p);
}

Pose RandomTobPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> spin(-180, 180), az(-180, 180), tilt(0.0, 45.0);
  std::uniform_real_distribution<double> z(450.0, 750.0), f(-0.07, 0.07);
  const double zz = z(rng);
  return Facing({f(rng) * zz - 0.07 * zz, f(rng) * zz, zz}, tilt(rng), az(rng), spin(rng));
}

/// Shifts `X` along x until the rightmost disc (the left view) ends `gap_px` before the image's
/// last column.
Pose AtRightBorder(Pose X, const ComplexImageTwin& twin, double gap_px) {
  for (int it = 0; it < 6; ++it) {
    double umax = -1e9;
    for (int s = 0; s < 3; ++s) {
      const auto d = ComplexImageTwin::DiscGeometry(twin.camera(), 1, X * twin.tob().sources_G()[static_cast<std::size_t>(s)],
                                                    X.linear(), twin.tob().disc_radius_mm(), twin.width(), twin.height());
      umax = std::max(umax, d.bbox_px[2]);
    }
    const double du = (twin.width() - 1 - gap_px) - umax;
    X.translation().x() += du * X.translation().z() / twin.config().camera.a_u_px;
  }
  return X;
}

struct SigmaRatio {
  Eigen::Vector3d pos;  // per axis of G in C: RMS error / RMS propagated sigma
  double angle;
  int full;
};
SigmaRatio RatioOver(const std::vector<Pose>& poses, ComplexImageTwin* twin, Chain* chain, int* border_points = nullptr) {
  Eigen::Vector3d e2 = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  double a2 = 0, av = 0;
  int full = 0;
  cv::Mat img;
  for (const Pose& X : poses) {
    twin->Render(X, &img);
    const auto o = chain->Run(img);
    if (border_points) *border_points += o.points.border_pairs;
    if (o.est.status != TobStatus::kFull) continue;
    ++full;
    const Eigen::Vector3d d = o.est.X_C_G.translation() - X.translation();
    e2 += d.cwiseProduct(d);
    v += o.est.position_cov_C_mm2.diagonal();
    a2 += RotationLog(o.est.X_C_G.linear() * X.linear().transpose()).squaredNorm();
    av += o.est.angle_cov_C_rad2.trace();
  }
  return {(e2.array() / v.array()).sqrt(), std::sqrt(a2 / av), full};
}

/// Every disc of a frame inside the image and apart from the others (as the twin Monte Carlo).
bool Clear(const TwinTruth& t) {
  for (int s = 0; s < 6; ++s) {
    const auto& a = t.discs[static_cast<std::size_t>(s / 2)][static_cast<std::size_t>(s % 2)];
    if (!a.rendered || !a.inside_image) return false;
    for (int q = s + 1; q < 6; ++q) {
      const auto& b = t.discs[static_cast<std::size_t>(q / 2)][static_cast<std::size_t>(q % 2)];
      if (!(a.bbox_px[2] + 6 < b.bbox_px[0] || b.bbox_px[2] + 6 < a.bbox_px[0] || a.bbox_px[3] + 6 < b.bbox_px[1] ||
            b.bbox_px[3] + 6 < a.bbox_px[1]))
        return false;
    }
  }
  return true;
}

std::vector<Pose> ClearPoses(int n, std::uint32_t seed, const ComplexImageTwin& twin) {
  std::mt19937 rng(seed);
  std::vector<Pose> poses;
  while (static_cast<int>(poses.size()) < n) {
    const Pose X = RandomTobPose(rng);
    TwinTruth t;
    t.X_C_G = X;
    bool ok = true;
    for (int s = 0; s < 3 && ok; ++s)
      for (int v = 0; v < 2; ++v)
        t.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(v)] = ComplexImageTwin::DiscGeometry(
            twin.camera(), v, X * twin.tob().sources_G()[static_cast<std::size_t>(s)], X.linear(),
            twin.tob().disc_radius_mm(), twin.width(), twin.height());
    if (Clear(t)) poses.push_back(X);
  }
  return poses;
}

// A glint touching one source's disc, in either view, for each source and several sizes and
// brightnesses: the merged shape is not an imaged disc, so its pair is dropped and the tracker
// reports position only from the two other sources, never a full pose.
TEST(VisionFailureModes, AGlintTouchingAnySourceNeverGivesAFullPose) {
  Chain chain;
  cv::Mat img;
  const std::array<Pose, 2> poses = {Facing({-40.0, 10.0, 600.0}, 20.0, 30.0, 10.0),
                                     Facing({-50.0, -20.0, 520.0}, 35.0, 120.0, -70.0)};
  int cases = 0;
  for (const Pose& X : poses) {
    auto clean_twin = *ComplexImageTwin::Create(TwinConfig{});
    const TwinTruth t = clean_twin->Render(X, &img);
    ASSERT_EQ(chain.Run(img).est.status, TobStatus::kFull);
    for (int s = 0; s < 3; ++s)
      for (int view = 0; view < 2; ++view)
        for (double sigma : {1.5, 2.0, 3.0})
          for (double peak : {120.0, 230.0, 400.0}) {
            const auto& d = t.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(view)];
            const double radius = 0.5 * (d.bbox_px[2] - d.bbox_px[0]);
            TwinConfig cfg;
            // Centred half a sigma outside the disc's edge, on the far side from the other view.
            const double side = view == 0 ? -1.0 : 1.0;
            cfg.glints.push_back(Glint{d.centre_px.x() + side * (radius + 0.5 * sigma), d.centre_px.y(), sigma, peak});
            auto twin = *ComplexImageTwin::Create(cfg);
            twin->Render(X, &img);
            const auto o = chain.Run(img);
            ++cases;
            EXPECT_NE(o.est.status, TobStatus::kFull)
                << "source " << s << " view " << view << " glint sigma " << sigma << " px, peak " << peak << " DN";
            EXPECT_EQ(o.points.merged_pairs, 1) << "source " << s << " view " << view << " sigma " << sigma << " peak " << peak;
          }
  }
  std::printf("%d glints touching a source: none gave a full pose\n", cases);
}

// A light 0.5 px from the image's right border: its blob's grey support is cut by the border,
// so it is flagged, measured on its own pixels and its sigma inflated; the error / sigma stays
// near 1 (a centred TOB gives the same ratio).
TEST(VisionFailureModes, ALightAtTheBorderIsFlaggedAndItsSigmaStaysHonest) {
  auto twin = *ComplexImageTwin::Create(TwinConfig{});
  Chain chain;
  std::vector<Pose> border;
  for (const Pose& X : ClearPoses(60, 5, *twin)) border.push_back(AtRightBorder(X, *twin, 0.5));
  int border_points = 0;
  const SigmaRatio b = RatioOver(border, twin.get(), &chain, &border_points);
  std::printf("light 0.5 px from the border, %zu frames (%d full, %d border points): error / sigma x %.3f y %.3f z %.3f, angle %.3f\n",
              border.size(), b.full, border_points, b.pos.x(), b.pos.y(), b.pos.z(), b.angle);
  EXPECT_GE(border_points, static_cast<int>(border.size()));
  EXPECT_GE(b.full, static_cast<int>(border.size()) - 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(b.pos(k), 0.7) << "axis " << k;
    EXPECT_LE(b.pos(k), 1.4) << "axis " << k;
  }
  EXPECT_GE(b.angle, 0.7);
  EXPECT_LE(b.angle, 1.4);
}

/// Glints (sigma_px, peak_dn) at the images of the 3D points `p_C` in both views.
void AddGlintsAt(const std::vector<Eigen::Vector3d>& p_C, const models::PsvsCamera& cam, double sigma_px, double peak_dn,
                 TwinConfig* cfg) {
  for (const Eigen::Vector3d& p : p_C) {
    const auto px = cam.ProjectDistorted(p);
    ASSERT_TRUE(px);
    cfg->glints.push_back(Glint{px->right_px.x(), px->right_px.y(), sigma_px, peak_dn});
    cfg->glints.push_back(Glint{px->left_px.x(), px->left_px.y(), sigma_px, peak_dn});
  }
}

// Disc-sized glint pairs at the TOB's disparity (on its scan lines, at its depth) and a faint
// mirror reflection of the whole TOB: more than three candidate pairs, among them a second
// triangle with the TOB's sides. The TOB's geometry and the disc model's imaged area pick the
// real three; the pose is as accurate as without them.
TEST(VisionFailureModes, ExtraDiscSizedBlobsDoNotHideTheTob) {
  Chain chain;
  cv::Mat img;
  const std::array<Pose, 3> poses = {Facing({-40.0, -30.0, 600.0}, 15.0, 30.0, 10.0),
                                     Facing({-60.0, -45.0, 520.0}, 30.0, 120.0, -70.0),
                                     Facing({-30.0, -40.0, 700.0}, 40.0, -60.0, 150.0)};
  for (const Pose& X : poses) {
    // Every twin starts from the same noise seed: the reference and the images with extra
    // blobs differ by the glints only.
    auto clean = *ComplexImageTwin::Create(TwinConfig{});
    clean->Render(X, &img);
    const auto reference = chain.Run(img);
    ASSERT_EQ(reference.est.status, TobStatus::kFull);
    const double ref_err = (reference.est.X_C_G.translation() - X.translation()).norm();
    const Eigen::Vector3d g = X.translation();
    // (a) two disc-sized glint pairs at the TOB's depth, beside it.
    TwinConfig pairs;
    AddGlintsAt({g + Eigen::Vector3d(0.0, 45.0, 0.0), g + Eigen::Vector3d(35.0, 60.0, 10.0)}, clean->camera(), 3.0, 230.0,
                &pairs);
    // (b) the TOB mirrored in a plane 40 mm below it (y down in C), fainter and blurred.
    TwinConfig mirror;
    std::vector<Eigen::Vector3d> reflected;
    for (const auto& s : clean->tob().sources_G()) {
      Eigen::Vector3d p = X * s;
      p.y() = 2.0 * (g.y() + 40.0) - p.y();
      reflected.push_back(p);
    }
    AddGlintsAt(reflected, clean->camera(), 3.5, 180.0, &mirror);
    for (const TwinConfig* cfg : {&pairs, &mirror}) {
      auto twin = *ComplexImageTwin::Create(*cfg);
      twin->Render(X, &img);
      const auto o = chain.Run(img);
      const char* what = cfg == &pairs ? "glint pairs" : "reflection";
      EXPECT_GE(o.blobs.count, cfg == &pairs ? 10 : 12) << what;
      ASSERT_EQ(o.est.status, TobStatus::kFull) << what << ": " << o.est.note;
      const double err = (o.est.X_C_G.translation() - X.translation()).norm();
      const double ang = RadToDeg(RotationLog(o.est.X_C_G.linear() * X.linear().transpose()).norm());
      std::printf("%s: %d blobs, %d candidate pairs; G error %.4f mm (%.4f without), %.3f deg\n", what, o.blobs.count,
                  o.points.candidate_pairs, err, ref_err, ang);
      EXPECT_LT(std::abs(err - ref_err), 0.002) << what;
      EXPECT_LT(ang, 0.5) << what;
    }
  }
}

// The reported sigma against the true error on fresh renders with every default (no
// calibration step in the test): error / sigma per axis of G, of the angle and of the tip.
TEST(VisionFailureModes, ReportedSigmaMatchesTheTrueErrorOnFreshRenders) {
  const int frames = hpt::testing::MonteCarloCount(150, 1000);
  auto twin = *ComplexImageTwin::Create(TwinConfig{});
  Chain chain;
  Eigen::Vector3d e2 = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  Eigen::Vector3d a2 = Eigen::Vector3d::Zero(), av = Eigen::Vector3d::Zero();
  Eigen::Vector3d t2 = Eigen::Vector3d::Zero(), tv = Eigen::Vector3d::Zero();
  int full = 0;
  cv::Mat img;
  std::vector<double> skews;
  for (const Pose& X : ClearPoses(frames, 6006, *twin)) {
    twin->Render(X, &img);
    const auto o = chain.Run(img);
    for (int i = 0; i < o.blobs.count; ++i) skews.push_back(o.blobs.blobs[static_cast<std::size_t>(i)].grey_skew);
    if (o.est.status != TobStatus::kFull) continue;
    ++full;
    const Eigen::Vector3d d = o.est.X_C_G.translation() - X.translation();
    const Eigen::Vector3d a = RotationLog(o.est.X_C_G.linear() * X.linear().transpose());
    const Eigen::Vector3d tp = o.est.X_C_P.translation() - (X * chain.tracker.tob().X_G_P()).translation();
    e2 += d.cwiseProduct(d);
    a2 += a.cwiseProduct(a);
    t2 += tp.cwiseProduct(tp);
    v += o.est.position_cov_C_mm2.diagonal();
    av += o.est.angle_cov_C_rad2.diagonal();
    tv += o.est.tip_cov_C_mm2.diagonal();
  }
  const Eigen::Vector3d rp = (e2.array() / v.array()).sqrt(), ra = (a2.array() / av.array()).sqrt(),
                        rt = (t2.array() / tv.array()).sqrt();
  const double n = full;
  std::printf("fresh renders: %d of %d full\n  error / sigma: G x %.3f y %.3f z %.3f; angle x %.3f y %.3f z %.3f; tip x %.3f y %.3f z %.3f\n"
              "  RMS error: G %.4f %.4f %.4f mm, tip %.4f %.4f %.4f mm\n",
              full, frames, rp.x(), rp.y(), rp.z(), ra.x(), ra.y(), ra.z(), rt.x(), rt.y(), rt.z(), std::sqrt(e2.x() / n),
              std::sqrt(e2.y() / n), std::sqrt(e2.z() / n), std::sqrt(t2.x() / n), std::sqrt(t2.y() / n), std::sqrt(t2.z() / n));
  std::sort(skews.begin(), skews.end());
  std::printf("  grey skew of the clean discs: median %.4f, max %.4f (not a disc beyond %.3f)\n", skews[skews.size() / 2],
              skews.back(), chain.extractor->config().disc_skew_tolerance);
  EXPECT_LT(skews.back(), chain.extractor->config().disc_skew_tolerance);
  EXPECT_EQ(full, frames) << "a clear frame was not a full pose";
  for (int k = 0; k < 3; ++k) {
    for (double r : {rp(k), ra(k), rt(k)}) {
      EXPECT_GE(r, 0.8) << "axis " << k;
      EXPECT_LE(r, 1.25) << "axis " << k;
    }
  }
}

}  // namespace
}  // namespace hpt::tob_tracker
