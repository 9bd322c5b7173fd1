#pragma once
/// @file
/// The driver endpoint tool behind hpt_calibrate_pivot.
///
/// Input CSV, one station per line: the TOB pose X_W_G (x_mm, y_mm, z_mm, rx_rad, ry_rad,
/// rz_rad), optionally followed by the three measured source centres A, B, C in W (9 numbers, mm);
/// with them the refinement fits the sources (sources_G from the TOB geometry), else the poses.
/// Optional pattern CSV: the eq. (10) measurements of the pattern centre P' (x, y, z mm per
/// line), for the paper's averaging (eqs. 11-13), reported beside the least-squares result.
///
/// Output YAML keys: tip_G_mm (G_t_P, the X_G_P translation), tip_G_std_mm, tip_G_algebraic_mm,
/// pivot_W_mm, pivot_W_std_mm, pivot_rms_mm, source_rms_mm (the two residual conventions, not
/// accuracies), orientation_spread_deg, num_stations, num_outliers, station_residual_mm,
/// station_inlier, paper_tip_G_mm / paper_tip_G_std_mm (with a pattern file), solver_summary.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hpt/calib/pivot.h"
#include "hpt/core/expected.h"

namespace hpt::calib {

/// Inputs and outputs of RunPivotCalibration.
struct PivotToolOptions {
  std::filesystem::path poses_csv;
  std::filesystem::path pattern_csv;  ///< Optional (paper's averaging).
  PivotOptions solver;                ///< sources_G defaults to the TOB model's triangle.
  std::filesystem::path out_yaml;
  std::filesystem::path out_plot;     ///< Empty: none.
};

/// What a run produced.
struct PivotToolReport {
  PivotResult result;
  std::optional<PaperAveragingResult> paper;
  std::string text;
};

/// Runs the tool. Errors (nothing written): unreadable file, bad field (file:line, column), the
/// solver's gates (too few stations, spread, scatter).
Expected<PivotToolReport> RunPivotCalibration(const PivotToolOptions& options);

/// Writes a synthetic data set (poses.csv with sources, pattern.csv, truth.yaml) into `dir`.
Expected<int> SynthesizePivotDataset(const std::filesystem::path& dir, int num_stations, std::uint64_t seed);

}  // namespace hpt::calib
