// The uncertainty of a taught vector (uncertainty.h): each step against an analytic case or a
// seeded Monte Carlo of the perturbation it models, the recorder's vector covariance, and the
// covariance through both path files.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_errors.h"
#include "hpt/path_store/path_recorder.h"
#include "hpt/path_store/uncertainty.h"

namespace hpt::path_store {
namespace {

constexpr TimeNs kWindowCycleNs = 28 * kNsPerMs;  // one ALTER cycle

// A full-rank covariance with correlations between every pair of components.
Matrix6d SomeCovariance() {
  Matrix6d A;
  A << 0.02, 0.001, 0.0, 0.0, 0.0, 0.0,   //
      0.003, 0.03, 0.002, 0.0, 0.0, 0.0,   //
      0.0, 0.004, 0.05, 0.0, 0.0, 0.0,     //
      0.0, 0.0, 0.0, 1e-4, 0.0, 0.0,       //
      0.0, 0.0, 0.0, 2e-5, 2e-4, 0.0,      //
      0.001, 0.0, 0.0, 0.0, 3e-5, 1.5e-4;  //
  return A * A.transpose();
}

// Eq. 9: the tip 120 mm from G takes G's angle noise times the lever. Checked against sampled
// perturbations of G carried to the tip rigidly.
TEST(UncertaintyTest, TheTipsCovarianceIsGsCarriedAlongTheLeverAsSampled) {
  const Matrix6d C = SomeCovariance();
  const Pose X_W_G = MakePose(RotationFromEulerZYX(0.2, 0.1, 3.0), {300.0, 1200.0, 80.0});
  const Pose X_W_P = X_W_G * MakeTranslation(0, 0, -120.0);
  const Matrix6d predicted = MoveCovarianceTo(C, X_W_G.translation(), X_W_P.translation());
  const Eigen::LLT<Matrix6d> llt(C);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01;
  Matrix6d sampled = Matrix6d::Zero();
  constexpr int kSamples = 20000;
  for (int k = 0; k < kSamples; ++k) {
    Eigen::Matrix<double, 6, 1> z;
    for (int i = 0; i < 6; ++i) z[i] = n01(rng);
    const Eigen::Matrix<double, 6, 1> e = llt.matrixL() * z;
    // G perturbed on the left in W; P rides along.
    const Pose G = MakePose(RotationExp(e.tail<3>()) * X_W_G.linear(), X_W_G.translation() + e.head<3>());
    const Pose P = G * MakeTranslation(0, 0, -120.0);
    Eigen::Matrix<double, 6, 1> d;
    d << P.translation() - X_W_P.translation(), RotationLog(P.linear() * X_W_P.linear().transpose());
    sampled += d * d.transpose() / kSamples;
  }
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      const double scale = std::sqrt(predicted(i, i) * predicted(j, j));
      EXPECT_NEAR(sampled(i, j), predicted(i, j), 0.05 * scale) << i << "," << j;
    }
  }
  // The lever adds G's angle noise, 120 mm times it, to the tip's position.
  EXPECT_GT((predicted.topLeftCorner<3, 3>().trace()), (C.topLeftCorner<3, 3>().trace()));
}

TEST(UncertaintyTest, AWindowAveragesIndependentFramesAndNotTheErrorTheyShare) {
  const Matrix6d C = SomeCovariance();
  const std::vector<Matrix6d> covs(10, C);
  UncertaintyConfig cfg;
  // Far apart (the TOB moved many correlation lengths between frames): C / N.
  std::vector<Eigen::Vector3d> spread;
  for (int i = 0; i < 10; ++i) spread.emplace_back(100.0 * i, 0.0, 0.0);
  EXPECT_TRUE(WindowMeanCovariance(covs, spread, cfg).isApprox(C / 10.0, 1e-9));
  // At one place: each pair shares static_correlation of its error.
  const std::vector<Eigen::Vector3d> still(10, Eigen::Vector3d(5.0, 6.0, 7.0));
  const double rho = cfg.static_correlation;
  EXPECT_TRUE(WindowMeanCovariance(covs, still, cfg).isApprox(C * (1.0 + 9.0 * rho) / 10.0, 1e-9));
  cfg.static_correlation = 1.0;
  EXPECT_TRUE(WindowMeanCovariance(covs, still, cfg).isApprox(C, 1e-9)) << "all shared: no averaging";
  cfg.static_correlation = 0.0;
  EXPECT_TRUE(WindowMeanCovariance(covs, still, cfg).isApprox(C / 10.0, 1e-9)) << "none shared";
  // One correlation length apart: rho / e.
  cfg.static_correlation = 0.8;
  const std::vector<Matrix6d> two(2, C);
  const std::vector<Eigen::Vector3d> apart{{0, 0, 0}, {cfg.correlation_length_mm, 0, 0}};
  EXPECT_TRUE(WindowMeanCovariance(two, apart, cfg).isApprox(C * (1.0 + 0.8 * std::exp(-1.0)) / 2.0, 1e-9));
}

