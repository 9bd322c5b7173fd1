#include "hpt/blob_extractor/blob_extractor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "hpt/testing/env.h"
#include "synthetic_discs.h"

namespace hpt::blob_extractor {
namespace {

using testing::Disc;
using testing::RenderDiscs;
using testing::RenderOptions;

constexpr double kPi = 3.14159265358979323846;

ImageView View(const std::vector<std::uint8_t>& img, int w, int h) {
  return ImageView{img.data(), w, h, w};
}

std::unique_ptr<BlobExtractor> MakeExtractor(const BlobExtractorConfig& cfg = {}) {
  auto ex = BlobExtractor::Create(cfg);
  EXPECT_TRUE(ex) << ex.error().ToString();
  return std::move(ex).value();
}

// The six images of three sources in two views, as in a PSVS complex image.
std::vector<Disc> SixDiscs(double du = 0.0, double dv = 0.0) {
  return {{100.3 + du, 200.7 + dv, 6.0}, {150.1 + du, 190.2 + dv, 6.5}, {146.8 + du, 240.4 + dv, 7.0},
          {300.6 + du, 200.9 + dv, 6.0}, {350.4 + du, 190.1 + dv, 6.5}, {347.2 + du, 240.6 + dv, 7.0}};
}

// The blob nearest (u, v), by binary centroid.
const Blob* Nearest(const BlobSet& s, double u, double v) {
  const Blob* best = nullptr;
  double best_d = 1e300;
  for (int i = 0; i < s.count; ++i) {
    const Blob& b = s.blobs[static_cast<std::size_t>(i)];
    const double d = std::hypot(b.u_px - u, b.v_px - v);
    if (d < best_d) {
      best_d = d;
      best = &b;
    }
  }
  return best;
}

TEST(SyntheticDiscsTest, ExactCoverageSumsToTheDiscAreaAndMatchesSupersampling) {
  const double r = 5.3, cu = 10.37, cv = 9.81;
  double total = 0.0;
  for (int v = 0; v < 20; ++v)
    for (int u = 0; u < 20; ++u) total += testing::DiscRectangleArea(cu, cv, r, u - 0.5, u + 0.5, v - 0.5, v + 0.5);
  EXPECT_NEAR(total, kPi * r * r, 1e-9);
  // One edge pixel against a fine supersampling of the same square.
  const int u = 15, v = 11;
  int inside = 0;
  constexpr int kN = 2000;
  for (int j = 0; j < kN; ++j)
    for (int i = 0; i < kN; ++i) {
      const double x = u - 0.5 + (i + 0.5) / kN - cu, y = v - 0.5 + (j + 0.5) / kN - cv;
      inside += x * x + y * y <= r * r;
    }
  EXPECT_NEAR(testing::DiscRectangleArea(cu, cv, r, u - 0.5, u + 0.5, v - 0.5, v + 0.5),
              static_cast<double>(inside) / (kN * kN), 2e-5);
}

TEST(BlobExtractorConfigTest, DefaultsAreValid) { EXPECT_TRUE(BlobExtractorConfig{}.Validate()); }

TEST(BlobExtractorConfigTest, EachInvalidValueIsNamed) {
  BlobExtractorConfig c;
  c.threshold_dn = 300;
  c.window_px = 4;
  c.min_area_px = 0;
  c.expected_blobs = 17;
  const Status s = c.Validate();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidConfig);
  for (const char* needle : {"threshold_dn: 300", "window_px: 4", "min_area_px: 0", "expected_blobs: 17"})
    EXPECT_NE(s.error().message.find(needle), std::string::npos) << s.error().message;
  EXPECT_FALSE(BlobExtractor::Create(c));
}

TEST(BlobExtractorConfigTest, SaveThenLoadRoundTrips) {
  BlobExtractorConfig c;
  c.threshold_dn = 200;
  c.cross = CrossTemplate::k9x9;
  c.grey_background = GreyBackground::kLocalBorderMean;
  c.invert = true;
  auto back = LoadConfigFromString<BlobExtractorConfig>(ConfigToString(c));
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->threshold_dn, 200);
  EXPECT_EQ(back->cross, CrossTemplate::k9x9);
  EXPECT_EQ(back->grey_background, GreyBackground::kLocalBorderMean);
  EXPECT_TRUE(back->invert);
  auto bad = LoadConfigFromString<BlobExtractorConfig>("cross: 7x7\n");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("cross: '7x7'"), std::string::npos) << bad.error().message;
}

