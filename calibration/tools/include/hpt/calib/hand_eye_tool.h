#pragma once
/// @file
/// The hand-eye tool behind hpt_calibrate_hand_eye.
///
/// Input CSV (one station per line), either
///   image, x_mm, y_mm, z_mm, rx_rad, ry_rad, rz_rad      robot pose X_W_F + a board image, or
///   x_mm, y_mm, z_mm, rx_rad, ry_rad, rz_rad, x_mm, ..., rz_rad   X_W_F then X_C_B (no images).
/// Or a recorded session (recording_input.h): every image of the grabber's topic with the robot's
/// flange pose interpolated at its instant is a station (images without a bracketing robot state
/// are skipped and counted). With images: corners are detected (stations without a board are skipped and counted), the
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
#include "hpt/calib/recording_input.h"
#include "hpt/calib/synthetic_board.h"
#include "hpt/core/expected.h"

namespace hpt::calib {

/// Inputs and outputs of RunHandEyeCalibration.
struct HandEyeToolOptions {
  std::filesystem::path poses_csv;    ///< Station file (see above).
  std::filesystem::path recording;    ///< Or: a recorded session (MCAP); used when not empty.
  RecordingInputOptions recording_input;  ///< Topics, alignment and stride for `recording`.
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
  std::vector<std::string> used, skipped;  ///< skipped: no board found.
  std::vector<std::string> without_pose;   ///< Recording mode: no robot state bracketed the image.
  std::string text;
};

/// Runs the tool. Errors (nothing written): unreadable CSV / image / camera file (named), the
/// recording's errors (recording_input.h), a bad
/// CSV field (file:line, column), fewer than 3 usable stations, a degenerate pose set.
Expected<HandEyeToolReport> RunHandEyeCalibration(const HandEyeToolOptions& options);

/// Writes a synthetic image-mode data set into `dir`: view_XX.png, poses.csv, camera.yaml and
/// truth.yaml (X_F_C, X_W_B). Robot poses carry 0.1 mm / 0.0005 rad noise.
Expected<int> SynthesizeHandEyeDataset(const std::filesystem::path& dir, int num_stations, std::uint64_t seed);

/// What SynthesizeHandEyeRecording wrote.
struct SyntheticRecordingInfo {
  int stations = 0;                    ///< Board images taken while the robot holds a station.
  int images = 0;                      ///< All image messages.
  int images_without_board = 0;        ///< Frames with no board in view.
  int images_without_robot_state = 0;  ///< Frames before the first robot state.
  int robot_states = 0;                ///< RobotState messages (every 4 ms).
};

/// Writes the same scene as SynthesizeHandEyeDataset as a recorded session `mcap` (through the
/// recorder's SessionRecorder): RobotState on hpt/robot/state every 4 ms while the robot holds
/// each station for 200 ms and moves to the next over 200 ms, one board image (ComplexImageVga on
/// hpt/vision/complex_image_vga) per hold 1.3 ms off a robot cycle, one frame without a board
/// and one before the first robot state; camera.yaml and truth.yaml beside the file.
Expected<SyntheticRecordingInfo> SynthesizeHandEyeRecording(const std::filesystem::path& mcap, int num_stations,
                                                            std::uint64_t seed);

}  // namespace hpt::calib
