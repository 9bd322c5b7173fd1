#pragma once
/// @file
/// The hand-eye tool behind hpt_calibrate_hand_eye.
///
/// Input CSV (one station per line), either
///   image, x_mm, y_mm, z_mm, rx_rad, ry_rad, rz_rad      robot pose X_W_F + a board image, or
///   x_mm, y_mm, z_mm, rx_rad, ry_rad, rz_rad, x_mm, ..., rz_rad   X_W_F then X_C_B (no images).
/// With images: corners are detected (stations without a board are skipped and counted), the
/// board pose comes from cv::solvePnP with the given camera file, and the AX = YB refinement runs
/// on reprojection error; without images it runs on pose residuals.
///
/// Output YAML keys: X_F_C and X_W_B (4x4, mm), X_F_C_std (rx ry rz rad, x y z mm),
/// X_F_C_axxb (the AX = XB estimate for comparison), reduced_chi2, station_names,
/// station_rotation_residual_deg, station_translation_residual_mm, station_reprojection_rms_px,
/// stations_skipped, solver_summary.

#include <filesystem>
#include <string>
#include <vector>

#include "hpt/calib/hand_eye.h"
#include "hpt/calib/synthetic_board.h"
#include "hpt/core/expected.h"

namespace hpt::calib {

/// Inputs and outputs of RunHandEyeCalibration.
struct HandEyeToolOptions {
  std::filesystem::path poses_csv;    ///< Station file (see above).
  std::filesystem::path images_dir;   ///< Folder of the images named in the CSV (image mode).
  std::filesystem::path camera_yaml;  ///< Camera calibration (image mode).
  ChessboardSpec board;
  HandEyeOptions solver;              ///< Noise sigmas in mm / rad / px.
  std::filesystem::path out_yaml;
  std::filesystem::path out_plot;     ///< Empty: none.
};

/// What a run produced.
struct HandEyeToolReport {
  HandEyeResult result;
  Pose X_F_C_axxb;
  std::vector<std::string> used, skipped;
  std::string text;
};

/// Runs the tool. Errors (nothing written): unreadable CSV / image / camera file (named), a bad
/// CSV field (file:line, column), fewer than 3 usable stations, a degenerate pose set.
Expected<HandEyeToolReport> RunHandEyeCalibration(const HandEyeToolOptions& options);

/// Writes a synthetic image-mode data set into `dir`: view_XX.png, poses.csv, camera.yaml and
/// truth.yaml (X_F_C, X_W_B). Robot poses carry 0.1 mm / 0.0005 rad noise.
Expected<int> SynthesizeHandEyeDataset(const std::filesystem::path& dir, int num_stations, std::uint64_t seed);

}  // namespace hpt::calib
