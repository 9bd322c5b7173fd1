#pragma once
/// @file
/// The complex-image twin: a synthetic PSVS camera that renders mono8 complex images of the TOB
/// through exactly the hpt::models::PsvsCamera model (docs/architecture.md section 3, the paper's Figure 3b).
///
/// Image formation, in order:
///  1. each light source is a planar disc of the TOB model (centre in G, in G's u-v plane,
///     emitting toward +w; a disc seen from behind is dark);
///  2. each disc is imaged into both virtual views: for a sample point of the sensor, the lens
///     distortion is undone exactly (Newton, at pixel corners, bilinear inside a pixel), the
///     point is back-projected through the view's pinhole onto the disc plane and tested against
///     the disc. Pixels whose four corners are inside are fully covered; a pixel that the disc
///     boundary crosses is split into `supersampling` strips across the boundary, each covered
///     exactly along its length (a quadratic in the strip parameter), so the coverage is exact
///     to the midpoint rule across strips; only a window around each disc is visited;
///  3. the two views add (50% beam splitter): image = background + peak_dn * (coverage_R +
///     coverage_L), each view's full-coverage level being `peak_dn` above the background;
///  4. lens distortion is part of step 2 (the rendering happens in sensor pixels);
///  5. Gaussian blur (sigma px), optional ambient gradient and glints, Gaussian read noise
///     (seeded), 8-bit quantisation (round, saturate).
/// The twin reports, per source and view, the projected disc centre and the centroid of the
/// imaged disc area (exact, from the distorted disc boundary by Green's theorem), both in
/// distorted sensor pixels: the ground truth for centroid and pose tests. By default the blur
/// acts on the sampled coverage (as the independent renderer of the shared frames does), so a
/// grey-weighted centroid keeps the pixel-sampling bias of an area-sampled edge (about 0.002 px
/// RMS for tilted discs). With `moment_preserving_blur` each pixel's lit area is spread with its
/// first moment about the pixel centre (a Gaussian and its derivative), as an optical blur before
/// pixel integration would, and the grey-weighted centroid is the lit area's centroid (5e-5 px).
///
/// Default rig (rig.json of the shared fixtures): 640x480, a_u = a_v = 1000 px, u0 = 319.5,
/// v0 = 239.5, OpenCV distortion (-0.12, 0.05, 0.0005, -0.0003, 0), b = 100 mm, m, l from
/// eqs. (5)-(6), TOB A = (-30, 0, 0), B = (15, 15, 0), C = (15, -15, 0) mm with 8 mm discs,
/// background 20 DN, peak 230 DN per view, 0.8 px blur, 2 DN read noise.

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/models/disc_imaging.h"
#include "hpt/models/psvs_camera.h"
#include "hpt/models/tob_model.h"

namespace hpt::psvs_grabber {

/// A specular glint: a Gaussian spot added to the image.
struct Glint {
  double u_px = 0.0;        ///< centre column, sensor px
  double v_px = 0.0;        ///< centre row, sensor px
  double sigma_px = 0.7;    ///< Gaussian sigma, px, > 0
  double peak_dn = 200.0;   ///< amplitude above the background, DN

  template <typename A>
  void Serialize(A* a) {
    a->Visit("u_px", &u_px);
    a->Visit("v_px", &v_px);
    a->Visit("sigma_px", &sigma_px);
    a->Visit("peak_dn", &peak_dn);
  }
  Status Validate() const;
};

/// The twin's configuration.
struct TwinConfig {
  models::PsvsCameraConfig camera;       ///< the simulated PSVS (its image size is the output size)
  models::TobModelConfig tob;            ///< the simulated TOB
  Eigen::Vector3d x_f_c_mm{0.0, 0.0, 0.0};        ///< hand-eye X_F_C translation, mm
  Eigen::Vector3d x_f_c_ypr_deg{0.0, 0.0, 0.0};   ///< hand-eye X_F_C yaw, pitch, roll, deg (Z-Y-X)
  double background_dn = 20.0;           ///< dark level, DN, [0, 255]
  double peak_dn = 230.0;                ///< level of a fully covered pixel above the background, per view, DN, > 0
  double blur_sigma_px = 0.8;            ///< Gaussian blur sigma, px, [0, 5] (0 = off)
  double read_noise_dn = 2.0;            ///< Gaussian read noise sigma, DN, >= 0
  int supersampling = 16;                ///< exact strips per edge pixel, [1, 64]
  double gradient_u_dn_per_px = 0.0;     ///< ambient gradient along u (about the image centre), DN/px
  double gradient_v_dn_per_px = 0.0;     ///< ambient gradient along v, DN/px
  std::vector<Glint> glints;             ///< fixed glints, every frame
  std::array<bool, 3> occluded{false, false, false};  ///< hide source A, B, C
  bool quantise = true;                  ///< false: RenderFloat keeps the unquantised levels
  bool moment_preserving_blur = false;   ///< blur keeps each edge pixel's first moment (see above)
  std::uint64_t seed = 1;                ///< read-noise RNG seed

