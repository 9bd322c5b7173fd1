#pragma once
/// @file
/// The TOB tracker algorithm (section 4 of the paper, steps 6-10): identifies A, B, C among the
/// triangulated points, builds u, v, w by eq. (7) and X_C_G by eq. (8), composes
/// X_W_G = X_W_F * X_F_C * X_C_G with the flange pose interpolated at the image's capture time,
/// the tip X_W_P = X_W_G * X_G_P (eq. 9), and the state vectors (mm, deg, Z-Y-X).
///
/// Tilted-disc bias. The blob centroid is the centroid of the imaged disc area, not the image
/// of the disc centre that eq. (4) wants; for a tilted disc they differ by 0.01-0.03 px. With
/// `bias_iterations` > 0 the tracker predicts that offset for every source and view from its
/// pose estimate (models::ImageDisc: exact distorted boundary, Green's theorem), subtracts it
/// from the measured centroids, re-triangulates and rebuilds the pose, and repeats.
///
/// Uncertainty. The position covariance of G is the mean of the three point covariances / 3
/// (independent points); the angle covariance (rotation vector of the error, in C, rad^2) and
/// the tip covariance come from a numerical Jacobian of eq. (7) and eq. (9) with respect to the
/// nine point coordinates.
///
/// With one or two sources the output is the mean of the seen points, flagged position-only;
/// with none (or a triangle that does not match the TOB) it is lost. Nothing throws.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/core/time.h"
#include "hpt/models/psvs_camera.h"
#include "hpt/models/tob_model.h"

namespace hpt::tob_tracker {

/// Which flange pose composes X_W_G.
enum class FlangeMode {
  kInterpolate,  ///< interpolated at the image capture time (docs/architecture.md section 2)
  kLatest,       ///< the newest pose received
};
std::span<const EnumName<FlangeMode>> EnumNames(FlangeMode);

/// Timestamped flange poses X_W_F, oldest first, bounded.
class FlangePoseHistory {
 public:
  explicit FlangePoseHistory(std::size_t capacity = 64) : capacity_(capacity) {}
  /// Appends a pose; a stamp not after the newest is refused (false) and nothing changes.
  bool Add(TimeNs stamp_ns, const Pose& X_W_F);
  /// The pose at `stamp_ns`: interpolated between the two neighbours (linear translation,
  /// slerp); at most `max_extrapolation_ns` beyond either end of the history, extrapolated at the
  /// constant velocity of the two end samples (translation linear in time, rotation R_a Exp(s
  /// Log(R_a^T R_b))), or held at the end pose when there is one sample only or the two end
  /// samples lie more than kMaxVelocityBaseNs apart; nullopt further out or when empty (the one
  /// meaning of "no flange pose near the capture time").
  std::optional<Pose> At(TimeNs stamp_ns, TimeNs max_extrapolation_ns) const;
  /// Stamp of the newest pose, if any.
  std::optional<TimeNs> NewestStamp() const;
  /// Two samples further apart than this give no velocity to extrapolate with, ns (0.1 s: more
  /// than three ALTER cycles).
  static constexpr TimeNs kMaxVelocityBaseNs = 100'000'000;
  /// The newest pose, if any.
  std::optional<Pose> Latest() const;
  std::size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    TimeNs stamp_ns;
    Pose X_W_F;
  };
  std::size_t capacity_;
  std::deque<Sample> samples_;
};

/// Tracker configuration.
struct TobTrackerConfig {
  models::PsvsCameraConfig camera;   ///< needed for the tilted-disc bias correction
  models::TobModelConfig tob;        ///< sources, disc size, tip X_G_P
  Eigen::Vector3d x_f_c_mm{0.0, 0.0, 0.0};       ///< hand-eye X_F_C translation, mm
  Eigen::Vector3d x_f_c_ypr_deg{0.0, 0.0, 0.0};  ///< hand-eye X_F_C yaw, pitch, roll, deg
  FlangeMode flange_mode = FlangeMode::kInterpolate;  ///< interpolate | latest
  /// Accepted gap beyond the flange history, ms, >= 0. Robot states are stamped at the
  /// controller's sampling instant, 17.15 ms before the STATUS reaches the adapter at 38 400 bps
  /// (alter_adapter.h), and a camera triggered by a robot state exposes after that: 48 ms keeps
  /// the 30 ms of slack past the reception that the reception stamps had.
  double max_flange_extrapolation_ms = 48.0;
  double max_side_error_mm = 3.0;    ///< identification gate: RMS side mismatch, mm, > 0
  int bias_iterations = 2;           ///< tilted-disc bias correction passes, [0, 10] (0 = off)
  /// Centroid noise, sensor px, > 0: the covariance of the bias-corrected points (times each
  /// point's sigma_scale); the same calibrated value as the triangulator's.
  double centroid_sigma_px = 0.0045;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("camera", &camera);
    a->Visit("tob", &tob);
    a->Visit("x_f_c_mm", &x_f_c_mm);
    a->Visit("x_f_c_ypr_deg", &x_f_c_ypr_deg);
    a->Visit("flange_mode", &flange_mode);
    a->Visit("max_flange_extrapolation_ms", &max_flange_extrapolation_ms);
    a->Visit("max_side_error_mm", &max_side_error_mm);
    a->Visit("bias_iterations", &bias_iterations);
    a->Visit("centroid_sigma_px", &centroid_sigma_px);
  }
  Status Validate() const;
};