TEST(UncertaintyTest, WhatAVectorsFramesShareIsTheTipTheArmAndTheTimeAlignment) {
  UncertaintyConfig cfg;
  cfg.alignment_sigma_ms = 0.0;
  cfg.flange_resolution_mm = cfg.flange_resolution_deg = 0.0;
  const Eigen::Vector3d p(300, 1200, 80), p_F(300, 1200, 600), v(100, 0, 0), w(0, 0, 0.5);
  EXPECT_TRUE(SharedCovariance(p, p_F, true, v, w, cfg).isZero(0.0)) << "the twin's exact tip and arm";
  cfg.tip_sigma_mm = 0.1;
  const Matrix6d tip = SharedCovariance(p, p_F, true, v, w, cfg);
  EXPECT_TRUE((tip.topLeftCorner<3, 3>().isApprox(0.01 * Eigen::Matrix3d::Identity(), 1e-12)));
  EXPECT_TRUE(SharedCovariance(p, p_F, false, v, w, cfg).isZero(0.0)) << "G has no tip";
  cfg.tip_sigma_mm = 0.0;
  // The arm's angular repeatability at a lever of 520 mm.
  cfg.flange_sigma_deg = 0.01;
  const Matrix6d arm = SharedCovariance(p, p_F, false, v, w, cfg);
  const double lever = DegToRad(0.01) * 520.0;
  EXPECT_NEAR(std::sqrt(arm(0, 0)), lever, 1e-9);
  EXPECT_NEAR(std::sqrt(arm(1, 1)), lever, 1e-9);
  EXPECT_NEAR(arm(2, 2), 0.0, 1e-12) << "along the lever, a rotation moves nothing";
  cfg.flange_sigma_deg = 0.0;
  // The robot state's rounding of the flange pose: uniform within 0.01 mm and 0.001 deg, the
  // latter through the 520 mm lever.
  cfg.flange_resolution_mm = 0.01;
  cfg.flange_resolution_deg = 0.001;
  const Matrix6d rounding = SharedCovariance(p, p_F, false, v, w, cfg);
  const double q_lever = DegToRad(0.001) * 520.0;
  EXPECT_NEAR(rounding(0, 0), (0.01 * 0.01 + q_lever * q_lever) / 12.0, 1e-15);
  EXPECT_NEAR(rounding(2, 2), 0.01 * 0.01 / 12.0, 1e-15);
  EXPECT_NEAR(rounding(5, 5), DegToRad(0.001) * DegToRad(0.001) / 12.0, 1e-20);
  cfg.flange_resolution_mm = cfg.flange_resolution_deg = 0.0;
  // 0.05 ms of stamp error at 100 mm/s and 0.5 rad/s: 0.005 mm along x, 25 urad about z.
  cfg.alignment_sigma_ms = 0.05;
  const Matrix6d align = SharedCovariance(p, p_F, false, v, w, cfg);
  EXPECT_NEAR(std::sqrt(align(0, 0)), 0.005, 1e-12);
  EXPECT_NEAR(std::sqrt(align(5, 5)), 25e-6, 1e-12);
  EXPECT_NEAR(align(0, 5), 0.005 * 25e-6, 1e-15) << "the two move together";
  EXPECT_NEAR(align(1, 1), 0.0, 1e-15);
}

TEST(UncertaintyConfigTest, InvalidValuesAreNamed) {
  UncertaintyConfig cfg;
  EXPECT_TRUE(cfg.Validate());
  cfg.static_correlation = 1.5;
  cfg.correlation_length_mm = 0.0;
  cfg.flange_sigma_mm = -1.0;
  const Status s = cfg.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("static_correlation: 1.5 is outside [0, 1]"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("correlation_length_mm: 0 must be > 0"), std::string::npos);
  EXPECT_NE(s.error().message.find("flange_sigma_mm: -1 must be >= 0"), std::string::npos);
  PathRecorderConfig rc;
  rc.uncertainty.alignment_sigma_ms = -2.0;
  EXPECT_NE(rc.Validate().error().message.find("uncertainty.alignment_sigma_ms: -2 must be >= 0"), std::string::npos)
      << rc.Validate().error().message;
}

