#pragma once
/// @file
/// The PUMA 761 arm: Craig's modified DH model of `docs/alter-link.md` section 3, forward
/// kinematics, the closed-form inverse kinematics with its eight configurations, joint limits,
/// the geometric Jacobian and singularity detection.
///
/// Conventions (written before the code, as the house style asks):
///  - Frames: B is the arm base (the world W of the project unless a base transform is set
///    elsewhere), frames 1..6 are Craig's link frames, F is the flange: X_6_F = TransZ(flange_mm).
///  - Lengths mm, angles radians in every function; config fields carry _deg where they are
///    degrees.
///  - Joints: `PumaJoints` are the VAL joint angles J1..J6 (radians). The DH angles are
///    theta_i = J_i + theta_offset_i with theta_offset = (0, -90, -90, 0, 0, 0) deg by default
///    (the reference: "in DH theta terms J2 and J3 are offset by -90 deg"). So J = 0 puts
///    theta2 = theta3 = -90 deg: the upper arm points up (+z of B) and the forearm continues it,
///    the arm stands straight up. Joint rates are equal in both conventions.
///  - Limits are on J (VAL convention): J1 +-160, J2 +-110, J3 +-135, J4 +-266, J5 +-100,
///    J6 +-266 deg by default.
///
/// DH table (Craig's modified convention, link i uses alpha(i-1), a(i-1), d(i), theta(i)):
///   i=1: 0, 0, 0 | i=2: -90 deg, 0, 0 | i=3: 0, a2=650, d3=190 | i=4: -90 deg, a3=0, d4=600 |
///   i=5: +90 deg, 0, 0 | i=6: -90 deg, 0, 0.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::models {

/// VAL joint angles J1..J6, radians.
using PumaJoints = Eigen::Matrix<double, 6, 1>;

/// The geometric Jacobian of the flange in the base frame: rows (v_x, v_y, v_z) in mm/rad and
/// (w_x, w_y, w_z) in rad/rad, so [v; w] = J * dq (v the velocity of the flange origin).
using PumaJacobian = Eigen::Matrix<double, 6, 6>;

/// The parameters of the arm model; every number is a config value with the reference's default.
struct Puma761Params {
  double a2_mm = 650.0;      ///< upper arm length a(2), mm, > 0
  double d3_mm = 190.0;      ///< shoulder offset d(3), mm
  double a3_mm = 0.0;        ///< forearm offset a(3), mm
  double d4_mm = 600.0;      ///< forearm length d(4), mm, > 0
  double flange_mm = 125.0;  ///< flange beyond the wrist centre along z6, mm, >= 0
  /// theta_i = J_i + theta_offset_deg[i], deg.
  std::array<double, 6> theta_offset_deg{0.0, -90.0, -90.0, 0.0, 0.0, 0.0};
  /// Lower joint limits J1..J6 (VAL), deg; each < the upper limit.
  std::array<double, 6> joint_min_deg{-160.0, -110.0, -135.0, -266.0, -100.0, -266.0};
  /// Upper joint limits J1..J6 (VAL), deg.
  std::array<double, 6> joint_max_deg{160.0, 110.0, 135.0, 266.0, 100.0, 266.0};
  /// Joint speed limits, deg/s, > 0 (simulation defaults of the reference).
  std::array<double, 6> joint_speed_deg_s{90.0, 90.0, 90.0, 180.0, 180.0, 180.0};
  /// Wrist singular when |sin(theta5)| < sin(wrist_singular_deg), deg in (0, 90).
  double wrist_singular_deg = 2.0;
  /// Elbow singular when |a3 sin(theta3) + d4 cos(theta3)| (the distance term that vanishes when
  /// the forearm is aligned with the upper arm) is below this, mm, >= 0.
  double elbow_singular_mm = 10.0;
  /// Shoulder singular when the wrist centre is closer than this to the plane that contains the
  /// J1 axis and the shoulder offset (the two theta1 solutions meet), mm, >= 0.
  double shoulder_singular_mm = 10.0;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("a2_mm", &a2_mm);
    a->Visit("d3_mm", &d3_mm);
    a->Visit("a3_mm", &a3_mm);
    a->Visit("d4_mm", &d4_mm);
    a->Visit("flange_mm", &flange_mm);
    a->Visit("theta_offset_deg", &theta_offset_deg);
    a->Visit("joint_min_deg", &joint_min_deg);
    a->Visit("joint_max_deg", &joint_max_deg);
    a->Visit("joint_speed_deg_s", &joint_speed_deg_s);
    a->Visit("wrist_singular_deg", &wrist_singular_deg);
    a->Visit("elbow_singular_mm", &elbow_singular_mm);
    a->Visit("shoulder_singular_mm", &shoulder_singular_mm);
  }
  /// Every problem at once, each naming its field.
  Status Validate() const;
};

