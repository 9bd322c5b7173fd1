#pragma once
/// @file
/// The triangulator algorithm (section 4 of the paper, steps 4-5; docs/architecture.md section 4): pairs
/// the two views of each light source in one complex image, orders each pair, undistorts it
/// (the "Undistortion" switch), applies eq. (4) and attaches a 3x3 covariance propagated from
/// the centroid noise through the Jacobian of eq. (4) and of the undistortion.
///
/// Pairing. The two views of a source lie on one scan line (the virtual cameras are displaced
/// along x only): a candidate pair has a positive disparity (uL - u0L) - (uR - u0R) in the
/// range implied by [min_z_mm, max_z_mm], a triangulated z in that range, and a scan-line
/// residual |(vL - v0L) - (vR - v0R) (z + b/2) / (z + b/2 - l)| <= y_disp_px (ideal pixels; the
/// factor is eq. (4)'s exact relation, 1 when l = 0). Among all sets of disjoint candidate
/// pairs the one with most pairs wins; ties (two sources on one scan line, when a spin of the
/// TOB lines them up) are settled by the TOB model: the triangle of the three points (or the
/// distance of two) must match the model's side lengths; then by the scan-line residuals.
/// At most as many pairs as the TOB has sources are chosen: extra blobs (glint pairs at the
/// TOB's disparity, a faint reflection of the TOB) lose against three pairs whose triangle fits
/// the model's sides and faces the camera (TobModel::Identify); among those, the triangle
/// whose pairs' areas agree best between the views, then the smaller side mismatch.
/// More than `max_blobs` blobs is flagged and yields no points; a blob without a partner is
/// counted as unpaired; a point is never produced from a pair that failed a test.
///
/// Suspect blobs. A pair with a blob flagged not_disc, or whose two views' shapes disagree (area
/// ratio beyond `view_area_tolerance`, or the moments' eigenvalues beyond
/// `view_moment_tolerance`, relative) is taken in the pairing, so that its partner pairs with
/// nothing else, and then dropped from the points (counted in merged_pairs): the tracker sees
/// one source fewer and reports position only. A pair with a blob whose support touches the
/// border keeps its point, with the centroid sigma multiplied by `border_sigma_factor`.

#include <Eigen/Core>
#include <span>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/models/psvs_camera.h"
#include "hpt/models/tob_model.h"

namespace hpt::triangulator {

/// A blob centroid from the blob extractor, sensor (distorted) pixels.
struct BlobCentroid {
  double u_px = 0.0;       ///< mean of the shape's pixels, column
  double v_px = 0.0;       ///< mean of the shape's pixels, row
  double area_px = 0.0;    ///< pixels in the shape
  double u_grey_px = 0.0;  ///< grey-weighted centroid, column
  double v_grey_px = 0.0;  ///< grey-weighted centroid, row
  /// Second central moments of the shape (blob_extractor::Blob), px^2; all 0: unknown, and the
  /// two views' shapes are not compared.
  double mu20_px2 = 0.0;
  double mu11_px2 = 0.0;
  double mu02_px2 = 0.0;
  bool touches_border = false;  ///< the centroid's support reaches the image border (inflated sigma)
  bool not_disc = false;        ///< the shape is not an imaged disc (merged with a glint): never used
};

/// Configuration.
struct TriangulatorConfig {
  models::PsvsCameraConfig camera;   ///< the PSVS calibration (with its Undistortion switch)
  models::TobModelConfig tob;        ///< for settling ambiguous pairings by side lengths
  double y_disp_px = 1.0;            ///< scan-line tolerance, px (the GUI's "Y Disp"), > 0
  double min_z_mm = 250.0;           ///< nearest working distance, mm, > 0
  double max_z_mm = 1500.0;          ///< farthest working distance, mm, > min_z_mm
  bool use_grey_centroid = true;     ///< grey-weighted centroids (else the shape mean)
  /// 1-sigma noise of one centroid coordinate, sensor px, > 0. The default is the blob
  /// extractor's grey centroid against the true area centroid on the twin at the default rig
  /// (0.0044 px RMS, 2 DN read noise; docs/validation.md): calibrate it for a real camera.
  double centroid_sigma_px = 0.0045;
  int max_blobs = 12;                ///< more blobs than this is flagged, [2, 16]
  double side_tolerance_mm = 5.0;    ///< a pairing whose points miss the TOB sides by more loses, mm
  /// Centroid sigma multiplier for a pair with a blob touching the border, >= 1: such a blob's
  /// centroid is the threshold-weighted one, 0.0168 px RMS on the twin against 0.0044 inside.
  double border_sigma_factor = 2.5;
  /// The two views of one disc differ by up to about 25 % in area at a 45 deg tilt at 450 mm.
  double view_area_tolerance = 0.4;    ///< |area_R / area_L - 1| beyond this: not one disc, (0, 10]
  double view_moment_tolerance = 0.8;  ///< relative eigenvalue mismatch beyond this: not one disc, (0, 10]

