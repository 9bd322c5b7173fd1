// The seam's geometry on the paper's two experiments (section 6), sampled as the live demo
// teaches them (a vector every 7 mm, the operator dwelling at each corner) with independent
// noise: the trapezium's four sides and corners and the arc's radius against the script's truth,
// and the propagated sigmas against the errors of a seeded Monte Carlo.
#include "hpt/seam/seam.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hpt/testing/env.h"

namespace hpt::seam {
namespace {

using Eigen::Vector3d;
using Kind = Primitive::Kind;

constexpr double kSpacingMm = 7.0;
// Per axis: the live demo's taught tip errors (MAE 0.015 / 0.035 / 0.015 mm in x / y / z) as
// one isotropic standard deviation.
constexpr double kNoiseMm = 0.03;

// Points every kSpacingMm from a to b (a included, b not), plus `dwell` extra samples at a.
void AddSide(const Vector3d& a, const Vector3d& b, int dwell, std::vector<Vector3d>* out) {
  for (int i = 0; i < dwell; ++i) out->push_back(a);
  const double len = (b - a).norm();
  const int n = static_cast<int>(std::ceil(len / kSpacingMm));
  for (int i = 0; i < n; ++i) out->push_back(a + (b - a) * (static_cast<double>(i) / n));
}

// The script's trapezium (b1 = 451, b2 = 361, h = 45 mm, in z = 448 mm), from its -x base corner
// around and back, with 3 samples of dwell at each corner.
std::vector<Vector3d> Trapezium(std::vector<Vector3d>* corners) {
  const double z = 448.0;
  *corners = {{-225.5, 1300.0, z}, {225.5, 1300.0, z}, {180.5, 1345.0, z}, {-180.5, 1345.0, z}};
  std::vector<Vector3d> p;
  for (int i = 0; i < 4; ++i) AddSide((*corners)[static_cast<std::size_t>(i)], (*corners)[static_cast<std::size_t>((i + 1) % 4)], 3, &p);
  for (int i = 0; i < 3; ++i) p.push_back(corners->front());
  return p;
}

// The script's arc: centre (147.5, 1378.5, 448) mm, radius 246 mm, base angle +50 to -50 deg.
std::vector<Vector3d> ArcPoints(double radius_mm = 246.0) {
  const Vector3d c(147.5, 1378.5, 448.0);
  const double a0 = 50.0 * std::numbers::pi / 180.0, a1 = -50.0 * std::numbers::pi / 180.0;
  const int n = static_cast<int>(std::ceil(radius_mm * std::abs(a1 - a0) / kSpacingMm));
  std::vector<Vector3d> p;
  for (int i = 0; i <= n; ++i) {
    const double a = a0 + (a1 - a0) * i / n;
    p.push_back(c + radius_mm * Vector3d(std::cos(a), std::sin(a), 0.0));
  }
  return p;
}

std::vector<Vector3d> Noisy(std::vector<Vector3d> p, std::mt19937* rng, double sigma = kNoiseMm) {
  std::normal_distribution<double> n(0.0, sigma);
  for (Vector3d& q : p) q += Vector3d(n(*rng), n(*rng), n(*rng));
  return p;
}

TEST(SeamTest, TheTrapeziumIsFourSidesWhoseLengthsAndCornersMeetTheTargets) {
  std::vector<Vector3d> truth;
  std::mt19937 rng(11);
  const auto points = Noisy(Trapezium(&truth), &rng);
  auto seam = FitSeam(points);
  ASSERT_TRUE(seam.has_value()) << seam.error().message;
  ASSERT_EQ(seam->primitives.size(), 4u);
  EXPECT_TRUE(seam->closed);
  ASSERT_EQ(seam->corners.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const Primitive& side = seam->primitives[i];
    EXPECT_EQ(side.kind, Kind::kLine) << "side " << i;
    const double true_len = (truth[(i + 1) % 4] - truth[i]).norm();
    EXPECT_NEAR(side.length_mm, true_len, 0.1) << "side " << i;  // the target: 0.1 mm
    EXPECT_GT(side.length_sigma_mm, 0.0);
    EXPECT_LE(side.max_deviation_mm, 0.3);
    // Corner i ends side i: it is the true vertex i + 1.
    const Corner& k = seam->corners[i];
    EXPECT_EQ(k.before, static_cast<int>(i));
    EXPECT_LT((k.position_mm - truth[(i + 1) % 4]).norm(), 0.3) << "corner " << i;  // the target: 0.3 mm
    // The long base's corners turn by 135 deg, the short base's by 45 deg.
    EXPECT_NEAR(k.turn_deg, i == 0 || i == 3 ? 135.0 : 45.0, 1.0) << "corner " << i;
  }
  // The estimated point sigma is the noise's.
  EXPECT_NEAR(seam->point_sigma_mm, kNoiseMm, 0.006);
}

TEST(SeamTest, CornersBetweenTwoTaughtPointsLeaveNoSliverBehind) {
  // Without a dwell at the vertices, vectors every 7 mm from 3.5 mm past the first vertex: no
  // point lies at a vertex, so no single point can end one side and start the next within the
  // tolerance. The split first keeps the points around such a corner as a short piece of their
  // own (a false corner beside the true one); the two sides share them out.
  std::vector<Vector3d> truth;
  Trapezium(&truth);
  std::vector<double> starts{0.0};
  for (int i = 0; i < 4; ++i) starts.push_back(starts.back() + (truth[static_cast<std::size_t>((i + 1) % 4)] - truth[static_cast<std::size_t>(i)]).norm());
  const auto at = [&](double s) {
    int i = 0;
    while (i < 3 && s > starts[static_cast<std::size_t>(i) + 1]) ++i;
    const Vector3d a = truth[static_cast<std::size_t>(i)], b = truth[static_cast<std::size_t>((i + 1) % 4)];
    return Vector3d(a + (b - a) * ((s - starts[static_cast<std::size_t>(i)]) / (b - a).norm()));
  };
  int four = 0;
  const int trials = 20;
  for (int trial = 0; trial < trials; ++trial) {
    std::mt19937 rng(static_cast<std::uint32_t>(300 + trial));
    std::vector<Vector3d> clean;
    const double offset = 1.0 + 0.25 * trial;  // where the samples fall against the vertices
    for (double s = offset; s < starts.back(); s += kSpacingMm) clean.push_back(at(s));
    auto seam = FitSeam(Noisy(clean, &rng));
    ASSERT_TRUE(seam.has_value());
    if (seam->primitives.size() != 4) continue;
    ++four;
    for (std::size_t k = 0; k + 1 < seam->corners.size(); ++k) {
      EXPECT_LT((seam->corners[k].position_mm - truth[(k + 1) % 4]).norm(), 0.3) << "trial " << trial << " corner " << k;
    }
  }
  EXPECT_EQ(four, trials);
}

TEST(SeamTest, TheArcIsOnePrimitiveWhoseRadiusMeetsTheTarget) {
  std::mt19937 rng(12);
  const auto points = Noisy(ArcPoints(), &rng);
  auto seam = FitSeam(points);
  ASSERT_TRUE(seam.has_value()) << seam.error().message;
  ASSERT_EQ(seam->primitives.size(), 1u);
  EXPECT_FALSE(seam->closed);
  EXPECT_TRUE(seam->corners.empty());
  const Primitive& arc = seam->primitives.front();
  ASSERT_EQ(arc.kind, Kind::kArc);
  EXPECT_NEAR(arc.arc.radius_mm, 246.0, 0.1);  // the target: 0.1 mm
  EXPECT_LT((arc.arc.centre_mm - Vector3d(147.5, 1378.5, 448.0)).norm(), 0.3);
  EXPECT_NEAR(arc.arc.sweep_deg, 100.0, 0.2);
  EXPECT_NEAR(std::abs(arc.arc.normal.z()), 1.0, 1e-4);
  EXPECT_NEAR(arc.length_mm, 246.0 * 100.0 * std::numbers::pi / 180.0, 0.5);
  EXPECT_GT(arc.radius_sigma_mm, 0.0);
}

TEST(SeamTest, PropagatedSigmasMatchTheMonteCarloSpreadOfSidesCornersAndRadius) {
  const int trials = testing::MonteCarloCount(40, 400);
  std::mt19937 rng(2005);
  std::vector<Vector3d> truth;
  const auto clean_trapezium = Trapezium(&truth);
  const auto clean_arc = ArcPoints();
  double z2_len = 0.0, z2_corner = 0.0, z2_radius = 0.0;
  double max_len = 0.0, max_corner = 0.0, max_radius = 0.0, sigma_len = 0.0, sigma_radius = 0.0;
  int in_len = 0, in_corner = 0, in_radius = 0;
  int n_len = 0, n_corner = 0, n_radius = 0;
  for (int t = 0; t < trials; ++t) {
    auto trap = FitSeam(Noisy(clean_trapezium, &rng), SeamConfig{.point_sigma_mm = kNoiseMm, .shared_sigma_mm = 0.0});
    ASSERT_TRUE(trap.has_value());
    ASSERT_EQ(trap->primitives.size(), 4u) << "trial " << t;
    for (std::size_t i = 0; i < 4; ++i) {
      const Primitive& side = trap->primitives[i];
      const double e = side.length_mm - (truth[(i + 1) % 4] - truth[i]).norm();
      z2_len += e * e / (side.length_sigma_mm * side.length_sigma_mm);
      max_len = std::max(max_len, std::abs(e));
      in_len += std::abs(e) <= 0.1 ? 1 : 0;
      sigma_len += side.length_sigma_mm;
      ++n_len;
      const Corner& k = trap->corners[i];
      const Vector3d ek = k.position_mm - truth[(i + 1) % 4];
      max_corner = std::max(max_corner, ek.norm());
      in_corner += ek.norm() <= 0.3 ? 1 : 0;
      for (int a = 0; a < 3; ++a) {
        z2_corner += ek(a) * ek(a) / k.position_cov_mm2(a, a);
        ++n_corner;
      }
    }
    auto arc = FitSeam(Noisy(clean_arc, &rng), SeamConfig{.point_sigma_mm = kNoiseMm, .shared_sigma_mm = 0.0});
    ASSERT_TRUE(arc.has_value());
    ASSERT_EQ(arc->primitives.size(), 1u) << "trial " << t;
    const double er = arc->primitives[0].arc.radius_mm - 246.0;
    z2_radius += er * er / (arc->primitives[0].radius_sigma_mm * arc->primitives[0].radius_sigma_mm);
    max_radius = std::max(max_radius, std::abs(er));
    in_radius += std::abs(er) <= 0.1 ? 1 : 0;
    sigma_radius += arc->primitives[0].radius_sigma_mm;
    ++n_radius;
  }
  // error / sigma has unit RMS when the sigmas are honest; the band allows the sampling spread
  // of the quick count.
  const double rms_len = std::sqrt(z2_len / n_len), rms_corner = std::sqrt(z2_corner / n_corner),
               rms_radius = std::sqrt(z2_radius / n_radius);
  std::printf("error/sigma RMS over %d trials: side length %.3f, corner %.3f, radius %.3f\n", trials, rms_len,
              rms_corner, rms_radius);
  std::printf("largest errors: side length %.4f mm (mean sigma %.4f), corner %.4f mm, radius %.4f mm (mean sigma %.4f)\n",
              max_len, sigma_len / n_len, max_corner, max_radius, sigma_radius / n_radius);
  // The targets (sides within 0.1 mm, corners within 0.3 mm, the radius within 0.1 mm) hold in
  // at least 99 % of the trials: at this noise the sides' and the radius's 0.1 mm is 3.3 to 3.7
  // of their sigmas.
  std::printf("within the targets: side lengths %d/%d, corners %d/%d, radius %d/%d\n", in_len, n_len, in_corner,
              n_len, in_radius, n_radius);
  EXPECT_GE(in_len, 0.99 * n_len);
  EXPECT_EQ(in_corner, n_len);
  EXPECT_GE(in_radius, 0.99 * n_radius);
  EXPECT_GT(rms_len, 0.8);
  EXPECT_LT(rms_len, 1.25);
  EXPECT_GT(rms_corner, 0.8);
  EXPECT_LT(rms_corner, 1.25);
  EXPECT_GT(rms_radius, 0.75);
  EXPECT_LT(rms_radius, 1.3);
}

TEST(SeamTest, WithAnOffsetEachSideSharesTheSigmasStillMatchTheSpreadOfSidesAndCorners) {
  // As lockstep's taught tip paths show: besides independent noise, each side's points share an
  // offset (a vision bias while the operator moves along it), which the fit cannot see in its
  // residuals and which moves the neighbours' corners.
  const int trials = testing::MonteCarloCount(60, 400);
  std::mt19937 rng(2006);
  std::normal_distribution<double> offset(0.0, 0.03);
  std::vector<Vector3d> corners;
  (void)Trapezium(&corners);
  const SeamConfig config{.point_sigma_mm = kNoiseMm, .shared_sigma_mm = 0.03};
  double z2_len = 0.0, z2_corner = 0.0, z2_len_independent = 0.0;
  int n_len = 0, n_corner = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vector3d> p;
    for (std::size_t i = 0; i < 4; ++i) {
      std::vector<Vector3d> side;
      AddSide(corners[i], corners[(i + 1) % 4], 3, &side);
      const Vector3d o(offset(rng), offset(rng), offset(rng));
      for (const Vector3d& q : side) p.push_back(q + o);
    }
    p.push_back(corners.front());
    p = Noisy(p, &rng);
    auto seam = FitSeam(p, config);
    ASSERT_TRUE(seam.has_value());
    ASSERT_EQ(seam->primitives.size(), 4u) << "trial " << t;
    SeamConfig independent = config;
    independent.shared_sigma_mm = 0.0;
    auto naive = FitSeam(p, independent);
    ASSERT_TRUE(naive.has_value());
    for (std::size_t i = 0; i < 4; ++i) {
      const double e = seam->primitives[i].length_mm - (corners[(i + 1) % 4] - corners[i]).norm();
      z2_len += e * e / (seam->primitives[i].length_sigma_mm * seam->primitives[i].length_sigma_mm);
      z2_len_independent += e * e / (naive->primitives[i].length_sigma_mm * naive->primitives[i].length_sigma_mm);
      ++n_len;
      const Vector3d ek = seam->corners[i].position_mm - corners[(i + 1) % 4];
      for (int a = 0; a < 3; ++a) {
        z2_corner += ek(a) * ek(a) / seam->corners[i].position_cov_mm2(a, a);
        ++n_corner;
      }
    }
  }
  const double rms_len = std::sqrt(z2_len / n_len), rms_corner = std::sqrt(z2_corner / n_corner);
  const double rms_naive = std::sqrt(z2_len_independent / n_len);
  std::printf("error/sigma RMS over %d trials with shared offsets: side length %.3f (as if independent %.3f), corner %.3f\n",
              trials, rms_len, rms_naive, rms_corner);
  EXPECT_GT(rms_len, 0.8);
  EXPECT_LT(rms_len, 1.25);
  EXPECT_GT(rms_corner, 0.8);
  EXPECT_LT(rms_corner, 1.25);
  EXPECT_GT(rms_naive, 1.8);  // the independent model is overconfident here
}

TEST(SeamTest, ATrapeziumTaughtFromMidSideClosesInsideItsLongSideWithFourCorners) {
  // As the live demo teaches it: from the middle of b1 toward +x, round, and back to the
  // middle; the last vector falls short of the first (the recorder samples at its own rate).
  std::vector<Vector3d> corners;
  (void)Trapezium(&corners);
  const Vector3d mid = 0.5 * (corners[0] + corners[1]);
  std::vector<Vector3d> p;
  AddSide(mid, corners[1], 0, &p);
  for (int i = 1; i < 4; ++i) AddSide(corners[static_cast<std::size_t>(i)], corners[static_cast<std::size_t>((i + 1) % 4)], 0, &p);
  AddSide(corners[0], mid - Vector3d(3.0, 0.0, 0.0), 0, &p);
  p.push_back(mid - Vector3d(3.0, 0.0, 0.0));
  std::mt19937 rng(21);
  auto seam = FitSeam(Noisy(p, &rng));
  ASSERT_TRUE(seam.has_value()) << seam.error().message;
  EXPECT_TRUE(seam->closed);
  EXPECT_TRUE(seam->closes_inside_line);
  EXPECT_FALSE(seam->HasClosingCorner());
  ASSERT_EQ(seam->primitives.size(), 5u);
  ASSERT_EQ(seam->corners.size(), 4u);  // the trapezium's four, none at the start
  const Line& first = seam->primitives.front().line;
  const Line& last = seam->primitives.back().line;
  EXPECT_EQ(first.direction, last.direction);  // one line
  EXPECT_EQ(first.point_mm, last.point_mm);
  // The corners in the order of travel: (225.5, 1300), (180.5, 1345), (-180.5, 1345), (-225.5, 1300).
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_LT((seam->corners[k].position_mm - corners[(k + 1) % 4]).norm(), 0.3) << "corner " << k;
    EXPECT_GT(seam->corners[k].turn_deg, 40.0) << "corner " << k;
  }
  EXPECT_NEAR(seam->closing_line_length_mm, 451.0, 0.1);
  EXPECT_GT(seam->closing_line_length_sigma_mm, 0.0);
  EXPECT_LT(seam->closing_line_length_sigma_mm, 0.1);
  // The parts' lengths: from the first point to the first corner, from the last corner to the
  // last point.
  EXPECT_NEAR(seam->primitives.front().length_mm, 225.5, 0.2);
  EXPECT_NEAR(seam->primitives.back().length_mm, 222.5, 0.2);
}