TEST(BlobExtractorTest, SingleDiscYieldsOneBlobAtItsCentre) {
  constexpr double kU = 321.37, kV = 203.81, kGreyTolPx = 0.005, kBinaryTolPx = 0.1;
  RenderOptions opt;
  opt.noise_dn = 0.0;
  const auto img = RenderDiscs({{kU, kV, 6.4}}, opt);
  auto ex = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 1);
  const Blob& b = s.blobs[0];
  EXPECT_NEAR(b.u_grey_px, kU, kGreyTolPx);
  EXPECT_NEAR(b.v_grey_px, kV, kGreyTolPx);
  EXPECT_NEAR(b.u_px, kU, kBinaryTolPx);
  EXPECT_NEAR(b.v_px, kV, kBinaryTolPx);
  // About the disc's area at the half-level threshold.
  EXPECT_NEAR(b.area_px, kPi * 6.4 * 6.4, 6.0);
  EXPECT_GE(b.peak_dn, 245);
  EXPECT_LE(b.u_min_px, 316);
  EXPECT_GE(b.u_max_px, 327);
  EXPECT_FALSE(b.tracked);
  EXPECT_FALSE(s.overflow);
}

TEST(BlobExtractorTest, NoiseFreeTiltedDiscsMatchTheirAreaCentroidsToFiveThousandthsOfAPixel) {
  // Issue 3: with noise off the grey-weighted centroid matches the area centroid to about
  // 0.005 px. What remains is the 8-bit rounding of the image and the pixel sampling of the blur
  // tail clipped at grey_floor_dn: 2D RMS <= 0.005 px, no coordinate off by more than 0.008 px.
  constexpr double kRmsTolPx = 0.005, kMaxTolPx = 0.008;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> frac(0.0, 1.0), r_px(5.3, 8.9), tilt(0.0, 45.0), angle(0.0, kPi);
  RenderOptions opt;
  opt.noise_dn = 0.0;
  auto ex = MakeExtractor();
  double worst = 0.0, s2 = 0.0;
  int n = 0;
  for (int f = 0; f < 20; ++f) {
    std::vector<Disc> discs;
    for (int i = 0; i < 6; ++i)
      discs.push_back({60.0 + 100.0 * i + frac(rng), 150.0 + 150.0 * (i % 2) + frac(rng), r_px(rng),
                       std::cos(tilt(rng) * kPi / 180.0), angle(rng)});
    BlobSet s;
    ex->ResetTracking();
    ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, opt), 640, 480), &s));
    ASSERT_EQ(s.count, 6);
    for (const Disc& d : discs) {
      const Blob* b = Nearest(s, d.u_px, d.v_px);
      worst = std::max({worst, std::abs(b->u_grey_px - d.u_px), std::abs(b->v_grey_px - d.v_px)});
      s2 += std::pow(b->u_grey_px - d.u_px, 2) + std::pow(b->v_grey_px - d.v_px, 2);
      ++n;
    }
  }
  std::printf("noise-free tilted discs: worst coordinate error %.5f px, 2D RMS %.5f px\n", worst, std::sqrt(s2 / n));
  EXPECT_LE(std::sqrt(s2 / n), kRmsTolPx);
  EXPECT_LE(worst, kMaxTolPx);
}

TEST(BlobExtractorTest, SixDiscsYieldSixBlobs) {
  const auto discs = SixDiscs();
  const auto img = RenderDiscs(discs, RenderOptions{});
  auto ex = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 6);
  for (const Disc& d : discs) {
    const Blob* b = Nearest(s, d.u_px, d.v_px);
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(b->u_grey_px, d.u_px, 0.05);
    EXPECT_NEAR(b->v_grey_px, d.v_px, 0.05);
  }
}

// The default rig (issue 3): 8 mm discs at 450-750 mm with a_u = 1000 px (radius 5.3-8.9 px),
// tilts up to 45 deg, 0.8 px blur, 2 DN read noise. Targets: grey-weighted RMS <= 0.02 px and the
// paper's binary mean <= 0.12 px, against the exact area centroids (the shapes' centres).
struct Accuracy {
  double grey_rms_px;
  double binary_rms_px;
  int count;
};