  template <typename A>
  void Serialize(A* a) {
    a->Visit("camera", &camera);
    a->Visit("tob", &tob);
    a->Visit("x_f_c_mm", &x_f_c_mm);
    a->Visit("x_f_c_ypr_deg", &x_f_c_ypr_deg);
    a->Visit("background_dn", &background_dn);
    a->Visit("peak_dn", &peak_dn);
    a->Visit("blur_sigma_px", &blur_sigma_px);
    a->Visit("read_noise_dn", &read_noise_dn);
    a->Visit("supersampling", &supersampling);
    a->Visit("gradient_u_dn_per_px", &gradient_u_dn_per_px);
    a->Visit("gradient_v_dn_per_px", &gradient_v_dn_per_px);
    a->Visit("glints", &glints);
    a->Visit("occluded", &occluded);
    a->Visit("quantise", &quantise);
    a->Visit("moment_preserving_blur", &moment_preserving_blur);
    a->Visit("seed", &seed);
  }
  /// Every invalid field at once, by dotted path (camera.a_u_px, glints[1].sigma_px, ...).
  Status Validate() const;
};

/// The default twin at 1280x1024: the default rig scaled by 2 (a_u = a_v = 2000 px, centre
/// (639.5, 511.5), the same field of view and distortion in normalised coordinates).
TwinConfig SxgaTwinConfig();

/// Ground truth of one disc in one view.
struct DiscTruth {
  bool rendered = false;        ///< not occluded, in front of the view and facing it
  bool inside_image = false;    ///< the whole disc (with blur margin) lies inside the image
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();         ///< projected disc centre, sensor (distorted) px
  Eigen::Vector2d area_centroid_px = Eigen::Vector2d::Zero();  ///< centroid of the imaged disc area, sensor px
  Eigen::Vector2d centre_ideal_px = Eigen::Vector2d::Zero();   ///< projected centre without distortion, px
  double area_px2 = 0.0;        ///< area of the imaged disc, px^2
  Eigen::Vector4d bbox_px = Eigen::Vector4d::Zero();  ///< (u_min, v_min, u_max, v_max) of the imaged disc, px
};

/// What one render produced besides the image.
struct TwinTruth {
  Pose X_C_G = Pose::Identity();  ///< the TOB pose rendered
  /// [source A, B, C][view 0 = right, 1 = left].
  std::array<std::array<DiscTruth, 2>, 3> discs{};
};

/// The renderer. Not thread-safe (one scratch buffer, one RNG); allocation-free per frame after
/// the first. Never throws: OpenCV calls run on buffers it owns and sized by itself.
class ComplexImageTwin {
 public:
  /// Validates (kInvalidConfig) and builds.
  static Expected<std::unique_ptr<ComplexImageTwin>> Create(const TwinConfig& config);

  const TwinConfig& config() const { return config_; }
  const models::PsvsCamera& camera() const { return camera_; }
  const models::TobModel& tob() const { return tob_; }
  /// X_F_C from the config.
  const Pose& X_F_C() const { return X_F_C_; }
  int width() const { return config_.camera.image_width_px; }
  int height() const { return config_.camera.image_height_px; }

  /// Hides sources (A, B, C) from the next renders on (occlusion by the operator's hand).
  void SetOccluded(const std::array<bool, 3>& occluded) { config_.occluded = occluded; }
  /// Restarts the read-noise sequence.
  void Reseed(std::uint64_t seed);

  /// Draws the next frame's read noise and composes its background (base, gradient, glints,
  /// noise, quantised) ahead of the exposure, so that Render only touches the windows around the
  /// discs: a live grabber calls it after publishing each frame, off the capture -> image path.
  /// Render calls it itself when it was not called; either way frame k gets the k-th noise draw,
  /// so the images are the same bit for bit. Idempotent until the next Render.
  void PrepareNextFrame();

