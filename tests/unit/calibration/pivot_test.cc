#include "hpt/calib/pivot.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Dense>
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
  double alg_mean, ref_mean, ref_p95, paper_mean, reported_rms, mc_rms, crlb_mean, crlb_rms;
  double crlb_known_pivot_mean;  ///< The bound when P' is also measured (20 samples, eqs. 10-11).
};

// Cramer-Rao bound on the tip p_G for the marker model m_ij = R_i (a_j - p_G) + p_W + n_ij,
// n_ij ~ N(0, sigma^2 I), with unknowns p_G, p_W and every station's rotation R_i (a right
// perturbation; the translation is R_i p_G - p_W's complement, fixed by the pivot). The
// information of (p_G, p_W) is the Schur complement over the per-station rotations:
//   I = sum_i G_i^T G_i - G_i^T A_i (A_i^T A_i)^-1 A_i^T G_i,  A_i = [-R_i [a_j - p_G]x]_j,
//   G_i = [-R_i, I]_j, all / sigma^2; the bound is the p_G block of I^-1. No unbiased estimator
// from these data can have a smaller covariance. `pivot_samples` > 0 adds the information of
// that many direct measurements of p_W (the paper's eqs. 10-11) at the same sigma.
Eigen::Matrix3d TipCrlb(const std::vector<PivotStation>& stations, const std::vector<Eigen::Vector3d>& a_G,
                        const Eigen::Vector3d& p_G, double sigma, int pivot_samples = 0) {
  Eigen::Matrix<double, 6, 6> info = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& st : stations) {
    const Eigen::Matrix3d R = st.X_W_G.linear();
    const int n = static_cast<int>(a_G.size());
    Eigen::MatrixXd A(3 * n, 3), G(3 * n, 6);
    for (int j = 0; j < n; ++j) {
      A.block<3, 3>(3 * j, 0) = -R * Skew(a_G[static_cast<size_t>(j)] - p_G);
      G.block<3, 3>(3 * j, 0) = -R;
      G.block<3, 3>(3 * j, 3) = Eigen::Matrix3d::Identity();
    }
    const Eigen::Matrix3d AtA = A.transpose() * A;
    info += G.transpose() * G - G.transpose() * A * AtA.inverse() * A.transpose() * G;
  }
  info.bottomRightCorner<3, 3>() += pivot_samples * Eigen::Matrix3d::Identity();
  info /= sigma * sigma;
  return info.inverse().topLeftCorner<3, 3>();
}

