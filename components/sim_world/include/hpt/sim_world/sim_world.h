#pragma once
/// @file
/// The simulated world: a virtual operator moves the TOB (or its driver tip P) along a scripted
/// path with a speed profile and a hand-jitter model, and the world reports the true X_W_G and
/// X_W_P at any simulated time (docs/architecture.md section 4, the paper's section 6 experiments).
///
/// Frames: W world, G the TOB frame (eqs. 7-8), P the driver tip (eq. 9, X_W_P = X_W_G * X_G_P,
/// P parallel to G). Lengths mm, angles deg in configs, radians inside, time s (TimeNs at the API).
///
/// Scripts (each a sequence of segments: dwell, straight line, circular arc):
///  - stationary: the paper's real TOB state (236.132, 1248.772, 85.284) mm, yaw -2.598,
///    pitch -0.883, roll -4.535 deg, for `duration_s`.
///  - arc (section 6): centre (147.5, 1378.5, 448.0) mm, radius 246 mm, base angle from +50 to
///    -50 deg. Choice (the paper does not say): the rotating base turns about the vertical z_W
///    axis, so the arc lies in the horizontal plane z = 448 mm; base angle a puts G at
///    centre + r (sin a, -cos a, 0) (a = 0 is the point nearest the robot, at -y). The TOB faces
///    up (+z_W, toward the camera above) and keeps its orientation (the paper's Figure 8d shows
///    angle changes below +-1.5 deg, so the TOB did not turn with the base);
///    `rotate_with_base` turns its yaw with the base instead.
///  - trapezium (section 6): b1 = 451, b2 = 361, h = 45 mm, isosceles, traced by the tip P in the
///    horizontal plane z = centre.z (the long base b1 along x_W nearest the robot, at -y), the
///    TOB facing up, driven corner to corner counter-clockwise seen from above, with a dwell at
///    each vertex (an operator stops at a corner). `trapezium_start` corner: from the -x end of
///    b1 round to it; base_midpoint: from the midpoint of b1 toward +x, round, and back to the
///    midpoint (the same 939 mm, with the arm's sideways travel halved).
///  - line: the tip P from `line_start_mm` along `line_direction` for `line_length_mm`.
///  - csv: timed poses of G (or P), linearly interpolated in time (slerp for the rotation).
///
/// Shaping, applied in this order:
///  - `scale` multiplies the geometry about the script's start point (arc radius, trapezium
///    sides, line length, csv positions; the start point and every orientation stay; the
///    speed profile then runs over the scaled lengths, while csv rows keep their times);
///  - `length_mm` > 0 cuts the motion after that arc length of the driven point (a short run;
///    the operator comes to rest at the cut with the usual deceleration).
///
/// Placement: the script is written at the paper's fixed world coordinates. `Place(X_W_G_start)`
/// moves the whole script rigidly, X_W_G'(t) = X_place * X_W_G(t) with
/// X_place = X_W_G_start * X_W_G(0)^-1 (the same for P), so that the TOB starts at X_W_G_start
/// and the path keeps its relation to the TOB: its plane, directions and distances seen in the
/// TOB's start frame G0 are those of the script (the live world places the script at the
/// controller's desired point in front of the camera). The jitter is added after the placement.
///
/// Speed profile of each line or arc segment: trapezoidal velocity (accelerate at accel_mm_s2 to
/// speed_mm_s, cruise, decelerate to rest; a triangle when the segment is too short to reach
/// cruise speed).
///
/// Hand jitter (seeded): each of the three position and three angle components is a sum of
/// `components` sinusoids with frequencies uniform in [0.1, band_hz] Hz, random phases and
/// amplitudes sigma * sqrt(2 / components): a band-limited, nearly Gaussian process with RMS
/// sigma (position_sigma_mm per axis, angle_sigma_deg per axis of a rotation vector applied in
/// W). Zero by default (accuracy tests); a steady human hand is about 0.3 mm and 0.2 deg at 1-3 Hz.
/// The jitter is a pure function of time, so the world is deterministic and can be queried at
/// any instant in any order.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/time.h"