TEST(SeamTest, ASeamClosingAtACornerKeepsItsClosingCorner) {
  // Two lines that do not continue each other at the start: an L closed by its hypotenuse.
  std::vector<Vector3d> p;
  AddSide({0, 0, 0}, {200, 0, 0}, 0, &p);
  AddSide({200, 0, 0}, {200, 150, 0}, 0, &p);
  AddSide({200, 150, 0}, {0, 0, 0}, 0, &p);
  p.push_back({0, 0, 0});
  std::mt19937 rng(22);
  auto seam = FitSeam(Noisy(p, &rng));
  ASSERT_TRUE(seam.has_value()) << seam.error().message;
  EXPECT_TRUE(seam->closed);
  EXPECT_FALSE(seam->closes_inside_line);
  EXPECT_TRUE(seam->HasClosingCorner());
  ASSERT_EQ(seam->primitives.size(), 3u);
  ASSERT_EQ(seam->corners.size(), 3u);
  EXPECT_NEAR(seam->corners.back().turn_deg, 180.0 - std::atan2(150.0, 200.0) * 180.0 / std::numbers::pi, 1.0);
  EXPECT_EQ(seam->closing_line_length_mm, 0.0);
}

TEST(SeamTest, ALineThenAHalfCircleBackIsALineAndAnArcWithTwoCorners) {
  // A "D": 200 mm along +x, then a half circle of radius 100 mm from (200, 0) over (100, 100)
  // back to the start.
  std::vector<Vector3d> d;
  AddSide({0, 0, 0}, {200, 0, 0}, 0, &d);
  const int n = static_cast<int>(std::ceil(100.0 * std::numbers::pi / kSpacingMm));
  for (int i = 0; i <= n; ++i) {
    const double a = std::numbers::pi * i / n;
    d.push_back(Vector3d(100.0 + 100.0 * std::cos(a), 100.0 * std::sin(a), 0.0));
  }
  std::mt19937 rng(13);
  auto seam = FitSeam(Noisy(d, &rng));
  ASSERT_TRUE(seam.has_value()) << seam.error().message;
  ASSERT_EQ(seam->primitives.size(), 2u);
  EXPECT_EQ(seam->primitives[0].kind, Kind::kLine);
  ASSERT_EQ(seam->primitives[1].kind, Kind::kArc);
  EXPECT_NEAR(seam->primitives[0].length_mm, 200.0, 0.2);
  EXPECT_NEAR(seam->primitives[1].arc.radius_mm, 100.0, 0.2);
  EXPECT_NEAR(seam->primitives[1].arc.sweep_deg, 180.0, 0.5);
  EXPECT_TRUE(seam->closed);
  ASSERT_EQ(seam->corners.size(), 2u);
  EXPECT_NEAR(seam->corners[0].turn_deg, 90.0, 1.0);
}