/// One of the eight closed-form branches. The sign definitions are exact; which VAL keyword
/// (LEFTY/RIGHTY, ABOVE/BELOW, FLIP/NOFLIP) each sign carries could not be confirmed without the
/// controller, so no VAL name is claimed.
struct PumaConfiguration {
  /// +1: the wrist centre lies in front of the J1 axis along the arm's plane, r = c1 px + s1 py > 0
  /// (the + root in theta1 = atan2(py, px) - atan2(d3, +-sqrt(px^2 + py^2 - d3^2))).
  int shoulder = 1;
  /// +1: a3 sin(theta3) + d4 cos(theta3) > 0 (the + root in theta3 of Craig's solution).
  int elbow = 1;
  /// +1: sin(theta5) >= 0; -1 is the wrist-flip twin (theta4 + 180, -theta5, theta6 + 180).
  int wrist = 1;

  /// 0..7: 4 * (shoulder < 0) + 2 * (elbow < 0) + (wrist < 0).
  int Index() const { return 4 * (shoulder < 0) + 2 * (elbow < 0) + (wrist < 0); }
  static PumaConfiguration FromIndex(int index);
  bool operator==(const PumaConfiguration&) const = default;
  std::string ToString() const;
};

/// How close a joint set is to each singularity of the arm.
struct PumaSingularities {
  double wrist_sin5 = 1.0;     ///< |sin(theta5)|: 0 when J4 and J6 align
  double elbow_mm = 0.0;       ///< |a3 s3 + d4 c3|, mm: 0 with the forearm aligned to the upper arm
  double shoulder_mm = 0.0;    ///< |c1 px + s1 py| of the wrist centre, mm
  bool wrist = false;          ///< below the wrist threshold
  bool elbow = false;          ///< below the elbow threshold
  bool shoulder = false;       ///< below the shoulder threshold
  bool any() const { return wrist || elbow || shoulder; }
  std::string ToString() const;
};

/// One inverse-kinematics solution.
struct PumaIkSolution {
  PumaJoints q;                 ///< VAL joints, radians
  PumaConfiguration config;     ///< the branch it came from
  bool within_limits = false;   ///< every joint within its limits
};

/// The PUMA 761 arm model. Immutable after construction; all methods are pure and thread-safe.
class Puma761 {
 public:
  /// Validates the parameters (kInvalidConfig naming the field) and builds the model.
  static Expected<Puma761> Create(const Puma761Params& params = {});

  const Puma761Params& params() const { return params_; }

  /// X_B_F for VAL joints q (radians).
  Pose ForwardKinematics(const PumaJoints& q) const;

  /// X_B_i for the six link frames (index 0 is frame 1) and, as index 6, the flange.
  std::array<Pose, 7> LinkFrames(const PumaJoints& q) const;

  /// The DH angles theta_i = J_i + offset_i, radians.
  PumaJoints ToDhTheta(const PumaJoints& q) const;

  /// The closed-form solution of one branch (Craig, sec. 4.7, "PUMA 560" with a3, d3, d4 of this
  /// table; theta2 from the planar two-link equation). J1, J2, J3, J5 are wrapped into (-pi, pi];
  /// J4 and J6 take the 2*pi multiple nearest `near` (or nearest 0), preferring one within limits.
  /// At the wrist singularity (sin theta5 = 0) only theta4 + theta6 is defined: theta4 is kept
  /// at near's value (or 0). Errors: kOutOfRange when the wrist centre is out of reach of the
  /// branch, naming the pose. Limits are not checked here (see `within_limits` of SolveAll).
  Expected<PumaJoints> InverseKinematics(const Pose& X_B_F, const PumaConfiguration& config,
                                         const PumaJoints* near = nullptr) const;

  /// All eight branches (unreachable branches are absent), each flagged within_limits.
  std::vector<PumaIkSolution> SolveAll(const Pose& X_B_F, const PumaJoints* near = nullptr) const;

  /// The solution within limits nearest `current` (sum of squared joint differences), any
  /// configuration. Errors: kOutOfRange when the pose is unreachable or no branch is within
  /// limits (the message lists the violated joints of the nearest branch).
  Expected<PumaIkSolution> SolveNearest(const Pose& X_B_F, const PumaJoints& current) const;

  /// The branch a joint set belongs to.
  PumaConfiguration ConfigurationOf(const PumaJoints& q) const;

  /// Ok when every joint is within its limits; else kOutOfRange naming each joint, its value
  /// and its range in degrees.
  Status CheckLimits(const PumaJoints& q) const;

  /// The geometric Jacobian of the flange origin in B (columns z_i and z_i x (p_F - o_i)).
  PumaJacobian Jacobian(const PumaJoints& q) const;

  /// Singularity measures and flags for q.
  PumaSingularities Singularities(const PumaJoints& q) const;

  /// Joint angles in degrees (convenience for messages and logs).
  static std::array<double, 6> ToDegrees(const PumaJoints& q);
  static PumaJoints FromDegrees(const std::array<double, 6>& q_deg);

 private:
  explicit Puma761(const Puma761Params& params) : params_(params) {}
  Puma761Params params_;
};

}  // namespace hpt::models
