#pragma once
/// @file
/// Synthetic hand-eye stations in the geometry of OpenCV's own calibrateHandEye regression test
/// (modules/calib3d/test/test_calibration_hand_eye.cpp): camera-in-flange rotation 10-50 deg and
/// translation 0.05-0.5 per axis, board-in-world 5-85 deg and 0.5-3.5, flange-in-world 5-45 deg
/// and 0.5-1.5 (random signs), in metres. Noise is added to the rotation vector and translation
/// of each measured pose (board side and, unlike OpenCV's test, also the robot side).

#include <random>
#include <vector>

#include "hpt/core/pose.h"

namespace hpt::calib {

/// Per-component 1-sigma noise added to the simulated measurements (rad, metres).
struct HandEyeSimNoise {
  double camera_rotation_rad = 0.002;
  double camera_translation_m = 0.005;
  double robot_rotation_rad = 0.001;
  double robot_translation_m = 0.001;
};

/// A simulated data set: the truth and the noisy measurements.
struct HandEyeSimData {
  Pose X_F_C;                 ///< True camera in flange (m).
  Pose X_W_B;                 ///< True board in world (m).
  std::vector<Pose> X_W_F;    ///< Measured flange poses.
  std::vector<Pose> X_C_B;    ///< Measured board-in-camera poses.
  std::vector<Pose> X_W_F_true;  ///< True flange poses.
};

/// Draws one data set with `num_poses` stations.
HandEyeSimData SimulateHandEye(int num_poses, const HandEyeSimNoise& noise, std::mt19937_64* rng);

}  // namespace hpt::calib