Accuracy MeasureAccuracy(const BlobExtractorConfig& cfg, int frames, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> z_mm(450.0, 750.0), tilt_deg(0.0, 45.0), angle(0.0, kPi),
      frac(0.0, 1.0);
  auto ex = MakeExtractor(cfg);
  double sg = 0.0, sb = 0.0;
  int n = 0;
  for (int f = 0; f < frames; ++f) {
    std::vector<Disc> discs;
    for (int i = 0; i < 6; ++i) {
      Disc d;
      d.u_px = 60.0 + 100.0 * i + frac(rng);
      d.v_px = 120.0 + 200.0 * (i % 2) + frac(rng);
      d.radius_px = 4.0 * 1000.0 / z_mm(rng);
      d.minor_ratio = std::cos(tilt_deg(rng) * kPi / 180.0);
      d.angle_rad = angle(rng);
      discs.push_back(d);
    }
    RenderOptions opt;
    opt.seed = seed + static_cast<std::uint32_t>(f);
    const auto img = RenderDiscs(discs, opt);
    BlobSet s;
    ex->ResetTracking();
    EXPECT_TRUE(ex->Extract(View(img, 640, 480), &s));
    EXPECT_EQ(s.count, 6);
    for (const Disc& d : discs) {
      const Blob* b = Nearest(s, d.u_px, d.v_px);
      if (b == nullptr) continue;
      sg += std::pow(b->u_grey_px - d.u_px, 2) + std::pow(b->v_grey_px - d.v_px, 2);
      sb += std::pow(b->u_px - d.u_px, 2) + std::pow(b->v_px - d.v_px, 2);
      ++n;
    }
  }
  return {std::sqrt(sg / n), std::sqrt(sb / n), n};
}

TEST(BlobExtractorTest, GreyWeightedCentroidMeetsTheRigAccuracyTargetOnBlurredNoisyDiscs) {
  constexpr double kGreyRmsPx = 0.02, kBinaryRmsPx = 0.12;
  // 80 seeded frames (480 blobs) by default, 200 with HPT_FULL_MONTE_CARLO=1.
  const int frames = hpt::testing::MonteCarloCount(80, 200);
  const Accuracy a = MeasureAccuracy(BlobExtractorConfig{}, frames, 4242);
  std::printf("local border mean estimator (default): %d blobs, grey-weighted RMS %.4f px, binary mean RMS %.4f px (2D)\n", a.count,
              a.grey_rms_px, a.binary_rms_px);
  EXPECT_EQ(a.count, 6 * frames);
  EXPECT_LE(a.grey_rms_px, kGreyRmsPx);
  EXPECT_LE(a.binary_rms_px, kBinaryRmsPx);
}

// The threshold estimator (w = g - T on the shape alone) loses the blur tail below T; its error
// is about 0.02 px, still well below the binary mean's.
TEST(BlobExtractorTest, ThresholdEstimatorIsWellBelowTheBinaryMeanError) {
  constexpr double kGreyRmsPx = 0.03;
  BlobExtractorConfig cfg;
  cfg.grey_background = GreyBackground::kThreshold;
  const Accuracy a = MeasureAccuracy(cfg, hpt::testing::MonteCarloCount(50, 100), 777);
  std::printf("threshold estimator: %d blobs, grey-weighted RMS %.4f px, binary mean RMS %.4f px\n", a.count,
              a.grey_rms_px, a.binary_rms_px);
  EXPECT_LE(a.grey_rms_px, kGreyRmsPx);
  EXPECT_LT(a.grey_rms_px, 0.5 * a.binary_rms_px);
}

TEST(BlobExtractorTest, NoiseSpecksGlintsAndScratchesAreRejected) {
  auto discs = SixDiscs();
  const auto clean = RenderDiscs(discs, RenderOptions{});
  auto img = clean;
  auto set = [&](int u, int v, std::uint8_t g) { img[static_cast<std::size_t>(v * 640 + u)] = g; };
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> ru(20, 619), rv(20, 459);
  // 300 single hot pixels.
  for (int i = 0; i < 300; ++i) set(ru(rng), rv(rng), 255);
  // Small glints: 3x3 saturated squares (fail the 5x5 cross).
  for (int k = 0; k < 10; ++k) {
    const int u = 30 + 55 * k, v = 400;
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) set(u + du, v + dv, 255);
  }
  // A 2 px wide scratch 200 px long (fails the cross).
  for (int u = 200; u < 400; ++u) {
    set(u, 60, 250);
    set(u, 61, 250);
  }
  // A 5x5 glint: passes the cross, fails min_area_px (20).
  for (int dv = -2; dv <= 2; ++dv)
    for (int du = -2; du <= 2; ++du) set(500 + du, 100 + dv, 255);
  auto ex = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  EXPECT_EQ(s.count, 6);
  EXPECT_GE(s.rejected_area, 1);
  EXPECT_GE(s.rejected_no_seed, 10);
  for (const Disc& d : discs) {
    const Blob* b = Nearest(s, d.u_px, d.v_px);
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(std::hypot(b->u_grey_px - d.u_px, b->v_grey_px - d.v_px), 0.0, 0.1);
  }
}