  /// Renders the TOB at X_C_G into `out` (mono8, width x height; reallocated when it has
  /// another size or type, so a loaned buffer wrapped in a cv::Mat of the right size is written
  /// in place). Returns the truth.
  TwinTruth Render(const Pose& X_C_G, cv::Mat* out);
  /// Renders from the world: X_C_G = (X_W_F * X_F_C)^-1 * X_W_G (flange pose at the capture
  /// instant).
  TwinTruth RenderFromWorld(const Pose& X_W_G, const Pose& X_W_F, cv::Mat* out);
  /// Renders one exposure with motion blur: the coverage of the TOB at each sub-exposure pose
  /// `X_C_G_sub` (the relative pose at the instants of SubExposureOffsetsNs, in order) averaged,
  /// then blurred, noised and quantised as Render does: the image of a disc that moves during
  /// the exposure, as a sensor integrates it (the smear sampled at `X_C_G_sub.size()` instants).
  /// The truth is that of `X_C_G_mid`, the pose at mid-exposure. An empty span renders
  /// X_C_G_mid alone (Render). Cost: that of Render times the number of sub-exposure poses.
  TwinTruth RenderExposure(std::span<const Pose> X_C_G_sub, const Pose& X_C_G_mid, cv::Mat* out);
  /// As Render, but returns the image before quantisation (CV_32F, DN) for exactness tests.
  TwinTruth RenderFloat(const Pose& X_C_G, cv::Mat* out_float);

  /// The exact imaged-disc geometry (no image): projected centre and area centroid in sensor
  /// pixels of a disc of `radius_mm` centred at `centre_C` with unit normal `normal_C`
  /// (emitting side), seen by view 0 (right) or 1 (left) (models::ImageDisc plus the image-bounds flag).
  static DiscTruth DiscGeometry(const models::PsvsCamera& camera, int view, const Eigen::Vector3d& centre_C,
                                const Eigen::Matrix3d& R_C_G, double radius_mm, int width_px, int height_px);

 private:
  explicit ComplexImageTwin(const TwinConfig& config, models::PsvsCamera camera, models::TobModel tob);
  /// Adds `weight` x the coverage of the TOB at X_C_G to the signal (cleared first unless
  /// `accumulate`); returns the truth of that pose.
  TwinTruth RenderSignal(const Pose& X_C_G, double weight = 1.0, bool accumulate = false);
  /// Composes the prepared frame and the signal into `out` (mono8).
  void Compose(cv::Mat* out);
  /// Blurs the signal of the dirty window and adds it (and the glints over the window) to the
  /// prepared background+noise there, into composed_(dirty_).
  void ComposeWindow();
  /// Adds the glints that fall inside `roi` to `image` (CV_32F, the roi's own pixels).
  void AddGlints(const cv::Rect& roi, cv::Mat image) const;

  TwinConfig config_;
  models::PsvsCamera camera_;
  models::TobModel tob_;
  Pose X_F_C_;
  cv::RNG rng_;
  cv::Mat signal_;      // CV_32F coverage sum (0..2 per pixel)
  cv::Mat moment_u_;    // CV_32F first moment of the lit area about each pixel centre, u
  cv::Mat moment_v_;    // CV_32F the same along v
  cv::Mat scratch_;     // CV_32F
  cv::Mat kernel_g_, kernel_d_;  // blur kernels (Gaussian, moment transfer)
  cv::Mat blurred_;     // CV_32F
  cv::Mat base_;        // CV_32F background + gradient
  cv::Mat noise_;       // CV_32F
  cv::Mat background_;  // CV_32F base + noise of the next frame (PrepareNextFrame)
  cv::Mat background_u8_;  // mono8 background + glints + noise of the next frame, quantised
  bool prepared_ = false;  // background_ / background_u8_ hold the next frame's noise draw
  cv::Mat composed_;    // CV_32F
  cv::Rect dirty_;      // region of signal_ written by the last render
  std::vector<Eigen::Vector3d> corners_;     // scratch: disc-plane coordinates of a window's pixel corners
  std::vector<unsigned char> valid_;         // scratch: corner back-projects onto the plane in front
};

}  // namespace hpt::psvs_grabber
