#pragma once
/// @file
/// The virtual operator of the simulated world (the paper's section 6 experiments, run live):
/// it moves the driver tip P of the TOB along a scripted path with a speed profile and a
/// hand-jitter model, and gives the TOB pose X_W_G at any instant.
///
/// Path frame. The path is laid out in a plane frame A (origin at the start pose's tip P0,
/// axes e1, e2 in the plane, e3 normal); `Anchor()` places A in W. The TOB's orientation is held
/// at the start orientation R_W_G0 (plus jitter) while the tip moves, so
///     X_W_G(t) = [R_W_G0 * R_jit(t) | p_W_P(t) + jit_p(t)] * X_G_P^-1,
///     p_W_P(t) = p_W_P0 + R_W_A * q(s(t)),
/// with q(s) the path point at arc length s (mm) in A.
///
/// Paths (in A, mm):
///  - stationary: q = 0 for `hold_start_s`;
///  - trapezium (section 6: b1 = 451, b2 = 361, h = 45, times `scale`): vertices
///    (-b1/2, 0), (b1/2, 0), (b2/2, h), (-b2/2, h) shifted so that the start q = 0 is the midpoint of
///    the long base b1; traced from there to the right, around, and back to the start.
///  - line: along e1 for `line_length_mm` (leaving the robot's reach when long).
/// `length_mm` > 0 cuts the path after that arc length (a short teaching run).
///
/// Speed profile: the operator stops at every vertex (the TOB is turned round a corner by hand):
/// on each segment the speed rises with `accel_mm_s2` to `speed_mm_s`, cruises, and falls to zero
/// at the vertex (a trapezoidal profile; a triangular one on short segments). Before the path the
/// operator holds still for `hold_start_s` and after it for `hold_end_s`.
///
/// Hand jitter: per axis a sum of three sines with seeded random phases at 0.7, 1.9 and 4.3 Hz
/// whose RMS is `jitter_mm` (position, in W) and `jitter_deg` (rotation vector, in G). It is part
/// of the truth (the real hand moves the TOB); it is not measurement noise.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::world {

/// Which scripted path.
enum class OperatorPathKind { kStationary, kTrapezium, kLine };
std::span<const EnumName<OperatorPathKind>> EnumNames(OperatorPathKind);

/// The operator's script.
struct OperatorConfig {
  OperatorPathKind path = OperatorPathKind::kTrapezium;
  double b1_mm = 451.0;           ///< long base, mm > 0 (section 6)
  double b2_mm = 361.0;           ///< short base, mm in (0, b1]
  double h_mm = 45.0;             ///< height, mm > 0
  double scale = 1.0;             ///< factor on every path length, > 0
  double line_length_mm = 300.0;  ///< length of the `line` path, mm > 0
  double length_mm = 0.0;         ///< cut the path after this arc length, mm (0 = whole path)
  double speed_mm_s = 25.0;       ///< cruise speed of the tip, mm/s > 0
  double accel_mm_s2 = 60.0;      ///< acceleration and deceleration, mm/s^2 > 0
  double hold_start_s = 1.5;      ///< still before the path, s >= 0
  double hold_end_s = 1.0;        ///< still after the path, s >= 0
  double jitter_mm = 0.05;        ///< hand jitter RMS per axis, mm >= 0
  double jitter_deg = 0.02;       ///< hand jitter RMS per rotation axis, deg >= 0
  std::uint64_t seed = 7;         ///< jitter phases

  template <typename A>
  void Serialize(A* a) {
    a->Visit("path", &path);
    a->Visit("b1_mm", &b1_mm);
    a->Visit("b2_mm", &b2_mm);
    a->Visit("h_mm", &h_mm);
    a->Visit("scale", &scale);
    a->Visit("line_length_mm", &line_length_mm);
    a->Visit("length_mm", &length_mm);
    a->Visit("speed_mm_s", &speed_mm_s);
    a->Visit("accel_mm_s2", &accel_mm_s2);
    a->Visit("hold_start_s", &hold_start_s);
    a->Visit("hold_end_s", &hold_end_s);
    a->Visit("jitter_mm", &jitter_mm);
    a->Visit("jitter_deg", &jitter_deg);
    a->Visit("seed", &seed);
  }
  /// Every problem at once, by field name.
  Status Validate() const;
};

/// The operator at one instant.
struct OperatorSample {
  Pose X_W_G = Pose::Identity();  ///< the TOB
  Pose X_W_P = Pose::Identity();  ///< the driver tip (X_W_G * X_G_P)
  int segment = 0;                ///< path segment index (0 during the first hold)
  bool done = false;              ///< past the path and the final hold
};

/// The scripted operator. Immutable after Create and Anchor.
class VirtualOperator {
 public:
  static Expected<VirtualOperator> Create(const OperatorConfig& config);

  /// Places the path: the TOB starts at `X_W_G0`; the plane's axes e1, e2 are the columns 0, 1 of
  /// `R_W_A` (e3 its normal); `X_G_P` is the tip in G (eq. 9).
  void Anchor(const Pose& X_W_G0, const Eigen::Matrix3d& R_W_A, const Pose& X_G_P);

  /// The operator `t_s` seconds after the start (t < 0 is the start pose).
  OperatorSample At(double t_s) const;

  /// Total script duration (holds included), s.
  double duration_s() const { return duration_s_; }
  /// The path's vertices in A (mm, z = 0), first the start.
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  /// Path length, mm (after the cut).
  double length_mm() const { return total_length_mm_; }

 private:
  explicit VirtualOperator(const OperatorConfig& c) : config_(c) {}
  struct Segment {
    Eigen::Vector3d a, b;  // in A
    double length_mm = 0, t0_s = 0, duration_s = 0, v_peak = 0, t_acc = 0;
  };
  double DistanceAt(const Segment& s, double tau) const;

  OperatorConfig config_;
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<Segment> segments_;
  double duration_s_ = 0;
  double total_length_mm_ = 0;
  Pose X_W_G0_ = Pose::Identity();
  Eigen::Matrix3d R_W_A_ = Eigen::Matrix3d::Identity();
  Pose X_G_P_ = Pose::Identity();
  Pose X_P_G_ = Pose::Identity();
  std::array<std::array<double, 3>, 6> phases_{};  // [axis][harmonic]
};

}  // namespace hpt::world
