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

}  // namespace hpt::framework