/// One triangulated source as the tracker needs it (the triangulator's output, or a StereoPoint
/// message): the point, its covariance and the rectified pixel pair it came from.
struct PointObservation {
  Eigen::Vector3d p_C_mm = Eigen::Vector3d::Zero();   ///< mm, in C
  Eigen::Matrix3d cov_mm2 = Eigen::Matrix3d::Identity() * 0.01;  ///< mm^2
  models::StereoPixels rectified;   ///< pixels fed to eq. (4) (undistorted when the switch is on)
  /// The factor on the centroid sigma behind cov_mm2 (StereoPoint::sigma_scale, >= 1): the bias
  /// correction re-propagates centroid_sigma_px * sigma_scale.
  double sigma_scale = 1.0;
};

/// Outcome class (the TobState message's status).
enum class TobStatus { kFull = 1, kPositionOnly = 2, kLost = 3 };

/// The TOB estimate of one complex image.
struct TobEstimate {
  TobStatus status = TobStatus::kLost;
  int sources_seen = 0;                 ///< points used, 0..3
  std::uint32_t source_mask = 0;        ///< bit 0 A, bit 1 B, bit 2 C (full pose only)
  TimeNs stamp_ns = 0;                  ///< capture time of the image
  Pose X_C_G = Pose::Identity();        ///< eq. (8); position-only: translation = mean of the points
  Pose X_C_P = Pose::Identity();        ///< X_C_G * X_G_P (full pose only)
  /// A flange pose was available at stamp_ns. False: X_W_F, X_W_G, X_W_P and w_f, w_g, w_p are
  /// the identity / zero and meaningless (the wire status kTobNoWorldPose, see TobStatusCode).
  bool world_valid = false;
  Pose X_W_F = Pose::Identity();        ///< the flange pose used
  Pose X_W_G = Pose::Identity();        ///< X_W_F * X_F_C * X_C_G
  Pose X_W_P = Pose::Identity();        ///< X_W_G * X_G_P (eq. 9)
  StateVector c_g, c_p, w_g, w_p, w_f;  ///< the state vectors of the poses above (mm, deg)
  Eigen::Matrix3d position_cov_C_mm2 = Eigen::Matrix3d::Zero();  ///< of G (or the mean point), in C
  Eigen::Matrix3d angle_cov_C_rad2 = Eigen::Matrix3d::Zero();    ///< of the rotation error vector, in C
  Eigen::Matrix3d tip_cov_C_mm2 = Eigen::Matrix3d::Zero();       ///< of P, in C
  Eigen::Vector3d position_sigma_mm = Eigen::Vector3d::Zero();   ///< sqrt of the diagonal, in C
  double side_rms_mm = 0.0;             ///< identification side-length mismatch
  std::string note;                     ///< why position-only or lost
};

/// The covariance of G's pose in W, [position mm; rotation error rad] with R_true = Exp(d) R
/// (path_store/uncertainty.h): the estimate's camera-frame covariances turned by R_W_C, the
/// rotation of X_W_F * X_F_C (a perturbation in C is R_W_C times it in W); position and rotation
/// uncorrelated (G's origin is the sources' centre). Zero without a world pose.
Eigen::Matrix<double, 6, 6> PoseCovarianceInW(const TobEstimate& e, const Pose& X_F_C);

/// The algorithm: keeps the flange history; everything else is per frame.
class TobTracker {
 public:
  static Expected<TobTracker> Create(const TobTrackerConfig& config);

  const TobTrackerConfig& config() const { return config_; }
  const models::TobModel& tob() const { return tob_; }
  const Pose& X_F_C() const { return X_F_C_; }

  /// Records a flange pose (robot/state); out-of-order stamps are ignored (returns false).
  bool AddFlangePose(TimeNs stamp_ns, const Pose& X_W_F) { return history_.Add(stamp_ns, X_W_F); }

  /// Estimates the TOB from the points of one complex image captured at `stamp_ns`.
  TobEstimate Process(TimeNs stamp_ns, std::span<const PointObservation> points) const;

  /// Eq. (7)-(8) and the uncertainty for three identified points (A, B, C order), no bias
  /// correction and no world pose; exposed for tests.
  TobEstimate EstimateFromIdentified(const std::array<PointObservation, 3>& abc) const;

 private:
  TobTracker(const TobTrackerConfig& config, models::PsvsCamera camera, models::TobModel tob);
  void Finish(TimeNs stamp_ns, TobEstimate* e) const;

  TobTrackerConfig config_;
  models::PsvsCamera camera_;
  models::TobModel tob_;
  Pose X_F_C_;
  FlangePoseHistory history_;
};

}  // namespace hpt::tob_tracker
