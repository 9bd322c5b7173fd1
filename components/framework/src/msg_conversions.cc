#include "hpt/framework/msg_conversions.h"

namespace hpt::framework {

msg::StateVector ToMsg(const StateVector& s) {
  msg::StateVector m;
  m.x_mm(s.x_mm);
  m.y_mm(s.y_mm);
  m.z_mm(s.z_mm);
  m.yaw_deg(s.yaw_deg);
  m.pitch_deg(s.pitch_deg);
  m.roll_deg(s.roll_deg);
  return m;
}

msg::StateVector PoseToMsg(const Pose& X) { return ToMsg(ToStateVector(X)); }

StateVector FromMsg(const msg::StateVector& m) {
  return {m.x_mm(), m.y_mm(), m.z_mm(), m.yaw_deg(), m.pitch_deg(), m.roll_deg()};
}

Pose PoseFromMsg(const msg::StateVector& m) { return ToPose(FromMsg(m)); }

Eigen::Matrix<double, 6, 6> CovarianceFromMsg(const std::array<double, 36>& m) {
  return Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.data());
}

std::array<double, 36> CovarianceToMsg(const Eigen::Matrix<double, 6, 6>& c) {
  std::array<double, 36> m;
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.data()) = c;
  return m;
}

}  // namespace hpt::framework