namespace hpt::sim_world {

/// Which script the operator follows.
enum class Script { kStationary, kArc, kTrapezium, kCsv, kLine };
std::span<const EnumName<Script>> EnumNames(Script);

/// Where the trapezium's tip starts (and ends).
enum class TrapeziumStart { kCorner, kBaseMidpoint };
std::span<const EnumName<TrapeziumStart>> EnumNames(TrapeziumStart);

/// Which frame the script drives (the other follows through X_G_P).
enum class Driven { kG, kP };
std::span<const EnumName<Driven>> EnumNames(Driven);

/// Trapezoidal velocity profile of one segment.
struct SpeedProfileConfig {
  double speed_mm_s = 30.0;     ///< cruise speed along the path, mm/s, > 0
  /// Acceleration and deceleration, mm/s^2, > 0. A gentle hand: the path store combines the
  /// frames of a window by their mean at their mean time, exact at constant velocity and biased
  /// by about accel * window^2 / 24 while accelerating (0.08 mm at 25 mm/s^2 and 280 ms).
  double accel_mm_s2 = 25.0;
  double vertex_dwell_s = 0.4;  ///< rest at each vertex of a polyline, s, >= 0

  template <typename A>
  void Serialize(A* a) {
    a->Visit("speed_mm_s", &speed_mm_s);
    a->Visit("accel_mm_s2", &accel_mm_s2);
    a->Visit("vertex_dwell_s", &vertex_dwell_s);
  }
  Status Validate() const;
};

/// Hand jitter (see the file comment).
struct JitterConfig {
  double position_sigma_mm = 0.0;  ///< RMS per axis, mm, >= 0
  double angle_sigma_deg = 0.0;    ///< RMS per rotation-vector axis, deg, >= 0
  double band_hz = 3.0;            ///< highest frequency, Hz, > 0.1
  int components = 16;             ///< sinusoids per axis, [1, 256]
  std::uint64_t seed = 1;          ///< RNG seed of frequencies and phases