  template <typename A>
  void Serialize(A* a) {
    a->Visit("camera", &camera);
    a->Visit("tob", &tob);
    a->Visit("y_disp_px", &y_disp_px);
    a->Visit("min_z_mm", &min_z_mm);
    a->Visit("max_z_mm", &max_z_mm);
    a->Visit("use_grey_centroid", &use_grey_centroid);
    a->Visit("centroid_sigma_px", &centroid_sigma_px);
    a->Visit("max_blobs", &max_blobs);
    a->Visit("side_tolerance_mm", &side_tolerance_mm);
    a->Visit("border_sigma_factor", &border_sigma_factor);
    a->Visit("view_area_tolerance", &view_area_tolerance);
    a->Visit("view_moment_tolerance", &view_moment_tolerance);
  }
  Status Validate() const;
};

/// One triangulated source.
struct StereoPoint {
  Eigen::Vector3d p_C_mm = Eigen::Vector3d::Zero();      ///< the point in C, mm
  Eigen::Matrix3d cov_mm2 = Eigen::Matrix3d::Zero();     ///< its covariance, mm^2
  models::StereoPixels measured;    ///< the pair as measured (sensor pixels)
  models::StereoPixels rectified;   ///< the pair fed to eq. (4) (undistorted when switched on)
  int right_blob = -1;              ///< index of the right-view blob in the input
  int left_blob = -1;               ///< index of the left-view blob in the input
  double scanline_residual_px = 0.0;  ///< the scan-line residual of the pair, px
  /// The factor on centroid_sigma_px behind cov_mm2 (border_sigma_factor when a blob of the
  /// pair touches the border, else 1); the tracker's bias correction keeps it.
  double sigma_scale = 1.0;
};

/// The points of one complex image.
struct TriangulationResult {
  std::vector<StereoPoint> points;  ///< at most 3 for a TOB (at most max_blobs / 2)
  int unpaired_blobs = 0;           ///< blobs left without a partner
  bool too_many_blobs = false;      ///< more than max_blobs blobs: nothing triangulated
  int candidate_pairs = 0;          ///< pairs that passed every test (before the selection)
  double side_rms_mm = 0.0;         ///< side-length mismatch of the chosen points to the TOB (2+ points)
  int merged_pairs = 0;             ///< chosen pairs dropped: a blob not a disc, or the views disagree
  int border_pairs = 0;             ///< points with a blob touching the border (sigma inflated)
};

/// The algorithm. Immutable after Create; Process is const, allocation-light and never throws.
class Triangulator {
 public:
  /// Validates (kInvalidConfig naming the fields) and builds.
  static Expected<Triangulator> Create(const TriangulatorConfig& config);

  const TriangulatorConfig& config() const { return config_; }
  const models::PsvsCamera& camera() const { return camera_; }

  /// Pairs, orders and triangulates the blobs of one complex image.
  TriangulationResult Process(std::span<const BlobCentroid> blobs) const;

  /// Triangulates one ordered pair of measured (sensor) pixels with its covariance; nullopt
  /// when undistortion fails or the disparity is not positive. No scan-line or range test.
  /// `sigma_scale` multiplies centroid_sigma_px for the covariance.
  std::optional<StereoPoint> TriangulatePair(const Eigen::Vector2d& right_px, const Eigen::Vector2d& left_px,
                                             double sigma_scale = 1.0) const;

 private:
  Triangulator(const TriangulatorConfig& config, models::PsvsCamera camera, models::TobModel tob)
      : config_(config), camera_(camera), tob_(tob) {}
  TriangulatorConfig config_;
  models::PsvsCamera camera_;
  models::TobModel tob_;
};

}  // namespace hpt::triangulator
