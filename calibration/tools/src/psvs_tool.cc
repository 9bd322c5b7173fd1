#include "hpt/calib/psvs_tool.h"

#include <cstdio>
#include <map>
#include <random>

#include "hpt/calib/synthetic_board.h"
#include "hpt/calib/tool_io.h"
#include "hpt/core/config.h"

namespace hpt::calib {

models::PsvsCameraConfig SyntheticPsvsTruth() {
  models::PsvsCameraConfig c;
  c.a_u_px = 1000.0;
  c.a_v_px = 995.0;
  c.u0_px = 322.0;
  c.v0_px = 241.0;
  c.k1 = -0.12;
  c.k2 = 0.05;
  c.p1 = 0.0005;
  c.p2 = -0.0003;
  c.baseline_mm = 100.0;
  c.u0_right_px = 318.0;
  c.v0_right_px = 240.5;
  c.u0_left_px = 325.0;
  c.v0_left_px = 238.7;
  return c;
}

Expected<PsvsToolReport> RunPsvsCalibration(const PsvsToolOptions& options) {
  PsvsCalibrationOptions po;
  if (!options.nominal_yaml.empty()) {
    HPT_ASSIGN_OR_RETURN(po.nominal, models::LoadPsvsCalibration(options.nominal_yaml));
  }
  HPT_ASSIGN_OR_RETURN(const auto rows, ReadCsv(options.corners_csv));
  const std::string file = options.corners_csv.string();
  std::map<long, PsvsBoardView> by_view;
  for (const auto& row : rows) {
    if (row.fields.size() != 7) {
      return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": " +
                                                        std::to_string(row.fields.size()) +
                                                        " fields, need 7 (view,x_mm,y_mm,uR,vR,uL,vL)");
    }
    double v[7];
    for (size_t k = 0; k < 7; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(row.fields[k].c_str(), &end);
      if (row.fields[k].empty() || end != row.fields[k].c_str() + row.fields[k].size()) {
        return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": column " +
                                                          std::to_string(k + 1) + " '" + row.fields[k] + "' is not a number");
      }
    }
    PsvsBoardView& bv = by_view[static_cast<long>(v[0])];
    bv.board_points.emplace_back(v[1], v[2], 0.0);
    bv.right_px.emplace_back(v[3], v[4]);
    bv.left_px.emplace_back(v[5], v[6]);
  }
  std::vector<PsvsBoardView> views;
  for (auto& [id, bv] : by_view) views.push_back(std::move(bv));
  PsvsToolReport report;
  HPT_ASSIGN_OR_RETURN(report.result, CalibratePsvs(views, po));
  const PsvsCalibrationResult& r = report.result;
  if (!options.out_plot.empty()) {
    std::vector<double> rms;
    for (size_t v = 0; v < views.size(); ++v) {
      HPT_ASSIGN_OR_RETURN(const models::PsvsCamera cam, models::PsvsCamera::Create(r.config));
      double ssr = 0;
      for (size_t i = 0; i < views[v].board_points.size(); ++i) {
        const auto px = cam.ProjectDistorted(r.X_C_B[v] * views[v].board_points[i]);
        if (!px) continue;
        ssr += (px->right_px - views[v].right_px[i]).squaredNorm() + (px->left_px - views[v].left_px[i]).squaredNorm();
      }
      rms.push_back(std::sqrt(ssr / (2.0 * static_cast<double>(views[v].board_points.size()))));
    }
    HPT_TRY(WritePngAtomically(options.out_plot, PlotBars(rms, "per-view reprojection RMS (both views)", "px")));
  }
  HPT_TRY(models::SavePsvsCalibration(options.out_yaml, r.config));
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "PSVS joint calibration: %zu views, RMS %.4f px, sigma %.4f px\n"
                "  a_u %.3f +- %.3f, a_v %.3f +- %.3f px\n"
                "  right centre (%.3f, %.3f) +- (%.3f, %.3f), left centre (%.3f, %.3f) +- (%.3f, %.3f) px\n"
                "  each view on its own: b %.3f mm, l %.3f mm\n",
                views.size(), r.rms_px, r.sigma_px, r.config.a_u_px, r.a_u_std_px, r.config.a_v_px, r.a_v_std_px,
                r.config.u0_right_px, r.config.v0_right_px, r.u0R_std_px, r.v0R_std_px, r.config.u0_left_px,
                r.config.v0_left_px, r.u0L_std_px, r.v0L_std_px, r.separate_b_mm, r.separate_l_mm);
  report.text = std::string(buf) + r.alignment.text + "  wrote " + options.out_yaml.string() +
                (options.out_plot.empty() ? "" : ", " + options.out_plot.string()) + "\n";
  return report;
}

Expected<int> SynthesizePsvsDataset(const std::filesystem::path& dir, std::uint64_t seed) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, "cannot create folder " + dir.string() + ": " + ec.message());
  const models::PsvsCameraConfig truth = SyntheticPsvsTruth();
  HPT_ASSIGN_OR_RETURN(const models::PsvsCamera cam, models::PsvsCamera::Create(truth));
  const ChessboardSpec board{7, 5, 20.0};
  const auto corners = BoardCorners(board);
  const Eigen::Vector3d centre_B(0.5 * (board.cols - 1) * board.square_mm, 0.5 * (board.rows - 1) * board.square_mm, 0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::string csv = "view,x_mm,y_mm,uR_px,vR_px,uL_px,vL_px\n";
  int n = 0;
  while (n < 20) {
    const Eigen::Matrix3d R = RotationExp(Eigen::Vector3d(DegToRad(30.0) * u(rng), DegToRad(30.0) * u(rng), DegToRad(15.0) * u(rng)));
    const Eigen::Vector3d c(30.0 * u(rng), 60.0 * u(rng), 450.0 + 250.0 * u01(rng));
    const Pose X = MakePose(R, c - R * centre_B);
    std::string lines;
    bool ok = true;
    for (const auto& p : corners) {
      const auto px = cam.ProjectDistorted(X * p);
      if (!px) { ok = false; break; }
      for (const Eigen::Vector2d& q : {px->right_px, px->left_px})
        ok &= q.x() > 20 && q.y() > 20 && q.x() < truth.image_width_px - 21 && q.y() < truth.image_height_px - 21;
      char b[192];
      std::snprintf(b, sizeof(b), "%d,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f\n", n, p.x(), p.y(), px->right_px.x() + noise(rng),
                    px->right_px.y() + noise(rng), px->left_px.x() + noise(rng), px->left_px.y() + noise(rng));
      lines += b;
    }
    if (!ok) continue;
    csv += lines;
    ++n;
  }
  HPT_TRY(WriteFileAtomically(dir / "corners.csv", csv));
  HPT_TRY(models::SavePsvsCalibration(dir / "truth.yaml", truth));
  HPT_TRY(models::SavePsvsCalibration(dir / "nominal.yaml", models::PsvsCameraConfig{}));
  return n;
}

}  // namespace hpt::calib