TEST(SeamTest, AStraightSeamIsOneLineAndNoiseAboveTheToleranceSplitsIt) {
  std::vector<Vector3d> p;
  AddSide({0, 0, 0}, {300, 40, 10}, 0, &p);
  p.push_back({300, 40, 10});
  std::mt19937 rng(14);
  auto seam = FitSeam(Noisy(p, &rng));
  ASSERT_TRUE(seam.has_value());
  ASSERT_EQ(seam->primitives.size(), 1u);
  EXPECT_EQ(seam->primitives[0].kind, Kind::kLine);
  EXPECT_NEAR(seam->primitives[0].length_mm, Vector3d(300, 40, 10).norm(), 0.2);
  EXPECT_GT(seam->primitives[0].line.direction.x(), 0.9);  // oriented the way it was taught
  // The same points with 1 mm noise do not fit one line within 0.3 mm: the split says so.
  auto rough = FitSeam(Noisy(p, &rng, 1.0));
  ASSERT_TRUE(rough.has_value());
  EXPECT_GT(rough->primitives.size(), 1u);
}

TEST(SeamTest, BadInputIsRefusedNamingWhatIsWrong) {
  EXPECT_FALSE(FitSeam(std::vector<Vector3d>{{1, 2, 3}}).has_value());
  std::vector<Vector3d> p{{0, 0, 0}, {1, 0, 0}, {2, std::nan(""), 0}, {3, 0, 0}};
  auto bad = FitSeam(p);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("point 2 is not finite"), std::string::npos) << bad.error().message;
  auto cfg = FitSeam(std::vector<Vector3d>{{0, 0, 0}, {1, 0, 0}}, SeamConfig{.tolerance_mm = -1.0});
  ASSERT_FALSE(cfg.has_value());
  EXPECT_NE(cfg.error().message.find("tolerance_mm"), std::string::npos);
  auto shared = FitSeam(std::vector<Vector3d>{{0, 0, 0}, {1, 0, 0}}, SeamConfig{.shared_sigma_mm = -0.5});
  ASSERT_FALSE(shared.has_value());
  EXPECT_NE(shared.error().message.find("shared_sigma_mm must be >= 0, got -0.5"), std::string::npos) << shared.error().message;
  EXPECT_FALSE(FitArc(std::vector<Vector3d>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}).has_value());
  EXPECT_FALSE(FitLine(std::vector<Vector3d>{{1, 1, 1}, {1, 1, 1}}).has_value());
}

}  // namespace
}  // namespace hpt::seam