  template <typename A>
  void Serialize(A* a) {
    a->Visit("position_sigma_mm", &position_sigma_mm);
    a->Visit("angle_sigma_deg", &angle_sigma_deg);
    a->Visit("band_hz", &band_hz);
    a->Visit("components", &components);
    a->Visit("seed", &seed);
  }
  Status Validate() const;
};

/// The operator and the script.
struct SimWorldConfig {
  Script script = Script::kStationary;
  /// Driver tip P in G (X_G_P translation), mm (the TOB model's tip_mm).
  Eigen::Vector3d tip_mm{0.0, 0.0, -120.0};
  /// TOB orientation (yaw, pitch, roll of R_W_G), deg, for every scripted path (not csv); the
  /// default is the paper's stationary TOB (Table 1).
  Eigen::Vector3d tob_ypr_deg{-2.598, -0.883, -4.535};
  /// Rest before the motion starts, s, >= 0 (the robot's initial approach; not part of the path).
  double start_dwell_s = 1.0;
  /// Rest after the motion ends, s, >= 0.
  double end_dwell_s = 0.5;
  /// stationary: the TOB position (G), mm, and the duration, s > 0.
  Eigen::Vector3d stationary_mm{236.132, 1248.772, 85.284};
  double stationary_duration_s = 3.0;
  /// arc: centre, radius (> 0), base angles (deg, different), and whether the TOB turns with the base.
  Eigen::Vector3d arc_centre_mm{147.5, 1378.5, 448.0};
  double arc_radius_mm = 246.0;
  double arc_start_deg = 50.0;
  double arc_end_deg = -50.0;
  bool rotate_with_base = false;
  /// trapezium: centre of its bounding box (the tip's plane), long base b1, short base b2, height h (mm > 0, b2 < b1).
  Eigen::Vector3d trapezium_centre_mm{236.0, 1248.0, -35.0};
  double trapezium_b1_mm = 451.0;
  double trapezium_b2_mm = 361.0;
  double trapezium_h_mm = 45.0;
  TrapeziumStart trapezium_start = TrapeziumStart::kCorner;
  /// line: the tip's start (mm), direction (any non-zero length; normalised) and length (mm > 0).
  Eigen::Vector3d line_start_mm{236.0, 1248.0, -35.0};
  Eigen::Vector3d line_direction{1.0, 0.0, 0.0};
  double line_length_mm = 300.0;
  /// Factor on the script's geometry about its start point, > 0 (see the file comment).
  double scale = 1.0;
  /// Cut the motion after this arc length of the driven point, mm, >= 0 (0 = the whole path).
  double length_mm = 0.0;
  /// csv: the file (columns time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg with a header) and
  /// the frame its poses give.
  std::string csv_file;
  Driven csv_of = Driven::kG;
  SpeedProfileConfig speed;
  JitterConfig jitter;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("script", &script);
    a->Visit("tip_mm", &tip_mm);
    a->Visit("tob_ypr_deg", &tob_ypr_deg);
    a->Visit("start_dwell_s", &start_dwell_s);
    a->Visit("end_dwell_s", &end_dwell_s);
    a->Visit("stationary_mm", &stationary_mm);
    a->Visit("stationary_duration_s", &stationary_duration_s);
    a->Visit("arc_centre_mm", &arc_centre_mm);
    a->Visit("arc_radius_mm", &arc_radius_mm);
    a->Visit("arc_start_deg", &arc_start_deg);
    a->Visit("arc_end_deg", &arc_end_deg);
    a->Visit("rotate_with_base", &rotate_with_base);
    a->Visit("trapezium_centre_mm", &trapezium_centre_mm);
    a->Visit("trapezium_b1_mm", &trapezium_b1_mm);
    a->Visit("trapezium_b2_mm", &trapezium_b2_mm);
    a->Visit("trapezium_h_mm", &trapezium_h_mm);
    a->Visit("trapezium_start", &trapezium_start);
    a->Visit("line_start_mm", &line_start_mm);
    a->Visit("line_direction", &line_direction);
    a->Visit("line_length_mm", &line_length_mm);
    a->Visit("scale", &scale);
    a->Visit("length_mm", &length_mm);
    a->Visit("csv_file", &csv_file);
    a->Visit("csv_of", &csv_of);
    a->Visit("speed", &speed);
    a->Visit("jitter", &jitter);
  }
  /// Every problem at once, each naming its field and value (kInvalidConfig).
  Status Validate() const;
};

/// s(t) of a trapezoidal velocity profile over `length_mm`.
class TrapezoidalProfile {
 public:
  /// length >= 0, speed > 0, accel > 0 (checked by the config).
  TrapezoidalProfile(double length_mm, double speed_mm_s, double accel_mm_s2);
  double duration_s() const { return duration_s_; }
  /// Distance travelled at t (clamped to [0, duration]), mm.
  double DistanceAt(double t_s) const;
  /// Speed at t, mm/s.
  double SpeedAt(double t_s) const;

 private:
  double length_mm_, accel_, v_peak_, t_acc_, t_cruise_, duration_s_;
};

/// One timed pose of a CSV operator path.
struct TimedPose {
  double time_s = 0.0;
  Pose X = Pose::Identity();
};

/// Parses the CSV operator path (header line, then time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,
/// roll_deg; times strictly increasing). Errors: kProtocolError naming `source`, the line, the
/// column and the value.
Expected<std::vector<TimedPose>> ParsePoseCsv(std::string_view text, std::string_view source);

/// Where a seeded run places the scene in the rig, drawn uniformly from `seed`: what a run keeps
/// the same in every frame, so that one run is one draw of it (the Monte Carlo of
/// docs/validation.md draws it anew per seed). Offsets to add to the configured values:
///  - the arm's base in W, within +-0.5 mm and +-0.05 deg per axis: the flange poses then round
///    to the robot state's 0.01 mm and 0.001 deg differently;
///  - the desired point D in C (PbvsConfig::offset_mm and offset_deg), within +-1 mm and
///    +-0.5 deg: the servo holds the TOB at another place in the image, with another pixel-phase
///    bias of its centroids.
struct ScenePlacement {
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d desired_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d desired_deg = Eigen::Vector3d::Zero();
};
ScenePlacement DrawScenePlacement(std::uint64_t seed);

