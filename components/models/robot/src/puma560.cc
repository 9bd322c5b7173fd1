#include "hpt/models/puma560.h"

#include "hpt/models/puma_dh.h"

namespace hpt::models {

const StandardDhLink* Puma560::Links() {
  static const StandardDhLink kLinks[6] = {
      {671.8, 0.0, kPi / 2}, {0.0, 431.8, 0.0}, {150.05, 20.3, -kPi / 2},
      {431.8, 0.0, kPi / 2}, {0.0, 0.0, -kPi / 2}, {0.0, 0.0, 0.0}};
  return kLinks;
}

Pose Puma560::ForwardKinematics(const Eigen::Matrix<double, 6, 1>& theta) {
  Pose X = Pose::Identity();
  const StandardDhLink* links = Links();
  for (int i = 0; i < 6; ++i) X = X * StandardDhTransform(theta[i], links[i].d_mm, links[i].a_mm, links[i].alpha_rad);
  return X;
}

}  // namespace hpt::models
