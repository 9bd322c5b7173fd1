#pragma once
/// @file
/// Synthetic calibration data: chessboard geometry, random board poses in front of a camera, and
/// a renderer that draws the board through a pinhole + OpenCV-distortion camera
/// (pinhole_camera.h) with exact per-pixel area sampling, Gaussian blur and seeded noise.
///
/// Board frame B: origin at the first inner corner, x along the columns, y along the rows, z = 0
/// on the board face (the camera sees it from z < 0). Inner corner (i, j) is at
/// (i * square_mm, j * square_mm, 0), i in [0, cols), j in [0, rows); row-major order j * cols + i,
/// the same order the detectors report.

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "hpt/calib/pinhole_camera.h"
#include "hpt/calib/zhang.h"
#include "hpt/core/pose.h"

namespace hpt::calib {

/// A chessboard with `cols` x `rows` inner corners and squares of `square_mm`.
struct ChessboardSpec {
  int cols = 9;             ///< Inner corners per row (>= 2).
  int rows = 6;             ///< Inner corners per column (>= 2).
  double square_mm = 25.0;  ///< Square side, mm (> 0).
};

/// The inner corners in the board frame, row-major (j * cols + i).
std::vector<Eigen::Vector3d> BoardCorners(const ChessboardSpec& spec);

/// Options for random views.
struct RandomViewOptions {
  double min_distance_mm = 350.0;  ///< Board centre distance from the camera, mm.
  double max_distance_mm = 650.0;  ///< Upper distance, mm.
  double max_tilt_deg = 40.0;      ///< Largest tilt of the board normal from the optical axis.
  double max_spin_deg = 20.0;      ///< Largest rotation about the board normal, deg.
  double centre_spread = 0.25;     ///< Board centre within +- this fraction of the image size of (cx, cy).
  double margin_px = 20.0;         ///< Every inner corner (and, unless fill_image, the outer squares) stays this far inside.
  /// false: the whole board (its outer squares) lies inside the image. true: the board fills the
  /// image: every pixel of the image border sees the board's squares (the region of the outer
  /// squares, [-1, cols] x [-1, rows] squares), so no margin or background is visible.
  bool fill_image = false;
};

/// Draws `count` random board poses X_C_B whose inner corners all project inside the image (with
/// the margin) and whose outer squares lie inside the image (or, with fill_image, cover it).
/// Rejection sampling; aborts after 10000 failed draws per view (a bug in the options).
std::vector<Pose> RandomBoardPoses(const PinholeCamera& camera, const ChessboardSpec& spec, int count,
                                   const RandomViewOptions& options, std::mt19937_64* rng);

/// Exact (noise-free) correspondences for the given poses.
std::vector<BoardView> ProjectViews(const PinholeCamera& camera, const ChessboardSpec& spec,
                                    const std::vector<Pose>& X_C_B);

/// Adds isotropic Gaussian pixel noise (sigma per coordinate, px) to every image point.
void AddPixelNoise(double sigma_px, std::mt19937_64* rng, std::vector<BoardView>* views);

/// Renderer options.
struct RenderOptions {
  double black_dn = 30.0;       ///< Dark square intensity, DN.
  double white_dn = 220.0;      ///< Light square and margin intensity, DN.
  double background_dn = 90.0;  ///< Outside the board (beyond the light margin), DN.
  /// Width of the light margin around the outer squares, in squares (>= 0); 0: a board printed
  /// without a margin, the background meets the outer squares.
  double margin_squares = 1.0;
  int supersampling = 16;       ///< Samples per pixel side on pixels that straddle an edge.
  double blur_sigma_px = 0.7;   ///< Gaussian blur (optics), px; 0 disables.
  double noise_dn = 2.0;        ///< Gaussian noise sigma, DN; 0 disables.
  std::uint64_t seed = 1;       ///< Noise seed.
};

/// Renders the board at pose X_C_B as an 8-bit grey image of the camera's size. Each pixel is the
/// mean of the board colour over its area (pixel [u-0.5, u+0.5] x [v-0.5, v+0.5]), computed by
/// back-projecting the pixel corners through the inverse distortion onto the board plane and
/// supersampling straddling pixels; then blur, noise and rounding to [0, 255].
cv::Mat RenderBoard(const PinholeCamera& camera, const ChessboardSpec& spec, const Pose& X_C_B,
                    const RenderOptions& options);

}  // namespace hpt::calib