/// The world's truth at one instant.
struct TruthSample {
  TimeNs stamp_ns = 0;             ///< the simulated instant
  Pose X_W_G = Pose::Identity();   ///< the true TOB frame
  Pose X_W_P = Pose::Identity();   ///< the true driver tip (eq. 9)
  int segment = 0;                 ///< index of the script segment (0 = the start dwell)
  bool moving = false;             ///< the operator is inside the motion (after the start dwell, before the end dwell)
  bool done = false;               ///< past the end of the script
};

/// The simulated world. Immutable after Create and Place; At() is const, pure and never throws.
class SimWorld {
 public:
  /// Validates the config and builds the script (reads the CSV for Script::kCsv: kNotFound,
  /// kProtocolError naming the line).
  static Expected<SimWorld> Create(const SimWorldConfig& config);

  /// The truth at `t_ns` (simulated time from the script's start; before 0 the start pose,
  /// after the end the end pose with done set).
  TruthSample At(TimeNs t_ns) const;
  /// Moves the whole script rigidly so that the TOB starts (without jitter) at `X_W_G_start`
  /// (see the file comment). Each call replaces the previous placement. Not concurrent with At().
  void Place(const Pose& X_W_G_start);
  /// The TOB's start pose without jitter (after the placement, if any).
  Pose StartPose() const;
  /// Total script time including the dwells, s.
  double duration_s() const { return duration_s_; }
  /// Start and end of the motion, s (start_dwell_s and duration - end_dwell_s).
  double motion_start_s() const { return motion_start_s_; }
  double motion_end_s() const { return motion_end_s_; }
  /// Length of the driven point's path, mm (after scale and cut).
  double path_length_mm() const { return path_length_mm_; }
  const SimWorldConfig& config() const { return config_; }
  /// X_G_P of the config.
  Pose X_G_P() const;

  /// A segment of the script (internal; exposed for tests of the shapes), in the script's
  /// coordinates (before the placement).
  struct Segment {
    enum class Kind { kDwell, kLine, kArc, kSamples } kind = Kind::kDwell;
    double t0_s = 0.0;         ///< start time
    double duration_s = 0.0;
    Eigen::Vector3d a = Eigen::Vector3d::Zero();  ///< line start / dwell point / arc centre
    Eigen::Vector3d b = Eigen::Vector3d::Zero();  ///< line end
    double radius_mm = 0.0, angle0_rad = 0.0, angle1_rad = 0.0;  ///< arc
    double length_mm = 0.0;
  };
  const std::vector<Segment>& segments() const { return segments_; }

 private:
  SimWorld() = default;
  /// Shaping of the built segments (before their start times are set): `scale` about the start
  /// point, and the cut after `length_mm` of motion.
  void ScaleAboutStart(double k);
  void CutAfter(double length_mm);
  /// The driven frame's pose without jitter at t (s), and the segment index.
  Pose Nominal(double t_s, int* segment) const;
  Pose Jitter(double t_s) const;

  SimWorldConfig config_;
  std::vector<Segment> segments_;
  std::vector<TimedPose> samples_;
  Eigen::Matrix3d R_W_G_ = Eigen::Matrix3d::Identity();
  bool driven_tip_ = false;
  bool placed_ = false;
  Pose X_place_ = Pose::Identity();  // the rigid placement (identity and unused until Place)
  double arc_end_rad_ = 0.0;         // the arc's last base angle (after the cut)
  double duration_s_ = 0.0;
  double motion_start_s_ = 0.0;
  double motion_end_s_ = 0.0;
  double path_length_mm_ = 0.0;
  // Jitter: per component (6) per sinusoid: frequency (Hz), phase (rad), amplitude.
  struct Sinusoid {
    double f_hz, phase, amplitude;
  };
  std::array<std::vector<Sinusoid>, 6> jitter_;
};

}  // namespace hpt::sim_world
