#pragma once
/// @file
/// Conversions between the wire types' state vectors (hpt::msg::StateVector: mm and degrees,
/// R = Rz(yaw) Ry(pitch) Rx(roll)) and the domain types of hpt::core. The one place DDS shells
/// turn poses into messages and back.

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

}  // namespace hpt::framework
