#pragma once
/// @file
/// The PSVS tool behind hpt_calibrate_psvs: board corners seen in both virtual views ->
/// CalibratePsvs -> the PSVS calibration file the vision chain loads
/// (models::SavePsvsCalibration / LoadPsvsCalibration), a residual plot and a report with the
/// mirrors alignment check.
///
/// Corner CSV, one corner per line: view, x_mm, y_mm, uR_px, vR_px, uL_px, vL_px (board point on
/// z = 0 and its measured pixels in the right and left views).

#include <filesystem>
#include <string>

#include "hpt/calib/psvs_calibration.h"
#include "hpt/core/expected.h"

namespace hpt::calib {

/// Inputs and outputs of RunPsvsCalibration.
struct PsvsToolOptions {
  std::filesystem::path corners_csv;
  std::filesystem::path nominal_yaml;  ///< Optional nominal PSVS file (image size, mirror); empty: defaults.
  std::filesystem::path out_yaml;      ///< PSVS calibration file to write.
  std::filesystem::path out_plot;      ///< Empty: none.
};

/// What a run produced.
struct PsvsToolReport {
  PsvsCalibrationResult result;
  std::string text;
};

/// Runs the tool. Errors (nothing written): unreadable file, bad field (file:line, column),
/// fewer than 3 views, solver failure.
Expected<PsvsToolReport> RunPsvsCalibration(const PsvsToolOptions& options);

/// The true PSVS of the synthetic data set (intrinsics in px, distortion, baseline in mm, the
/// two view centres in px): what SynthesizePsvsDataset writes as truth.yaml, and the tests' rig.
models::PsvsCameraConfig SyntheticPsvsTruth();

/// Writes corners.csv (20 views, 0.3 px noise), nominal.yaml (the uncalibrated defaults) and
/// truth.yaml (the true PSVS) into `dir`.
Expected<int> SynthesizePsvsDataset(const std::filesystem::path& dir, std::uint64_t seed);

}  // namespace hpt::calib
