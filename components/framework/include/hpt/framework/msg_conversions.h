#pragma once
/// @file
/// Conversions between the wire types' state vectors (hpt::msg::StateVector: mm and degrees,
/// R = Rz(yaw) Ry(pitch) Rx(roll)) and the domain types of hpt::core, and the messages' 6x6
/// covariances (double[36], row by row). The one place DDS shells turn poses into messages and
/// back.

#include <array>

#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/msg/common.h"

namespace hpt::framework {

/// The wire form of a state vector (field by field).
msg::StateVector ToMsg(const StateVector& s);

/// The wire form of a pose (its state vector, mm and degrees).
msg::StateVector PoseToMsg(const Pose& X);

/// The state vector of a wire state vector.
StateVector FromMsg(const msg::StateVector& m);

/// The pose of a wire state vector.
Pose PoseFromMsg(const msg::StateVector& m);

/// A covariance of a message (TobState.cov_g_w, PathPoint.cov_w: row by row), in its units.
Eigen::Matrix<double, 6, 6> CovarianceFromMsg(const std::array<double, 36>& m);

/// The wire form of a covariance (row by row).
std::array<double, 36> CovarianceToMsg(const Eigen::Matrix<double, 6, 6>& c);

}  // namespace hpt::framework
