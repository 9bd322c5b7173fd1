#pragma once
/// @file
/// The pseudo stereo vision system (PSVS) camera model: section 2 of the paper (Pachidis 2005),
/// equations (1)-(6), and docs/architecture.md section 3.
///
/// Conventions (written down before the code):
///  - C is the real camera frame: origin at the optical centre, z along the optical axis (forward),
///    x to the right in the image (increasing u), y down (increasing v). Lengths in mm.
///  - Pixel (0, 0)'s centre is at coordinate (0, 0), as in OpenCV.
///  - The real camera has intrinsics A = [a_u c u0; 0 a_v v0; 0 0 1] (eq. 1) and OpenCV's lens
///    distortion (k1, k2, p1, p2, k3) applied in the real camera's normalised coordinates about
///    (u0, v0). Both virtual views are imaged through that one lens, so distortion acts on the
///    complex image as a whole.
///  - The two virtual cameras are parallel to C (eq. 3): the right one R at (b/2, 0, -b/2), the
///    left one L at (-b/2 - m, 0, -b/2 + l), both with scale factors a_u, a_v and skew c of the
///    real camera and their own image centres (u0R, v0R), (u0L, v0L).
///  - "Ideal" pixels are complex-image pixels without lens distortion; "distorted" pixels are
///    what the sensor records. A point P in C projects into a view V as
///      x_n = (x_P - x0V) / (z_P - z0V),  y_n = (y_P - y0V) / (z_P - z0V),
///      u = u0V + a_u x_n + c y_n,          v = v0V + a_v y_n.
///    With c = 0 this is exactly the inverse of eqs. (2) and (4); with c != 0 the skew is removed
///    from u (u - c (v - v0V) / a_v) before eq. (4) is applied.
///  - The left virtual camera sits at negative x, so with equal view centres a point's left-view
///    image lies at larger u: the disparity (uL - u0L) - (uR - u0R) is positive.

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"

namespace hpt::models {

/// The parallel displacement m and the axial shift l of the left virtual camera caused by
/// refraction in the beam splitter, mm (eqs. 5-6).
struct RefractionOffsets {
  double m_mm = 0.0;  ///< displacement of the left virtual optical axis along x, eq. (5)
  double l_mm = 0.0;  ///< shift of the left optical centre along the optical axis, eq. (6)
};

/// Eqs. (5)-(6): m = d cos(w1 + th_r) / cos(th_r),
/// l = d / cos(th_r) * (1 - sin(w1 + th_r) + cos(w1 + th_r) tan(w1)),
/// where w1 = `mirror_angle_deg` is the angle between the optical axis and the mirror plane,
/// th_i = 90 deg - w1 the incidence angle and th_r the refraction angle from Snell's law,
/// n_air sin(th_i) = n_glass sin(th_r). With d = 1 mm, n_glass = 1.5, n_air = 1 and w1 = 45 deg
/// (then th_i = 45 deg too) this gives m = 0.3292 mm and l = 0.3780 mm, the paper's numbers.
/// Preconditions (checked by the config): d >= 0, n_glass >= n_air > 0, 0 < w1 < 90 deg.
RefractionOffsets ComputeRefractionOffsets(double thickness_mm, double n_glass, double n_air,
                                           double mirror_angle_deg);

/// One pinhole camera of an ordinary parallel stereo pair (eq. 2), or one virtual PSVS view.
/// Its axes are parallel to C; `centre_mm` is its optical centre (x0, y0, z0) in C.
struct ParallelCamera {
  double a_u_px = 1000.0;  ///< scale factor along u, px
  double a_v_px = 1000.0;  ///< scale factor along v, px
  double skew_px = 0.0;    ///< skew c of the image axes, px (0 in eq. 2)
  double u0_px = 319.5;    ///< image centre column, px
  double v0_px = 239.5;    ///< image centre row, px
  Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero();  ///< optical centre in C, mm