TEST(BlobExtractorTest, LargeBrightAreasAreRejectedAsTruncatedOrTooLarge) {
  // A saturated 150x100 reflection: larger than the 96 px propagation window.
  auto img = RenderDiscs(SixDiscs(), RenderOptions{});
  for (int v = 300; v < 400; ++v)
    for (int u = 400; u < 550; ++u) img[static_cast<std::size_t>(v * 640 + u)] = 255;
  auto ex = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  EXPECT_EQ(s.count, 6);
  EXPECT_EQ(s.rejected_too_large, 1);
}

TEST(BlobExtractorTest, RowMaskHidesTheMaskedRows) {
  std::vector<Disc> discs = {{100.2, 30.4, 6.0}, {200.5, 240.3, 6.0}, {300.7, 450.6, 6.0}};
  const auto img = RenderDiscs(discs, RenderOptions{});
  BlobExtractorConfig cfg;
  cfg.mask_row_low_px = 50;
  cfg.mask_row_high_px = 50;  // rows 430..479 off
  auto ex = MakeExtractor(cfg);
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 1);
  EXPECT_NEAR(s.blobs[0].u_px, 200.5, 0.2);
  // A disc cut by the mask edge is rejected, not measured with a biased centroid.
  cfg.mask_row_low_px = 28;
  auto ex2 = MakeExtractor(cfg);
  ASSERT_TRUE(ex2->Extract(View(img, 640, 480), &s));
  EXPECT_EQ(s.count, 1);
  EXPECT_GE(s.rejected_truncated + s.rejected_no_seed, 1);
}

TEST(BlobExtractorTest, InversionFindsDarkDiscsOnABrightBackground) {
  const auto discs = SixDiscs();
  RenderOptions opt;
  opt.noise_dn = 0.0;
  auto img = RenderDiscs(discs, opt);
  for (auto& g : img) g = static_cast<std::uint8_t>(255 - g);
  auto plain = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(plain->Extract(View(img, 640, 480), &s));
  EXPECT_EQ(s.count, 0);  // the bright background reaches the image border: truncated
  BlobExtractorConfig cfg;
  cfg.invert = true;
  auto ex = MakeExtractor(cfg);
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 6);
  for (const Disc& d : discs) {
    const Blob* b = Nearest(s, d.u_px, d.v_px);
    EXPECT_NEAR(b->u_grey_px, d.u_px, 0.01);
    EXPECT_NEAR(b->v_grey_px, d.v_px, 0.01);
  }
}

TEST(BlobExtractorTest, NineByNineCrossRejectsThinShapesTheFiveByFiveAccepts) {
  // A disc tilted to a 3.5 px minor semi-axis: the 9x9 cross (+-4 px) cannot fit, the 5x5 can.
  Disc d{320.2, 240.3, 8.0, 3.5 / 8.0, 0.0};
  const auto img = RenderDiscs({d, {100.4, 100.6, 8.0}}, RenderOptions{});
  BlobExtractorConfig cfg;
  cfg.cross = CrossTemplate::k9x9;
  auto ex9 = MakeExtractor(cfg);
  BlobSet s;
  ASSERT_TRUE(ex9->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 1);
  EXPECT_NEAR(s.blobs[0].u_px, 100.4, 0.1);
  EXPECT_EQ(s.rejected_no_seed, 1);
  auto ex5 = MakeExtractor();
  ASSERT_TRUE(ex5->Extract(View(img, 640, 480), &s));
  EXPECT_EQ(s.count, 2);
}