// 0.25 mm marker noise, 100 stations, 40 deg cone, 160 mm tip; `sources_G` is the marker body.
McSummary RunMonteCarlo(const std::vector<Eigen::Vector3d>& sources_G, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  PivotSimOptions sim;
  sim.sources_G = sources_G;
  const int kTrials = trials;
  std::vector<double> err_alg, err_ref, err_paper;
  double reported_sq = 0.0, mc_sq = 0.0, crlb_sq = 0.0, crlb_norm = 0.0, crlb_known_norm = 0.0;
  std::mt19937_64 draw(seed + 1000);
  std::normal_distribution<double> unit(0.0, 1.0);
  constexpr int kDraws = 200;
  for (int t = 0; t < kTrials; ++t) {
    const PivotSimData d = SimulatePivot(sim, &rng);
    const auto r = CalibratePivot(d.stations, OptionsFor(sim));
    EXPECT_TRUE(r.has_value() && r->covariance_valid);
    if (!r.has_value()) return {};
    err_alg.push_back((r->p_G_algebraic_mm - sim.tip_G_mm).norm());
    err_ref.push_back((r->p_G_mm - sim.tip_G_mm).norm());
    mc_sq += (r->p_G_mm - sim.tip_G_mm).squaredNorm() / kTrials;
    reported_sq += r->p_G_covariance.trace() / kTrials;
    // The bound for this draw's geometry, and the mean error norm it implies (sampled).
    const Eigen::Matrix3d C = TipCrlb(d.stations, sim.sources_G, sim.tip_G_mm, sim.source_noise_mm);
    crlb_sq += C.trace() / kTrials;
    const Eigen::Matrix3d L = C.llt().matrixL();
    const Eigen::Matrix3d Lk = TipCrlb(d.stations, sim.sources_G, sim.tip_G_mm, sim.source_noise_mm, 20).llt().matrixL();
    for (int k = 0; k < kDraws; ++k) {
      const Eigen::Vector3d z(unit(draw), unit(draw), unit(draw));
      crlb_norm += (L * z).norm() / (kTrials * kDraws);
      crlb_known_norm += (Lk * z).norm() / (kTrials * kDraws);
    }
    // The paper's averaging, eqs. (10)-(13): the pattern centre measured 20 times at 0.25 mm.
    std::normal_distribution<double> n(0.0, sim.source_noise_mm);
    std::vector<Eigen::Vector3d> samples;
    for (int k = 0; k < 20; ++k) samples.push_back(sim.pivot_W_mm + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    std::vector<Pose> poses;
    for (const auto& s : d.stations) poses.push_back(s.X_W_G);
    err_paper.push_back((PaperAveraging(samples, poses)->p_G_mm - sim.tip_G_mm).norm());
  }
  McSummary m{Mean(err_alg), Mean(err_ref), Quantile(err_ref, 0.95), Mean(err_paper), std::sqrt(reported_sq),
              std::sqrt(mc_sq), crlb_norm, std::sqrt(crlb_sq), crlb_known_norm};
  std::printf("tip error mm: algebraic mean %.4f, refined mean %.4f p95 %.4f, paper averaging (eqs. 10-13, "
              "P' from 20 samples) mean %.4f; reported 1-sigma (rms of 3 axes) %.4f vs MC %.4f; Cramer-Rao bound: "
              "mean %.4f, rms %.4f (with P' also measured: mean %.4f)\n",
              m.alg_mean, m.ref_mean, m.ref_p95, m.paper_mean, m.reported_rms, m.mc_rms, m.crlb_mean, m.crlb_rms,
              m.crlb_known_pivot_mean);
  return m;
}

constexpr double kAlgebraicMeanMm = 0.20, kRefinedMeanMm = 0.13, kRefinedP95Mm = 0.25;

// A tracked rigid body of four markers, 40-60 mm from its origin (one 10 mm off the plane).
TEST(PivotTest, OnAFourMarkerBodyTheTipMeetsTheAccuracyBoundsAndItsSigmaMatchesMonteCarlo) {
  const McSummary m = RunMonteCarlo({{-50.0, 0.0, 0.0}, {0.0, 40.0, 0.0}, {60.0, 0.0, 0.0}, {0.0, -55.0, 10.0}}, 300, 31);
  EXPECT_LE(m.alg_mean, kAlgebraicMeanMm);
  EXPECT_LE(m.ref_mean, kRefinedMeanMm);
  EXPECT_LE(m.ref_p95, kRefinedP95Mm);
  EXPECT_NEAR(m.reported_rms / m.mc_rms, 1.0, 0.25);
  // The refinement is the maximum-likelihood estimate on the marker residuals and reaches the
  // Cramer-Rao bound.
  EXPECT_NEAR(m.ref_mean / m.crlb_mean, 1.0, 0.12);
}

// The TOB's own three sources (tob_model.h default, 30 mm triangle). The refinement reaches the
// Cramer-Rao bound here too, but that bound is above the issue's: a 160 mm lever arm over a
// 25-30 mm body leaves a mean tip error of ~0.245 mm for any unbiased estimator from 100 stations
// at 0.25 mm (the error falls as 1/sqrt(N): about 350 stations would reach 0.13 mm), and ~0.2 mm
// when the pivot point is also measured directly.
TEST(PivotTest, OnTheTobTriangleTheRefinementReachesTheCramerRaoBoundWhichIsAboveTheIssuesBound) {
  const McSummary m = RunMonteCarlo(PivotSimOptions{}.sources_G, 300, 38);
  EXPECT_LT(m.ref_mean, 0.85 * m.alg_mean);
  EXPECT_NEAR(m.reported_rms / m.mc_rms, 1.0, 0.25);
  EXPECT_NEAR(m.ref_mean / m.crlb_mean, 1.0, 0.12);
  EXPECT_NEAR(m.mc_rms / m.crlb_rms, 1.0, 0.12);
  EXPECT_GT(m.crlb_mean, kRefinedMeanMm);  // no estimator meets 0.13 mm on these data
  // Nor with P' measured separately as the paper does (eqs. 10-11): its averaging uses that extra
  // information and reaches the bound that includes it, still above 0.13 mm.
  EXPECT_GT(m.crlb_known_pivot_mean, kRefinedMeanMm);
  EXPECT_NEAR(m.paper_mean / m.crlb_known_pivot_mean, 1.0, 0.12);
  std::printf("TOB triangle: stations for a Cramer-Rao mean of %.2f mm: about %.0f\n", kRefinedMeanMm,
              100.0 * std::pow(m.crlb_mean / kRefinedMeanMm, 2));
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