  /// Ideal pixel (u, v) of a point in C; nullopt when the point is not in front of the camera
  /// (z - z0 <= 1e-9 mm).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_C_mm) const;
};

/// Eq. (2): the point seen at ideal pixel `right_px` by `right` and at `left_px` by `left`, for
/// two parallel cameras displaced along x (the general form the paper gives for an ordinary
/// stereo pair). Skew is removed first. x and z come from the u coordinates; y is the mean of
/// the two views' y. nullopt when the denominator of z vanishes (|.| < 1e-12).
std::optional<Eigen::Vector3d> TriangulateParallel(const ParallelCamera& right, const ParallelCamera& left,
                                                   const Eigen::Vector2d& right_px, const Eigen::Vector2d& left_px);

/// The calibration of a PSVS: real camera intrinsics and distortion, the mirror geometry, the
/// view centres and the paper's two switches (Figure 5). This is also the schema of the
/// calibration file (see LoadPsvsCalibration): every field here is one key of that file.
struct PsvsCameraConfig {
  int image_width_px = 640;        ///< complex image width, px, > 0
  int image_height_px = 480;       ///< complex image height, px, > 0
  double a_u_px = 1000.0;          ///< real camera scale factor along u, px, > 0
  double a_v_px = 1000.0;          ///< real camera scale factor along v, px, > 0
  double skew_px = 0.0;            ///< skew c of the image axes, px (eq. 1)
  double u0_px = 319.5;            ///< real camera image centre column, px (distortion centre)
  double v0_px = 239.5;            ///< real camera image centre row, px
  double k1 = -0.12;               ///< radial distortion (OpenCV k1), unitless
  double k2 = 0.05;                ///< radial distortion (OpenCV k2)
  double p1 = 0.0005;              ///< tangential distortion (OpenCV p1)
  double p2 = -0.0003;             ///< tangential distortion (OpenCV p2)
  double k3 = 0.0;                 ///< radial distortion (OpenCV k3)
  double baseline_mm = 100.0;      ///< PSVS baseline b, mm, > 0 (eq. 3)
  double u0_right_px = 319.5;      ///< right view image centre column u0R, px
  double v0_right_px = 239.5;      ///< right view image centre row v0R, px
  double u0_left_px = 319.5;       ///< left view image centre column u0L, px
  double v0_left_px = 239.5;       ///< left view image centre row v0L, px
  double mirror_thickness_mm = 1.0;  ///< beam splitter thickness d, mm, >= 0 (eqs. 5-6)
  double n_glass = 1.5;            ///< refraction index of the beam splitter glass, >= n_air
  double n_air = 1.0;              ///< refraction index of air, > 0
  double mirror_angle_deg = 45.0;  ///< w1, angle between optical axis and beam splitter, (0, 90)
  std::optional<double> m_mm;      ///< calibrated m, mm; overrides eq. (5) when set
  std::optional<double> l_mm;      ///< calibrated l, mm; overrides eq. (6) when set
  bool undistortion = true;        ///< the paper's "Undistortion" switch: undistort centroids
  bool refraction = true;          ///< the paper's "Refraction" switch: off sets m = l = 0

  template <typename A>
  void Serialize(A* a) {
    a->Visit("image_width_px", &image_width_px);
    a->Visit("image_height_px", &image_height_px);
    a->Visit("a_u_px", &a_u_px);
    a->Visit("a_v_px", &a_v_px);
    a->Visit("skew_px", &skew_px);
    a->Visit("u0_px", &u0_px);
    a->Visit("v0_px", &v0_px);
    a->Visit("k1", &k1);
    a->Visit("k2", &k2);
    a->Visit("p1", &p1);
    a->Visit("p2", &p2);
    a->Visit("k3", &k3);
    a->Visit("baseline_mm", &baseline_mm);
    a->Visit("u0_right_px", &u0_right_px);
    a->Visit("v0_right_px", &v0_right_px);
    a->Visit("u0_left_px", &u0_left_px);
    a->Visit("v0_left_px", &v0_left_px);
    a->Visit("mirror_thickness_mm", &mirror_thickness_mm);
    a->Visit("n_glass", &n_glass);
    a->Visit("n_air", &n_air);
    a->Visit("mirror_angle_deg", &mirror_angle_deg);
    a->Visit("m_mm", &m_mm);
    a->Visit("l_mm", &l_mm);
    a->Visit("undistortion", &undistortion);
    a->Visit("refraction", &refraction);
  }
  /// Every invalid field at once (kInvalidConfig), each named with its value.
  Status Validate() const;
};

/// Reads a PSVS calibration file (OpenCV FileStorage YAML, "%YAML:1.0"). Keys are the field
/// names of PsvsCameraConfig, each a number (the switches 0/1). Every key is required except
/// `m_mm` and `l_mm` (then eqs. 5-6 give them). Errors: kNotFound (file missing), kIoError /
/// kInvalidConfig (unreadable or not FileStorage; cv::Exception is caught), kInvalidConfig for a
/// missing key or a non-numeric value (naming the key and the file) and for a failed Validate()
/// (for example a non-positive focal length, naming `a_u_px` and the file).
Expected<PsvsCameraConfig> LoadPsvsCalibration(const std::filesystem::path& path);

/// Writes a calibration file that LoadPsvsCalibration reads back exactly (17 significant digits),
/// with a comment block describing the keys. Errors: kInvalidConfig (config invalid), kIoError.
Status SavePsvsCalibration(const std::filesystem::path& path, const PsvsCameraConfig& config);

/// Ideal pixel coordinates of a point in both virtual views.
struct StereoPixels {
  Eigen::Vector2d right_px = Eigen::Vector2d::Zero();  ///< (uR, vR)
  Eigen::Vector2d left_px = Eigen::Vector2d::Zero();   ///< (uL, vL)
};

/// The PSVS model built from a validated config. Immutable and cheap to copy; all methods are
/// const, allocation-free and never throw.
class PsvsCamera {
 public:
  /// Validates `config` (kInvalidConfig naming the fields) and builds the model.
  static Expected<PsvsCamera> Create(const PsvsCameraConfig& config);

