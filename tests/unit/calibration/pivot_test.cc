#include "hpt/calib/pivot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <gtest/gtest.h>

#include "hpt/calib/synthetic_pivot.h"

namespace hpt::calib {
namespace {

PivotOptions OptionsFor(const PivotSimOptions& sim) {
  PivotOptions o;
  o.sources_G = sim.sources_G;
  return o;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

struct McSummary {
  double alg_mean, ref_mean, ref_p95, paper_mean, reported_rms, mc_rms;
};

// 0.25 mm marker noise, 100 stations, 40 deg cone, 160 mm tip; `sources_G` is the marker body.
McSummary RunMonteCarlo(const std::vector<Eigen::Vector3d>& sources_G, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  PivotSimOptions sim;
  sim.sources_G = sources_G;
  const int kTrials = trials;
  std::vector<double> err_alg, err_ref, err_paper;
  double reported_sq = 0.0, mc_sq = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    const PivotSimData d = SimulatePivot(sim, &rng);
    const auto r = CalibratePivot(d.stations, OptionsFor(sim));
    EXPECT_TRUE(r.has_value() && r->covariance_valid);
    if (!r.has_value()) return {};
    err_alg.push_back((r->p_G_algebraic_mm - sim.tip_G_mm).norm());
    err_ref.push_back((r->p_G_mm - sim.tip_G_mm).norm());
    mc_sq += (r->p_G_mm - sim.tip_G_mm).squaredNorm() / kTrials;
    reported_sq += r->p_G_covariance.trace() / kTrials;
    // The paper's averaging, eqs. (10)-(13): the pattern centre measured 20 times at 0.25 mm.
    std::normal_distribution<double> n(0.0, sim.source_noise_mm);
    std::vector<Eigen::Vector3d> samples;
    for (int k = 0; k < 20; ++k) samples.push_back(sim.pivot_W_mm + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    std::vector<Pose> poses;
    for (const auto& s : d.stations) poses.push_back(s.X_W_G);
    err_paper.push_back((PaperAveraging(samples, poses)->p_G_mm - sim.tip_G_mm).norm());
  }
  McSummary m{Mean(err_alg), Mean(err_ref), Quantile(err_ref, 0.95), Mean(err_paper), std::sqrt(reported_sq), std::sqrt(mc_sq)};
  std::printf("tip error mm: algebraic mean %.4f, refined mean %.4f p95 %.4f, paper averaging (eqs. 10-13, "
              "P' from 20 samples) mean %.4f; reported 1-sigma (rms of 3 axes) %.4f vs MC %.4f\n",
              m.alg_mean, m.ref_mean, m.ref_p95, m.paper_mean, m.reported_rms, m.mc_rms);
  return m;
}

// A tracked rigid body of four markers, 40-60 mm from its origin (one 10 mm off the plane).
TEST(PivotTest, OnAFourMarkerBodyTheTipMeetsTheAccuracyBoundsAndItsSigmaMatchesMonteCarlo) {
  constexpr double kAlgebraicMeanMm = 0.20, kRefinedMeanMm = 0.13, kRefinedP95Mm = 0.25;
  const McSummary m = RunMonteCarlo({{-50.0, 0.0, 0.0}, {0.0, 40.0, 0.0}, {60.0, 0.0, 0.0}, {0.0, -55.0, 10.0}}, 150, 31);
  EXPECT_LE(m.alg_mean, kAlgebraicMeanMm);
  EXPECT_LE(m.ref_mean, kRefinedMeanMm);
  EXPECT_LE(m.ref_p95, kRefinedP95Mm);
  EXPECT_NEAR(m.reported_rms / m.mc_rms, 1.0, 0.25);
}

// The TOB's own three sources (tob_model.h default, 30 mm triangle): the lever arm of 160 mm over
// a 25 mm body makes the tip about 2.5x less certain; the refinement still beats the algebraic
// fit and reports an honest sigma.
TEST(PivotTest, OnTheTobTriangleTheRefinementBeatsTheAlgebraicFitAndReportsAnHonestSigma) {
  const McSummary m = RunMonteCarlo(PivotSimOptions{}.sources_G, 150, 38);
  EXPECT_LT(m.ref_mean, 0.85 * m.alg_mean);
  EXPECT_NEAR(m.reported_rms / m.mc_rms, 1.0, 0.25);
}

TEST(PivotTest, TenPercentSlippedStationsLeaveTheErrorNearTheCleanOne) {
  constexpr int kTrials = 60;
  std::mt19937_64 rng(32);
  PivotSimOptions clean_sim, slip_sim;
  slip_sim.slipped_fraction = 0.10;
  double clean = 0.0, slipped = 0.0;
  int caught = 0, planted = 0;
  for (int t = 0; t < kTrials; ++t) {
    const auto rc = CalibratePivot(SimulatePivot(clean_sim, &rng).stations, OptionsFor(clean_sim));
    const PivotSimData ds = SimulatePivot(slip_sim, &rng);
    const auto rs = CalibratePivot(ds.stations, OptionsFor(slip_sim));
    ASSERT_TRUE(rc.has_value() && rs.has_value());
    clean += (rc->p_G_mm - clean_sim.tip_G_mm).norm() / kTrials;
    slipped += (rs->p_G_mm - slip_sim.tip_G_mm).norm() / kTrials;
    for (size_t i = 0; i < ds.slipped.size(); ++i) {
      planted += ds.slipped[i] ? 1 : 0;
      caught += (ds.slipped[i] && !rs->inlier[i]) ? 1 : 0;
    }
  }
  std::printf("clean %.4f mm, 10%% slipped %.4f mm (ratio %.3f), %d of %d slips rejected\n", clean, slipped,
              slipped / clean, caught, planted);
  EXPECT_LE(slipped, 1.3 * clean);
}

TEST(PivotTest, NoiseFreeStationsGiveTheExactTip) {
  std::mt19937_64 rng(33);
  PivotSimOptions sim;
  sim.source_noise_mm = 0.0;
  const auto r = CalibratePivot(SimulatePivot(sim, &rng).stations, OptionsFor(sim));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_LT((r->p_G_mm - sim.tip_G_mm).norm(), 1e-8);
  EXPECT_LT((r->p_G_algebraic_mm - sim.tip_G_mm).norm(), 1e-8);
  EXPECT_LT((r->p_W_mm - sim.pivot_W_mm).norm(), 1e-8);
}

TEST(PivotTest, PoseOnlyRefinementAlsoRecoversTheTip) {
  std::mt19937_64 rng(34);
  const PivotSimOptions sim;
  PivotSimData d = SimulatePivot(sim, &rng);
  for (auto& s : d.stations) s.sources_W.clear();
  const auto r = CalibratePivot(d.stations, {});
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_LT((r->p_G_mm - sim.tip_G_mm).norm(), 0.5);
  EXPECT_EQ(r->source_rms_mm, 0.0);
}

TEST(PivotTest, TooLittleOrientationSpreadIsRefusedWithTheSpread) {
  // Tilts of at most 8 deg and no spin about the axis.
  const PivotSimOptions sim;
  std::vector<PivotStation> st;
  for (int i = 0; i < 20; ++i) {
    PivotStation s;
    const Eigen::Matrix3d R = RotationExp(Eigen::Vector3d(DegToRad(8.0) * std::sin(i), DegToRad(8.0) * std::cos(i), 0));
    s.X_W_G = MakePose(R, sim.pivot_W_mm - R * sim.tip_G_mm);
    st.push_back(s);
  }
  const auto r = CalibratePivot(st, {});
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("orientation spread"), std::string::npos) << r.error().message;
}

TEST(PivotTest, TipScatterAboveFiveMillimetresIsRefused) {
  std::mt19937_64 rng(36);
  PivotSimOptions sim;
  sim.source_noise_mm = 0.0;
  PivotSimData d = SimulatePivot(sim, &rng);
  // Every station sees a different pivot point: a wandering tip.
  std::normal_distribution<double> n(0.0, 8.0);
  for (auto& s : d.stations) {
    s.sources_W.clear();
    s.X_W_G.translation() += Eigen::Vector3d(n(rng), n(rng), n(rng));
  }
  PivotOptions opt;
  opt.reject_outliers = false;
  const auto r = CalibratePivot(d.stations, opt);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("tip scatter"), std::string::npos) << r.error().message;
}

TEST(PivotTest, SourceCountMismatchNamesTheStation) {
  std::mt19937_64 rng(37);
  const PivotSimOptions sim;
  PivotSimData d = SimulatePivot(sim, &rng);
  d.stations[3].sources_W.pop_back();
  const auto r = CalibratePivot(d.stations, OptionsFor(sim));
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("stations[3]"), std::string::npos) << r.error().message;
}

TEST(PivotTest, PaperAveragingIsExactWithoutNoise) {
  const Eigen::Vector3d tip(0.5, 0.3, -150.0), pivot(10, 20, 30);
  std::vector<Pose> poses;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Matrix3d R = RotationExp(Eigen::Vector3d(0.3 * i, -0.2, 0.1 * i));
    poses.push_back(MakePose(R, pivot - R * tip));
  }
  const auto r = PaperAveraging({pivot, pivot}, poses);
  ASSERT_TRUE(r.has_value());
  EXPECT_LT((r->p_G_mm - tip).norm(), 1e-9);
  EXPECT_FALSE(PaperAveraging({}, poses).has_value());
}

}  // namespace
}  // namespace hpt::calib