TobSample Frame(TimeNs t, const Pose& X_W_G, const Matrix6d& cov) {
  TobSample s;
  s.stamp_ns = t;
  s.X_W_G = X_W_G;
  s.X_W_P = X_W_G * MakeTranslation(0, 0, -120.0);
  s.cov_G_W = cov;
  s.p_W_F_mm = X_W_G.translation() + Eigen::Vector3d(0, 0, 600);
  return s;
}

TEST(PathRecorderTest, EachVectorCarriesItsWindowsCovarianceAndNoneWhenAFrameHasNone) {
  PathRecorderConfig cfg;
  cfg.record_of = PathOf::kP;
  cfg.uncertainty.alignment_sigma_ms = 0.0;
  cfg.uncertainty.flange_resolution_mm = cfg.uncertainty.flange_resolution_deg = 0.0;
  cfg.uncertainty.static_correlation = 0.5;  // a camera whose still frames share half their error
  auto rec = std::move(PathRecorder::Create(cfg)).value();
  const Matrix6d C = SomeCovariance();
  const Pose X_W_G = MakePose(RotationFromEulerZYX(0.1, 0.2, 3.0), {300.0, 1200.0, 80.0});
  std::optional<PathPoint> p;
  for (int n = 0; n < 10; ++n) p = rec->AddCycle(n * kWindowCycleNs, Frame(n * kWindowCycleNs, X_W_G, C));
  ASSERT_TRUE(p);
  // Ten frames of a still TOB: the window's mean of the tip's covariance.
  const Matrix6d tip = MoveCovarianceTo(C, X_W_G.translation(), (X_W_G * MakeTranslation(0, 0, -120.0)).translation());
  const double rho = cfg.uncertainty.static_correlation;
  EXPECT_TRUE(p->cov.isApprox(tip * (1.0 + 9.0 * rho) / 10.0, 1e-9)) << p->cov;
  // A window with one frame of unknown covariance gives a vector of unknown covariance.
  for (int n = 10; n < 20; ++n) p = rec->AddCycle(n * kWindowCycleNs, Frame(n * kWindowCycleNs, X_W_G, n == 15 ? Matrix6d::Zero() : C));
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->cov.isZero(0.0));
}

TEST(ErrorOverSigmaTest, ErrorsOfOneSigmaGiveOneAndUnknownCovariancesAreLeftOut) {
  std::vector<PathPoint> taught(3);
  std::vector<StateVector> truth(3);
  for (int k = 0; k < 3; ++k) {
    taught[k].w = ToStateVector(MakePose(RotationFromEulerZYX(0.1 * k, 0.2, 0.3), {10.0 * k, 0, 0}));
    truth[k] = taught[k].w;
  }
  // Vector 0: off by exactly its sigma in x (0.02 mm) and in the rotation about W's z (1e-4 rad).
  taught[0].cov = Matrix6d::Zero();
  taught[0].cov.diagonal() << 4e-4, 1e-4, 1e-4, 1e-8, 1e-8, 1e-8;
  const Pose T0 = ToPose(taught[0].w);
  truth[0] = ToStateVector(MakePose(RotationExp({0, 0, 1e-4}) * T0.linear(), T0.translation() + Eigen::Vector3d(0.02, 0, 0)));
  // Vector 1: exact, sigma known; vector 2: unknown covariance (left out).
  taught[1].cov = taught[0].cov;
  const auto z = ComputeErrorOverSigma(taught, truth);
  ASSERT_TRUE(z);
  EXPECT_EQ(z->count, 2);
  EXPECT_NEAR(z->rms[0], std::sqrt(0.5), 1e-6) << "one of two vectors one sigma off";
  EXPECT_NEAR(z->rms[1], 0.0, 1e-6);
  EXPECT_NEAR(z->rms[5], std::sqrt(0.5), 1e-4);
  EXPECT_NE(FormatErrorOverSigma(*z).find("error / sigma RMS (2 vectors): x 0.71"), std::string::npos)
      << FormatErrorOverSigma(*z);
  EXPECT_FALSE(ComputeErrorOverSigma(taught, std::vector<StateVector>(2)));
}