TEST(BlobExtractorTest, TrackingFindsMovedBlobsInTheirWindows) {
  auto ex = MakeExtractor();
  BlobSet s;
  for (int f = 0; f < 4; ++f) {
    const double du = 3.0 * f, dv = -2.0 * f;  // 3.6 px per image
    RenderOptions opt;
    opt.seed = static_cast<std::uint32_t>(10 + f);
    const auto img = RenderDiscs(SixDiscs(du, dv), opt);
    ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
    ASSERT_EQ(s.count, 6) << "image " << f;
    EXPECT_EQ(s.tracking, f > 0);
    EXPECT_FALSE(s.fell_back);
    for (const Disc& d : SixDiscs(du, dv)) {
      const Blob* b = Nearest(s, d.u_px, d.v_px);
      EXPECT_NEAR(b->u_grey_px, d.u_px, 0.05);
      EXPECT_NEAR(b->v_grey_px, d.v_px, 0.05);
      EXPECT_EQ(b->tracked, f > 0);
    }
  }
}

TEST(BlobExtractorTest, FastMotionIsPredictedAfterOneFallback) {
  // 25 px per image outruns the windows (12 px margin + half the blob): the first moved image
  // falls back to a full search, which pairs the blobs with the previous ones; from then on the
  // constant-velocity prediction keeps them in their windows.
  auto ex = MakeExtractor();
  BlobSet s;
  for (int f = 0; f < 5; ++f) {
    RenderOptions opt;
    opt.seed = static_cast<std::uint32_t>(30 + f);
    ASSERT_TRUE(ex->Extract(View(RenderDiscs(SixDiscs(25.0 * f, 0.0), opt), 640, 480), &s));
    ASSERT_EQ(s.count, 6) << "image " << f;
    EXPECT_EQ(s.fell_back, f == 1) << "image " << f;
    EXPECT_EQ(s.tracking, f >= 2) << "image " << f;
  }
  // Without prediction every moved image falls back.
  BlobExtractorConfig cfg;
  cfg.predict_velocity = false;
  auto plain = MakeExtractor(cfg);
  for (int f = 0; f < 4; ++f) {
    ASSERT_TRUE(plain->Extract(View(RenderDiscs(SixDiscs(25.0 * f, 0.0), RenderOptions{}), 640, 480), &s));
    EXPECT_EQ(s.fell_back, f >= 1) << "image " << f;
  }
}

TEST(BlobExtractorTest, TrackingFallsBackToAFullSearchWhenABlobIsMissingFromItsWindow) {
  auto ex = MakeExtractor();
  BlobSet s;
  auto discs = SixDiscs();
  ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, RenderOptions{}), 640, 480), &s));
  ASSERT_EQ(s.count, 6);
  discs[2].u_px = 550.3;  // jumps far outside its window
  discs[2].v_px = 420.8;
  ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, RenderOptions{}), 640, 480), &s));
  EXPECT_TRUE(s.fell_back);
  EXPECT_FALSE(s.tracking);
  ASSERT_EQ(s.count, 6);
  EXPECT_NEAR(Nearest(s, 550.3, 420.8)->u_grey_px, 550.3, 0.05);
  // With one source hidden, the five left are searched in full every image (a returning source
  // must be found), and tracking resumes once all six are back.
  discs.pop_back();
  ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, RenderOptions{}), 640, 480), &s));
  EXPECT_EQ(s.count, 5);
  ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, RenderOptions{}), 640, 480), &s));
  EXPECT_FALSE(s.tracking);
  EXPECT_EQ(s.count, 5);
}

// Tracking is sticky without a schedule: a glint that appears in an occluded source's window
// while the source is hidden keeps the window (six blobs, so no fallback), and the source, back
// in view outside it, is never found again. A full search every full_search_period-th image
// finds it within that many images; with the period 0 it stays lost.
TEST(BlobExtractorTest, AScheduledFullSearchFindsASourceWhoseWindowAGlintTook) {
  auto run = [](int period, int* found_at) {
    BlobExtractorConfig cfg;
    cfg.full_search_period = period;
    auto ex = MakeExtractor(cfg);
    BlobSet s;
    auto discs = SixDiscs();
    *found_at = -1;
    for (int f = 0; f < 40; ++f) {
      auto shown = discs;
      if (f >= 3) shown[2] = Disc{shown[2].u_px + 4.0, shown[2].v_px + 3.0, 6.0};  // the glint
      if (f >= 5) shown.push_back(Disc{560.4, 400.6, 7.0});  // the source, back elsewhere
      RenderOptions opt;
      opt.seed = static_cast<std::uint32_t>(200 + f);
      EXPECT_TRUE(ex->Extract(View(RenderDiscs(shown, opt), 640, 480), &s));
      if (f >= 5 && *found_at < 0) {
        const Blob* b = Nearest(s, 560.4, 400.6);
        if (b != nullptr && std::hypot(b->u_grey_px - 560.4, b->v_grey_px - 400.6) < 0.1) {
          *found_at = f;
          EXPECT_TRUE(s.scheduled_full) << "image " << f;
          EXPECT_EQ(s.count, 7);
        }
      }
    }
  };
  int found_at = 0;
  run(0, &found_at);
  EXPECT_EQ(found_at, -1) << "without a schedule the glint keeps the window";
  run(8, &found_at);
  EXPECT_GE(found_at, 5);
  EXPECT_LE(found_at, 5 + 8);
  BlobExtractorConfig bad;
  bad.full_search_period = -1;
  const auto st = bad.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().ToString().find("full_search_period"), std::string::npos);
}

