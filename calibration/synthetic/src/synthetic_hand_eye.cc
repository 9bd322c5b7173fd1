#include "hpt/calib/synthetic_hand_eye.h"

namespace hpt::calib {
namespace {

// A random pose: rotation vector theta * axis (axis components uniform in [-1, 1], as in
// OpenCV's test), translation components uniform with random signs.
Pose RandomPose(std::mt19937_64* rng, double min_deg, double max_deg, double min_t, double max_t) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), ut(min_t, max_t), ua(DegToRad(min_deg), DegToRad(max_deg));
  const Eigen::Vector3d axis(u(*rng), u(*rng), u(*rng));
  const double theta = ua(*rng) * (u(*rng) < 0.0 ? -1.0 : 1.0);
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i) t(i) = ut(*rng) * (u(*rng) < 0.0 ? -1.0 : 1.0);
  return MakePose(RotationExp(theta * axis), t);
}

Pose Perturb(const Pose& X, double s_rot, double s_trans, std::mt19937_64* rng) {
  std::normal_distribution<double> nr(0.0, s_rot), nt(0.0, s_trans);
  const Eigen::Vector3d w = RotationLog(X.linear()) + Eigen::Vector3d(nr(*rng), nr(*rng), nr(*rng));
  const Eigen::Vector3d t = X.translation() + Eigen::Vector3d(nt(*rng), nt(*rng), nt(*rng));
  return MakePose(RotationExp(w), t);
}

}  // namespace

HandEyeSimData SimulateHandEye(int num_poses, const HandEyeSimNoise& noise, std::mt19937_64* rng) {
  HandEyeSimData d;
  d.X_F_C = RandomPose(rng, 10.0, 50.0, 0.05, 0.5);
  d.X_W_B = RandomPose(rng, 5.0, 85.0, 0.5, 3.5);
  for (int i = 0; i < num_poses; ++i) {
    const Pose X_W_F = RandomPose(rng, 5.0, 45.0, 0.5, 1.5);
    const Pose X_C_B = d.X_F_C.inverse() * X_W_F.inverse() * d.X_W_B;
    d.X_W_F_true.push_back(X_W_F);
    d.X_W_F.push_back(Perturb(X_W_F, noise.robot_rotation_rad, noise.robot_translation_m, rng));
    d.X_C_B.push_back(Perturb(X_C_B, noise.camera_rotation_rad, noise.camera_translation_m, rng));
  }
  return d;
}

}  // namespace hpt::calib
