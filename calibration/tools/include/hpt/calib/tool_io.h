#pragma once
/// @file
/// Input and output shared by the calibration apps: image folders, pose CSV files, OpenCV
/// FileStorage YAML and PNG plots written atomically (temporary file, then rename, so a failed
/// run never leaves a half-written file), and the residual plots.
///
/// Pose CSV convention: one station per line, comma-separated, a header line allowed (any line
/// whose first field is not a number is skipped only if it is the first line). A pose is six
/// numbers x_mm, y_mm, z_mm, rx_rad, ry_rad, rz_rad: translation and rotation vector (axis times
/// angle) of X_a_b, i.e. p_a = R(r) p_b + t.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::calib {

/// The image files (png, jpg, jpeg, bmp, tif, tiff; case-insensitive) in `dir`, sorted by name.
/// kNotFound if `dir` is not a folder, kInvalidArgument if it holds no image.
Expected<std::vector<std::filesystem::path>> ListImages(const std::filesystem::path& dir);

/// Reads an 8-bit grey image. kIoError naming the file if it cannot be decoded.
Expected<cv::Mat> ReadGreyImage(const std::filesystem::path& path);

/// One CSV row: its fields (trimmed) and its 1-based line number.
struct CsvRow {
  std::vector<std::string> fields;
  int line = 0;
};

/// Reads a CSV file; skips blank lines and a first line that is a header (non-numeric first
/// field). kNotFound / kIoError naming the file.
Expected<std::vector<CsvRow>> ReadCsv(const std::filesystem::path& path);

/// Parses fields[first..first+5] as x, y, z, rx, ry, rz. kInvalidArgument naming file, line,
/// column and the offending text.
Expected<Pose> ParsePose(const CsvRow& row, size_t first, const std::string& file);

/// Formats a pose as the six CSV numbers.
std::string FormatPose(const Pose& X);

/// Builds a FileStorage YAML document in memory with `fill`, then writes it atomically.
/// kIoError naming the path on failure; OpenCV exceptions are caught.
Status WriteYamlAtomically(const std::filesystem::path& path, const std::function<void(cv::FileStorage&)>& fill);

/// Encodes `image` as PNG and writes it atomically.
Status WritePngAtomically(const std::filesystem::path& path, const cv::Mat& image);

/// A bar chart of per-item values (e.g. per-view RMS) with a title and unit, 640 x 360 px.
cv::Mat PlotBars(const std::vector<double>& values, const std::string& title, const std::string& unit);

/// A scatter plot of 2-D residual vectors (px) with a circle at `radius`, 360 x 360 px.
cv::Mat PlotScatter(const std::vector<Eigen::Vector2d>& residuals, double radius, const std::string& title);

/// Places plots side by side on one canvas.
cv::Mat Concatenate(const std::vector<cv::Mat>& plots);

/// A pose as a 4x4 CV_64F homogeneous matrix (for FileStorage).
cv::Mat ToCvMatrix(const Pose& X);

}  // namespace hpt::calib