TEST(BlobExtractorTest, ARequestedFullSearchFindsASourceWhoseWindowAGlintTookAtOnce) {
  BlobExtractorConfig cfg;
  cfg.full_search_period = 0;  // no schedule: only the request ends the tracking
  auto ex = MakeExtractor(cfg);
  BlobSet s;
  const auto discs = SixDiscs();
  for (int f = 0; f < 8; ++f) {
    auto shown = discs;
    if (f >= 3) shown[2] = Disc{shown[2].u_px + 4.0, shown[2].v_px + 3.0, 6.0};  // the glint
    if (f >= 5) shown.push_back(Disc{560.4, 400.6, 7.0});                       // the source, elsewhere
    RenderOptions opt;
    opt.seed = static_cast<std::uint32_t>(300 + f);
    if (f == 6) ex->RequestFullSearch();  // a later stage found the triangle wrong in image 5
    ASSERT_TRUE(ex->Extract(View(RenderDiscs(shown, opt), 640, 480), &s));
    const Blob* b = Nearest(s, 560.4, 400.6);
    const bool found = b != nullptr && std::hypot(b->u_grey_px - 560.4, b->v_grey_px - 400.6) < 0.1;
    if (f == 5) {
      EXPECT_TRUE(s.tracking);
      EXPECT_FALSE(found) << "the glint holds the window";
    }
    if (f == 6) {
      EXPECT_TRUE(s.requested_full);
      EXPECT_FALSE(s.tracking);
      EXPECT_TRUE(found);
      EXPECT_EQ(s.count, 7);
    }
  }
}

TEST(BlobExtractorTest, MoreThanSixteenShapesFlagOverflow) {
  std::vector<Disc> discs;
  for (int i = 0; i < 20; ++i) discs.push_back({40.0 + 60.0 * (i % 10), 100.0 + 200.0 * (i / 10), 6.0});
  auto ex = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, RenderOptions{}), 640, 480), &s));
  EXPECT_EQ(s.count, kMaxBlobs);
  EXPECT_TRUE(s.overflow);
  // Sixteen fit.
  discs.resize(16);
  ASSERT_TRUE(ex->Extract(View(RenderDiscs(discs, RenderOptions{}), 640, 480), &s));
  EXPECT_EQ(s.count, 16);
  EXPECT_FALSE(s.overflow);
}

TEST(BlobExtractorTest, WrongImageSizeIsAClearError) {
  const std::vector<std::uint8_t> img(320 * 240, 0);
  auto ex = MakeExtractor();
  BlobSet s;
  s.count = 3;
  const Status st = ex->Extract(View(img, 320, 240), &s);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(st.error().message.find("320x240"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("640x480"), std::string::npos) << st.error().message;
  EXPECT_EQ(s.count, 0);
}

TEST(BlobExtractorTest, EmptyImageAndShortStrideAreClearErrors) {
  auto ex = MakeExtractor();
  BlobSet s;
  Status st = ex->Extract(ImageView{}, &s);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("null"), std::string::npos) << st.error().message;
  const std::vector<std::uint8_t> img(640 * 480, 0);
  st = ex->Extract(ImageView{img.data(), 0, 0, 0}, &s);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("empty"), std::string::npos) << st.error().message;
  st = ex->Extract(ImageView{img.data(), 640, 480, 600}, &s);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("stride_bytes 600"), std::string::npos) << st.error().message;
}