  const PsvsCameraConfig& config() const { return config_; }
  /// The effective m and l, mm: from the override keys or eqs. (5)-(6); both 0 when the
  /// Refraction switch is off.
  double m_mm() const { return offsets_.m_mm; }
  double l_mm() const { return offsets_.l_mm; }
  /// The right (R) and left (L) virtual cameras of eq. (3) with their own image centres.
  const ParallelCamera& right() const { return right_; }
  const ParallelCamera& left() const { return left_; }

  /// Applies the real camera's lens distortion (OpenCV model about (u0, v0), with skew) to an
  /// ideal pixel, px -> px.
  Eigen::Vector2d Distort(const Eigen::Vector2d& ideal_px) const;
  /// The 2x2 Jacobian d(distorted)/d(ideal) at an ideal pixel.
  Eigen::Matrix2d DistortJacobian(const Eigen::Vector2d& ideal_px) const;
  /// Exact inverse of Distort by Newton iteration (residual below 1e-10 px). nullopt when it
  /// does not converge (far outside the lens's monotonic range). Ignores the switch.
  std::optional<Eigen::Vector2d> Undistort(const Eigen::Vector2d& distorted_px) const;
  /// Undistort when the Undistortion switch is on, the pixel unchanged when it is off.
  std::optional<Eigen::Vector2d> Rectify(const Eigen::Vector2d& measured_px) const;

  /// Ideal pixels of a point of C in both views (the exact inverse of eq. 4); nullopt when the
  /// point is not in front of both virtual cameras.
  std::optional<StereoPixels> ProjectIdeal(const Eigen::Vector3d& p_C_mm) const;
  /// As ProjectIdeal, then lens distortion: the pixels the sensor records.
  std::optional<StereoPixels> ProjectDistorted(const Eigen::Vector3d& p_C_mm) const;

  /// Eq. (4) on ideal pixels (skew removed first): z from the disparity, x from the right view,
  /// y the mean of the two views' y (identical for noise-free pixels). nullopt when the
  /// disparity (uL - u0L) - (uR - u0R) is not positive (> 1e-9 px).
  std::optional<Eigen::Vector3d> Triangulate(const StereoPixels& ideal) const;
  /// Eq. (4) and its 3x4 Jacobian d(x, y, z)/d(uR, vR, uL, vL) (ideal pixels), for covariance
  /// propagation.
  std::optional<Eigen::Vector3d> Triangulate(const StereoPixels& ideal, Eigen::Matrix<double, 3, 4>* jacobian) const;
  /// Eq. (4) and the covariance of the point, mm^2 in C, when each view's measured centroid has
  /// independent noise of `centroid_sigma_px` (px, per axis, sensor pixels): through the
  /// undistortion when the Undistortion switch is on (the inverse of the distortion Jacobian at
  /// the ideal pixel), then through eq. (4). nullopt as Triangulate.
  std::optional<Eigen::Vector3d> Triangulate(const StereoPixels& ideal, double centroid_sigma_px,
                                             Eigen::Matrix3d* cov_mm2) const;

 private:
  PsvsCamera() = default;
  Eigen::Vector2d ToNormalised(const Eigen::Vector2d& px) const;
  Eigen::Vector2d FromNormalised(const Eigen::Vector2d& xn) const;

  PsvsCameraConfig config_;
  RefractionOffsets offsets_;
  ParallelCamera right_;
  ParallelCamera left_;
};

}  // namespace hpt::models
