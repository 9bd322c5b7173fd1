#pragma once
/// @file
/// Synthetic pivot procedure: the TOB (three sources, tob_model.h's default triangle) pivoting
/// about its driver tip resting on a fixed point, tilted within a cone, with Gaussian noise on
/// each measured source centre; the measured TOB pose is the rigid fit of the noisy sources.

#include <random>
#include <vector>

#include <Eigen/Core>

#include "hpt/calib/pivot.h"

namespace hpt::calib {

/// Parameters of a simulated pivot data set (mm, deg).
struct PivotSimOptions {
  std::vector<Eigen::Vector3d> sources_G = {{-30.0, 0.0, 0.0}, {15.0, 15.0, 0.0}, {15.0, -15.0, 0.0}};
  Eigen::Vector3d tip_G_mm{1.2, -0.8, -160.0};   ///< True tip in G.
  Eigen::Vector3d pivot_W_mm{400.0, -150.0, 20.0};  ///< True pivot point in W.
  int num_stations = 100;
  double cone_half_angle_deg = 40.0;   ///< Tilt of the TOB w axis from world +z, uniform on the cap.
  double source_noise_mm = 0.25;       ///< Per-axis sigma of each measured source centre.
  double slipped_fraction = 0.0;       ///< Fraction of stations whose tip slipped off the point.
  double min_slip_mm = 5.0;            ///< Slip distance range, mm.
  double max_slip_mm = 10.0;
};

/// A simulated pivot data set.
struct PivotSimData {
  std::vector<PivotStation> stations;  ///< Measured poses (rigid fits) and source centres.
  std::vector<bool> slipped;           ///< Truth: which stations slipped.
};

/// Draws one data set.
PivotSimData SimulatePivot(const PivotSimOptions& options, std::mt19937_64* rng);

}  // namespace hpt::calib