TEST(BlobExtractorTest, PaddedRowsAreReadThroughTheStride) {
  const auto discs = SixDiscs();
  const auto img = RenderDiscs(discs, RenderOptions{});
  constexpr int kStride = 704;
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(kStride) * 480, 255);  // bright padding
  for (int v = 0; v < 480; ++v)
    std::copy_n(img.begin() + v * 640, 640, padded.begin() + v * kStride);
  auto ex = MakeExtractor();
  BlobSet s;
  ASSERT_TRUE(ex->Extract(ImageView{padded.data(), 640, 480, kStride}, &s));
  EXPECT_EQ(s.count, 6);
}

TEST(BlobExtractorTest, SxgaImagesWithLargerDiscsAreMeasured) {
  // 1280x1024 with a_u = 2000 px: radii 10.6-17.8 px.
  std::vector<Disc> discs = {{200.3, 400.7, 12.0}, {300.1, 380.2, 13.0, 0.8, 0.5}, {294.8, 480.4, 17.0, 0.75, 2.0},
                             {700.6, 400.9, 12.0}, {800.4, 380.1, 13.0, 0.8, 0.5}, {794.2, 480.6, 17.0, 0.75, 2.0}};
  RenderOptions opt;
  opt.width_px = 1280;
  opt.height_px = 1024;
  opt.blur_px = 1.6;
  const auto img = RenderDiscs(discs, opt);
  BlobExtractorConfig cfg;
  cfg.width_px = 1280;
  cfg.height_px = 1024;
  cfg.cross = CrossTemplate::k9x9;
  auto ex = MakeExtractor(cfg);
  BlobSet s;
  ASSERT_TRUE(ex->Extract(View(img, 1280, 1024), &s));
  ASSERT_EQ(s.count, 6);
  for (const Disc& d : discs) {
    const Blob* b = Nearest(s, d.u_px, d.v_px);
    EXPECT_NEAR(b->u_grey_px, d.u_px, 0.02);
    EXPECT_NEAR(b->v_grey_px, d.v_px, 0.02);
  }
}

// The shared frames rendered independently of the project (data/psvs_frames): six blobs each,
// near the projected source centres of truth.csv (which differ from the imaged discs' centroids
// by the tilt bias, about 0.01-0.02 px).
TEST(BlobExtractorTest, SharedIndependentFramesGiveSixBlobsNearTheProjectedCentres) {
  constexpr double kRmsTolPx = 0.1, kMaxTolPx = 0.3;
  const auto dir = hpt::testing::FixtureDir() / "psvs_frames";
  std::ifstream truth(dir / "truth.csv");
  ASSERT_TRUE(truth.good()) << (dir / "truth.csv");
  std::string line;
  std::getline(truth, line);  // header
  auto ex = MakeExtractor();
  double s2 = 0.0, s2_binary = 0.0, max_err = 0.0;
  int n = 0, frames = 0;
  while (std::getline(truth, line)) {
    std::stringstream ss(line);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    ASSERT_EQ(cells.size(), 29u) << line;
    const cv::Mat img = cv::imread((dir / cells[1]).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << cells[1];
    ASSERT_TRUE(img.isContinuous());
    BlobSet s;
    ex->ResetTracking();
    ASSERT_TRUE(ex->Extract(ImageView{img.data, img.cols, img.rows, static_cast<int>(img.step)}, &s));
    EXPECT_EQ(s.count, 6) << cells[1];
    for (int k = 0; k < 6; ++k) {
      const double u = std::stod(cells[static_cast<std::size_t>(17 + 2 * k)]);
      const double v = std::stod(cells[static_cast<std::size_t>(18 + 2 * k)]);
      const Blob* b = Nearest(s, u, v);
      ASSERT_NE(b, nullptr);
      const double e = std::hypot(b->u_grey_px - u, b->v_grey_px - v);
      s2 += e * e;
      s2_binary += std::pow(std::hypot(b->u_px - u, b->v_px - v), 2);
      max_err = std::max(max_err, e);
      ++n;
    }
    ++frames;
  }
  EXPECT_EQ(frames, 24);
  const double rms = std::sqrt(s2 / n);
  std::printf("shared frames: %d centroids, grey-weighted RMS %.4f px (max %.4f), binary mean RMS %.4f px\n", n, rms,
              max_err, std::sqrt(s2_binary / n));
  EXPECT_LE(rms, kRmsTolPx);
  EXPECT_LE(max_err, kMaxTolPx);
}

}  // namespace
}  // namespace hpt::blob_extractor

