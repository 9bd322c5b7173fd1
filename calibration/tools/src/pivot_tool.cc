#include "hpt/calib/pivot_tool.h"

#include <cstdio>
#include <random>

#include "hpt/calib/synthetic_pivot.h"
#include "hpt/calib/tool_io.h"
#include "hpt/core/config.h"

namespace hpt::calib {
namespace {

Expected<Eigen::Vector3d> ParseVec3(const CsvRow& row, size_t first, const std::string& file) {
  Eigen::Vector3d v;
  for (size_t k = 0; k < 3; ++k) {
    const std::string& f = row.fields[first + k];
    char* end = nullptr;
    v(static_cast<Eigen::Index>(k)) = std::strtod(f.c_str(), &end);
    if (f.empty() || end != f.c_str() + f.size()) {
      return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": column " +
                                                        std::to_string(first + k + 1) + " '" + f + "' is not a number");
    }
  }
  return v;
}

std::vector<double> ToStd(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

Expected<PivotToolReport> RunPivotCalibration(const PivotToolOptions& options) {
  HPT_ASSIGN_OR_RETURN(const auto rows, ReadCsv(options.poses_csv));
  const std::string file = options.poses_csv.string();
  std::vector<PivotStation> stations;
  PivotOptions solver = options.solver;
  if (solver.sources_G.empty()) solver.sources_G = PivotSimOptions{}.sources_G;
  for (const auto& row : rows) {
    if (row.fields.size() != 6 && row.fields.size() != 15) {
      return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": " +
                                                        std::to_string(row.fields.size()) +
                                                        " fields, need 6 (pose) or 15 (pose + 3 source centres)");
    }
    PivotStation s;
    HPT_ASSIGN_OR_RETURN(s.X_W_G, ParsePose(row, 0, file));
    if (row.fields.size() == 15) {
      for (size_t j = 0; j < 3; ++j) {
        HPT_ASSIGN_OR_RETURN(const Eigen::Vector3d m, ParseVec3(row, 6 + 3 * j, file));
        s.sources_W.push_back(m);
      }
    }
    stations.push_back(std::move(s));
  }
  PivotToolReport report;
  HPT_ASSIGN_OR_RETURN(report.result, CalibratePivot(stations, solver));
  if (!options.pattern_csv.empty()) {
    HPT_ASSIGN_OR_RETURN(const auto prow, ReadCsv(options.pattern_csv));
    std::vector<Eigen::Vector3d> samples;
    for (const auto& row : prow) {
      if (row.fields.size() != 3) {
        return MakeError(ErrorCode::kInvalidArgument, options.pattern_csv.string() + ":" + std::to_string(row.line) +
                                                          ": need 3 fields (x,y,z mm)");
      }
      HPT_ASSIGN_OR_RETURN(const Eigen::Vector3d p, ParseVec3(row, 0, options.pattern_csv.string()));
      samples.push_back(p);
    }
    std::vector<Pose> poses;
    for (size_t i = 0; i < stations.size(); ++i)
      if (report.result.inlier[i]) poses.push_back(stations[i].X_W_G);
    HPT_ASSIGN_OR_RETURN(const PaperAveragingResult pa, PaperAveraging(samples, poses));
    report.paper = pa;
  }
  const PivotResult& r = report.result;
  if (!options.out_plot.empty()) {
    HPT_TRY(WritePngAtomically(options.out_plot, PlotBars(r.station_residual_mm, "per-station pivot residual |X_W_G p_G - p_W|", "mm")));
  }
  HPT_TRY(WriteYamlAtomically(options.out_yaml, [&](cv::FileStorage& fs) {
    fs << "tip_G_mm" << ToStd(r.p_G_mm) << "tip_G_std_mm" << ToStd(r.p_G_std_mm);
    fs << "tip_G_algebraic_mm" << ToStd(r.p_G_algebraic_mm);
    fs << "pivot_W_mm" << ToStd(r.p_W_mm) << "pivot_W_std_mm" << ToStd(r.p_W_std_mm);
    fs << "pivot_rms_mm" << r.pivot_rms_mm << "source_rms_mm" << r.source_rms_mm;
    fs << "orientation_spread_deg" << r.orientation_spread_deg;
    fs << "num_stations" << static_cast<int>(stations.size()) << "num_outliers" << r.num_outliers;
    fs << "station_residual_mm" << r.station_residual_mm;
    std::vector<int> inl;
    for (bool b : r.inlier) inl.push_back(b ? 1 : 0);
    fs << "station_inlier" << inl;
    if (report.paper) {
      fs << "paper_tip_G_mm" << ToStd(report.paper->p_G_mm) << "paper_tip_G_std_mm" << ToStd(report.paper->p_G_std_mm);
    }
    fs << "solver_summary" << r.solver_summary;
  }));
  char buf[2048];
  int n = std::snprintf(buf, sizeof(buf),
                        "driver endpoint (pivot): %zu stations, %d rejected, orientation spread %.1f deg\n"
                        "  tip G_t_P = (%.3f, %.3f, %.3f) mm +- (%.3f, %.3f, %.3f) (1-sigma)\n"
                        "  algebraic start (%.3f, %.3f, %.3f) mm; pivot point W (%.3f, %.3f, %.3f) mm\n"
                        "  residuals (not accuracies): pivot RMS %.3f mm, source RMS %.3f mm\n",
                        stations.size(), r.num_outliers, r.orientation_spread_deg, r.p_G_mm.x(), r.p_G_mm.y(),
                        r.p_G_mm.z(), r.p_G_std_mm.x(), r.p_G_std_mm.y(), r.p_G_std_mm.z(), r.p_G_algebraic_mm.x(),
                        r.p_G_algebraic_mm.y(), r.p_G_algebraic_mm.z(), r.p_W_mm.x(), r.p_W_mm.y(), r.p_W_mm.z(),
                        r.pivot_rms_mm, r.source_rms_mm);
  if (report.paper && n > 0) {
    n += std::snprintf(buf + n, sizeof(buf) - static_cast<size_t>(n),
                       "  paper's averaging (eqs. 10-13): (%.3f, %.3f, %.3f) mm +- (%.3f, %.3f, %.3f)\n",
                       report.paper->p_G_mm.x(), report.paper->p_G_mm.y(), report.paper->p_G_mm.z(),
                       report.paper->p_G_std_mm.x(), report.paper->p_G_std_mm.y(), report.paper->p_G_std_mm.z());
  }
  if (n > 0)
    std::snprintf(buf + n, sizeof(buf) - static_cast<size_t>(n), "  wrote %s%s%s\n", options.out_yaml.string().c_str(),
                  options.out_plot.empty() ? "" : ", ", options.out_plot.string().c_str());
  report.text = buf;
  return report;
}

Expected<int> SynthesizePivotDataset(const std::filesystem::path& dir, int num_stations, std::uint64_t seed) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, "cannot create folder " + dir.string() + ": " + ec.message());
  std::mt19937_64 rng(seed);
  PivotSimOptions sim;
  sim.num_stations = num_stations;
  sim.slipped_fraction = 0.05;
  const PivotSimData d = SimulatePivot(sim, &rng);
  std::string csv = "x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,ax,ay,az,bx,by,bz,cx,cy,cz\n";
  for (const auto& s : d.stations) {
    csv += FormatPose(s.X_W_G);
    for (const auto& m : s.sources_W) {
      char b[96];
      std::snprintf(b, sizeof(b), ",%.6f,%.6f,%.6f", m.x(), m.y(), m.z());
      csv += b;
    }
    csv += "\n";
  }
  HPT_TRY(WriteFileAtomically(dir / "poses.csv", csv));
  std::normal_distribution<double> n(0.0, sim.source_noise_mm);
  std::string pat = "x_mm,y_mm,z_mm\n";
  for (int k = 0; k < 20; ++k) {
    char b[96];
    std::snprintf(b, sizeof(b), "%.6f,%.6f,%.6f\n", sim.pivot_W_mm.x() + n(rng), sim.pivot_W_mm.y() + n(rng),
                  sim.pivot_W_mm.z() + n(rng));
    pat += b;
  }
  HPT_TRY(WriteFileAtomically(dir / "pattern.csv", pat));
  HPT_TRY(WriteYamlAtomically(dir / "truth.yaml", [&](cv::FileStorage& fs) {
    fs << "tip_G_mm" << ToStd(sim.tip_G_mm) << "pivot_W_mm" << ToStd(sim.pivot_W_mm);
  }));
  return num_stations;
}

}  // namespace hpt::calib