Path PathWithCovariances() {
  Path p;
  p.of = PathOf::kP;
  for (int i = 0; i < 3; ++i) {
    PathPoint q;
    q.index = i;
    q.time_s = 0.28 * i;
    q.w = {100.0 + i, 200.0, 300.0, 10.0, 20.0, 30.0};
    q.sources_seen = 3;
    q.frames_used = 10;
    if (i != 1) q.cov = SomeCovariance() * (1.0 + i);  // vector 1: unknown
    p.points.push_back(q);
  }
  return p;
}

void ExpectSameCovariance(const Matrix6d& a, const Matrix6d& b) {
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(a(i, j), b(i, j), 1e-5 * std::sqrt(b(i, i) * b(j, j)) + 1e-15) << i << "," << j;
    }
  }
}

TEST(PathFileTest, CovariancesRoundTripThroughBothFormatsAndUnknownOnesStayUnknown) {
  const Path p = PathWithCovariances();
  auto csv = ParsePathCsv(FormatPathCsv(p), "p.csv");
  ASSERT_TRUE(csv) << csv.error().ToString();
  auto txt = ParsePathText(FormatPathText(p), "p.txt");
  ASSERT_TRUE(txt) << txt.error().ToString();
  for (const Path* back : {&*csv, &*txt}) {
    ASSERT_EQ(back->points.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) ExpectSameCovariance(back->points[i].cov, p.points[i].cov);
    EXPECT_TRUE(back->points[1].cov.isZero(0.0));
  }
  // The paper's readers see six numbers per vector line: the covariance is a '#' line.
  const std::string text = FormatPathText(p);
  EXPECT_NE(text.find("\n# cov "), std::string::npos) << text;
  // The files' sigmas are in mm and deg.
  const std::string rows = FormatPathCsv(p);
  const auto sd = SigmasMmDeg(p.points[0].cov);
  char x[32];
  std::snprintf(x, sizeof x, ",%.7g,", sd[3]);
  EXPECT_NE(rows.find(x), std::string::npos) << "sd_rx_deg " << sd[3] << " in\n" << rows;
}

TEST(PathFileTest, AFileWithoutCovariancesStillReadsAndBadOnesAreNamed) {
  const std::string v2 = std::string(kCsvHeaderV2) + "\n0,0.1,1,2,3,4,5,6,3,10,0\n";
  auto old = ParsePathCsv(v2, "old.csv");
  ASSERT_TRUE(old) << old.error().ToString();
  EXPECT_TRUE(old->points[0].cov.isZero(0.0));
  const std::string cov_ok = ",0.1,0.1,0.1,0.01,0.01,0.01,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
  const std::string head = std::string(kCsvHeader) + "\n0,0.1,1,2,3,4,5,6,3,10,0";
  ASSERT_TRUE(ParsePathCsv(head + cov_ok + "\n", "ok.csv"));
  std::string bad_rho = cov_ok;
  bad_rho.replace(bad_rho.size() - 2, 2, ",1.5");
  auto r = ParsePathCsv(head + bad_rho + "\n", "rho.csv");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("rho.csv:2: rho_ry_rz: '1.5' is outside [-1, 1]"), std::string::npos)
      << r.error().message;
  auto neg = ParsePathCsv(head + ",0.1,-0.1" + cov_ok.substr(8) + "\n", "neg.csv");
  ASSERT_FALSE(neg);
  EXPECT_NE(neg.error().message.find("neg.csv:2: sd_y_mm: '-0.1' is negative"), std::string::npos) << neg.error().message;
  auto early = ParsePathText("# cov 1 2 3 4 5 6 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n1 2 3 4 5 6\n", "early.txt");
  ASSERT_FALSE(early);
  EXPECT_NE(early.error().message.find("early.txt:1: '# cov' before the first vector"), std::string::npos)
      << early.error().message;
  auto short_cov = ParsePathText("1 2 3 4 5 6\n# cov 1 2 3\n", "short.txt");
  ASSERT_FALSE(short_cov);
  EXPECT_NE(short_cov.error().message.find("short.txt:2: expected '# cov' and 21 numbers"), std::string::npos)
      << short_cov.error().message;
}

}  // namespace
}  // namespace hpt::path_store