namespace hpt::blob_extractor {
namespace {

// A shape wider than half the propagation window but inside it is accepted wherever the row scan
// first meets it: the window test is the shape's extent, not its distance from the first pixel
// met (which, at the shape's left edge, made a 50 px shape in a 96 px window depend on the scan
// phase). A shape wider than the window is rejected as too large at every phase.
TEST(BlobExtractorTest, TheWindowBoundsTheShapesExtentWhereverTheScanMeetsIt) {
  BlobExtractorConfig cfg;
  cfg.window_px = 64;
  cfg.max_area_px = 64 * 64;
  cfg.tracking = false;
  auto ex = MakeExtractor(cfg);
  RenderOptions opt;
  opt.noise_dn = 0.0;
  for (int phase = 0; phase < 5; ++phase) {
    // Radius 24 px: 49-50 px wide, more than half of 64.
    const Disc fits{320.3 + 0.2 * phase, 200.0 + phase, 24.0};
    const auto img = RenderDiscs({fits}, opt);
    BlobSet s;
    ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
    ASSERT_EQ(s.count, 1) << "phase " << phase << ": too large " << s.rejected_too_large << ", truncated "
                          << s.rejected_truncated;
    EXPECT_NEAR(s.blobs[0].u_grey_px, fits.u_px, 0.05);
    EXPECT_NEAR(s.blobs[0].v_grey_px, fits.v_px, 0.05);
    // Radius 34 px: about 69 px wide, more than the window.
    const Disc too_wide{320.3, 200.0 + phase, 34.0};
    const auto big = RenderDiscs({too_wide}, opt);
    ASSERT_TRUE(ex->Extract(View(big, 640, 480), &s));
    EXPECT_EQ(s.count, 0) << "phase " << phase;
    EXPECT_EQ(s.rejected_too_large, 1) << "phase " << phase;
  }
}

TEST(BlobExtractorTest, TheDiscTestFlagsMergedShapesAndBorderBlobsButNotTiltedDiscs) {
  auto ex = MakeExtractor();
  BlobSet s;
  // Tilted discs (ellipses) of several sizes and orientations, with noise: discs.
  RenderOptions opt;
  std::vector<Disc> discs;
  for (int i = 0; i < 12; ++i) {
    discs.push_back(Disc{60.0 + 90.0 * (i % 6) + 0.37 * i, 120.0 + 200.0 * (i / 6) + 0.21 * i, 5.5 + 0.3 * i,
                         1.0 - 0.05 * i, 0.4 * i});
  }
  auto img = RenderDiscs(discs, opt);
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 12);
  for (int i = 0; i < s.count; ++i) {
    const Blob& b = s.blobs[static_cast<std::size_t>(i)];
    EXPECT_FALSE(b.not_disc) << "disc " << i << ": area ratio " << b.ellipse_area_ratio << ", extent "
                             << b.ellipse_extent << ", skew " << b.grey_skew;
    EXPECT_FALSE(b.touches_border) << "disc " << i;
    EXPECT_NEAR(b.ellipse_area_ratio, 1.0, 0.03) << "disc " << i;
  }
  // A disc with a small bright spot touching its edge (a glint): one shape, not a disc.
  img = RenderDiscs({{300.3, 200.6, 7.0}, {309.0, 200.6, 2.0, 1.0, 0.0, 230.0}}, opt);
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 1);
  EXPECT_TRUE(s.blobs[0].not_disc) << "extent " << s.blobs[0].ellipse_extent << ", skew " << s.blobs[0].grey_skew;
  // A disc whose edge is half a pixel from the right border: flagged, and its centroid is the
  // threshold-weighted one over its own pixels (within 0.05 px of the centre).
  const double u = 639.0 - 0.5 - 6.0;
  img = RenderDiscs({{u, 240.3, 6.0}}, opt);
  ASSERT_TRUE(ex->Extract(View(img, 640, 480), &s));
  ASSERT_EQ(s.count, 1);
  EXPECT_TRUE(s.blobs[0].touches_border);
  EXPECT_FALSE(s.blobs[0].not_disc);
  EXPECT_NEAR(s.blobs[0].u_grey_px, u, 0.05);
  EXPECT_NEAR(s.blobs[0].v_grey_px, 240.3, 0.05);
}

}  // namespace
}  // namespace hpt::blob_extractor
