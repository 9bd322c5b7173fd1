#pragma once
/// @file
/// Chessboard inner-corner detection for the Zhang calibration: three detectors, and kAuto (the
/// default), which tries them in turn on each image:
///
///  - kTemplate: the paper's detector (appendix; Pachidis, Lygouras, Petridis 2002, its ref. [41]),
///    adapted to a chessboard:
///      1. binarisation (Otsu) and a two-pixel erosion with a 3x3 cross, so that diagonally
///         touching dark squares separate;
///      2. seeded ordered segmentation: candidate seeds are pixels at the centre of a 9x9 cross
///         template (17 pixels: the centre row and column) that is all square colour ("C");
///         seeds are taken in order of distance from the initial point (the image origin) and
///         each grows (4-connected flood fill) into one square that no later seed re-enters;
///         small squares fall back to the 5x5 cross;
///      3. corners with 11x11 X-shaped templates: for each square vertex (from the square's
///         contour polygon), the template's legs run along the square's two diagonals through
///         the vertex, four pixels per leg at radii 2..5. At an inner chessboard corner the leg
///         into the square and the opposite leg see square colour, the two others substrate
///         colour. Both templates of the paper are applied, the "C" type (centre pixel square
///         colour) and the "S" type (centre substrate colour), so the pixels on both sides of
///         the corner respond. The response is the count of the 16 leg pixels with the expected
///         colour; the corner is the peak of the response cluster (the mean of the pixels at the
///         peak response, which must reach 14 of 16); vertices whose opposite leg is substrate
///         (the board's outer corners) fall below and are dropped,
///         and the clusters of the two squares sharing a corner are merged;
///      4. subpixel refinement: Foerstner's gradient-orthogonality estimate (cv::cornerSubPix)
///         on the grey image smoothed by a 1 px Gaussian, in a window of a quarter of the square.
///  - kOpenCv: cv::findChessboardCorners (adaptive threshold, normalise) + the same refinement
///    (cv::cornerSubPix, smoothed image, square-size window).
///  - kOpenCvSectorBased: cv::findChessboardCornersSB (with its accuracy flag) + the same
///    cornerSubPix refinement (its own corners are ~0.15 px RMS off on rendered boards).
///  - kAuto: the template detector first; on an image where it finds no board, kOpenCv, then
///    kOpenCvSectorBased. The template detector needs a light margin around the board: its dark
///    outer squares must be separate blobs inside the image (a board that fills the image, or one
///    printed without a margin on a dark background, merges them with the border or the
///    background, and the inner corners they carry are lost). OpenCV's detectors find such boards.
///    The fallback is per image, not per set: after the common refinement the three detectors
///    locate corners equally well (0.023-0.026 px RMS on rendered boards, see the README), so a set
///    whose views came from different detectors is calibrated as accurately as a uniform one, and
///    a set that mixes boards with and without a margin loses no view. FindChessboard reports
///    which detector found the board.
///
/// CornerOptions::refine_subpixel = false returns each detector's own output without the
/// refinement: the template's cluster peaks (pixel level), findChessboardCorners' corners (its
/// internal 2x2-window cornerSubPix), findChessboardCornersSB's corners.
///
/// All three return the inner corners ordered row-major along the board (j * cols + i), with a
/// board-consistent orientation (either of the two orderings related by the board's 180 deg
/// symmetry may occur; both are rigid motions of the board, which calibration accepts).

#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "hpt/core/expected.h"

namespace hpt::calib {

/// Which detector to run (kAuto: the three others in turn, see the file comment).
enum class CornerDetector { kTemplate, kOpenCv, kOpenCvSectorBased, kAuto };

/// The detector's command-line and file name: "template", "opencv", "opencv_sb", "auto".
const char* CornerDetectorName(CornerDetector detector);

/// Parses a CornerDetectorName; kInvalidArgument naming the value and the accepted names.
Expected<CornerDetector> ParseCornerDetector(std::string_view name);

/// Detector options.
struct CornerOptions {
  CornerDetector detector = CornerDetector::kAuto;  ///< See the file comment.
  int cols = 9;                 ///< Inner corners per row (>= 2).
  int rows = 6;                 ///< Inner corners per column (>= 2).
  int subpix_window_px = 0;     ///< Half window of cornerSubPix; 0: a quarter of the square size.
  bool refine_subpixel = true;  ///< false: the detector's own corners (see the file comment).
};

/// A detected board.
struct ChessboardDetection {
  std::vector<Eigen::Vector2d> corners;  ///< Inner corners, row-major (j * cols + i), px.
  CornerDetector detector = CornerDetector::kTemplate;  ///< The detector that found them (never kAuto).
};

/// Detects the board in an 8-bit grey (or BGR, converted) image with options.detector (kAuto: the
/// first of template, opencv, opencv_sb that finds it). Returns nullopt when the board is not
/// found (normal absence; with kAuto, by none of the three), kInvalidArgument for an empty image
/// or bad options, kInternal if OpenCV throws.
Expected<std::optional<ChessboardDetection>> FindChessboard(const cv::Mat& image, const CornerOptions& options);

/// FindChessboard's corners alone (same results and errors).
Expected<std::optional<std::vector<Eigen::Vector2d>>> DetectChessboard(const cv::Mat& image,
                                                                       const CornerOptions& options);

}  // namespace hpt::calib
