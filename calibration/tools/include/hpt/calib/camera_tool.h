#pragma once
/// @file
/// The camera calibration tool behind hpt_calibrate_camera: board images from a folder or from a
/// recorded session (recording_input.h) -> corners -> Zhang -> YAML (OpenCV FileStorage) +
/// residual plot (PNG) + a one-screen report.
///
/// Output YAML keys: image_width, image_height, camera_matrix (3x3), distortion_coefficients
/// (1x5, k1 k2 p1 p2 k3), intrinsics_std (fx fy cx cy skew, px), distortion_std, rms_px,
/// sigma_px, num_views, view_names, view_rms_px, views_skipped, view_sigma_px (per used view, its
/// robust noise scale, px), noisy_views (names of views flagged by FlagNoisyViews),
/// num_noisy_views, num_excluded_views (of those, left out of the final solve), num_outliers,
/// num_residuals, num_parameters, solver_summary, detector (the one asked for: auto, template,
/// opencv, opencv_sb), view_detectors (per used view, the detector that found its board),
/// board_cols, board_rows, square_mm.
///
/// The report names the noisy views (with their sigma and the median view sigma) when there are
/// any, and says whether they were excluded. The report's second line counts the boards each detector found; with the default kAuto it also
/// names the images on which the template detector found no board and a fallback did
/// (chessboard_corners.h).

#include <filesystem>
#include <string>
#include <vector>

#include "hpt/calib/chessboard_corners.h"
#include "hpt/calib/recording_input.h"
#include "hpt/calib/synthetic_board.h"
#include "hpt/calib/zhang.h"
#include "hpt/core/expected.h"

namespace hpt::calib {

/// Inputs and outputs of RunCameraCalibration.
struct CameraToolOptions {
  std::filesystem::path images_dir;  ///< Folder of board images (all the same size).
  std::filesystem::path recording;   ///< Or: a recorded session (MCAP); used when not empty.
  RecordingInputOptions recording_input;  ///< Topics and stride for `recording` (robot poses unused).
  ChessboardSpec board;              ///< Inner corners and square size.
  CornerDetector detector = CornerDetector::kAuto;  ///< kAuto: template, then OpenCV's, per image.
  ZhangOptions zhang;                ///< Solver options.
  int min_views = 3;                 ///< Fewer usable views is an error.
  std::filesystem::path out_yaml;    ///< Calibration file to write.
  std::filesystem::path out_plot;    ///< Residual plot (PNG); empty: none.
};

/// What a run produced.
struct CameraToolReport {
  ZhangResult result;
  std::vector<std::string> used;     ///< Image names used, in order.
  std::vector<CornerDetector> used_detectors;  ///< Per used image, the detector that found its board.
  std::vector<std::string> skipped;  ///< Image names without a detected board.
  std::string text;                  ///< The one-screen report.
};

/// Runs the tool. Errors (nothing is written): kNotFound (no folder), kIoError (an unreadable
/// image, named), the recording's errors (see recording_input.h), kInvalidArgument (image sizes differ, naming both; fewer than min_views views
/// with a board, with the skipped count), solver errors; write errors name the file.
Expected<CameraToolReport> RunCameraCalibration(const CameraToolOptions& options);

/// Renders `num_views` board images through `camera` into `dir` (view_00.png ...) plus
/// truth.yaml with the true camera; returns the file count. fill_image: boards that fill the
/// image (RandomViewOptions::fill_image; tilt <= 10 deg, distance from the board and image sizes);
/// combine with render.margin_squares = 0 for a board printed without a margin. Errors name the
/// path; kInvalidArgument when fill_image is asked of a board that cannot fill the image.
Expected<int> SynthesizeCameraDataset(const std::filesystem::path& dir, const PinholeCamera& camera,
                                      const ChessboardSpec& board, int num_views, std::uint64_t seed,
                                      const RenderOptions& render, bool fill_image = false);

/// Writes a PinholeCamera as the camera YAML keys above (for truth files and tests).
Status WriteCameraYaml(const std::filesystem::path& path, const PinholeCamera& camera);

/// Reads camera_matrix, distortion_coefficients, image_width and image_height from a camera YAML.
/// kNotFound / kInvalidArgument naming the file and the missing key.
Expected<PinholeCamera> ReadCameraYaml(const std::filesystem::path& path);

}  // namespace hpt::calib
