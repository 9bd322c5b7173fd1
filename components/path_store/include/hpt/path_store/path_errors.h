#pragma once
/// @file
/// Error statistics of a taught path against the truth, in the paper's format (Tables 1-3):
/// for each of x, y, z (mm) and yaw, pitch, roll (deg), with e_i = taught_i - true_i (angle
/// differences wrapped to (-180, 180]) over n vectors:
///     ME   = (1/n) sum e_i                       mean error
///     MAE  = (1/n) sum |e_i|                     mean absolute error
///     MaxE = max |e_i|                           maximum (absolute) error
///     SD   = sqrt(sum (e_i - ME)^2 / (n - 1))    sample standard deviation (0 when n = 1)

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"

namespace hpt::path_store {

/// The four statistics of one component.
struct AxisErrors {
  double me = 0.0;
  double mae = 0.0;
  double max_e = 0.0;
  double sd = 0.0;
};

/// The table: axes in the order x, y, z, yaw, pitch, roll.
struct ErrorTable {
  std::array<AxisErrors, 6> axes{};
  int count = 0;
};

/// Statistics of `taught` against `truth`, pairwise. kInvalidArgument when the sizes differ or
/// the sets are empty (the message gives both sizes).
Expected<ErrorTable> ComputeErrors(const std::vector<StateVector>& taught, const std::vector<StateVector>& truth);

/// The table as text, laid out as the paper's: a header row "Error  x_WG  y_WG  z_WG  psi_WG
/// theta_WG  phi_WG" (with `frame` in place of G, e.g. "P"), then the rows ME, MAE, MaxE, SD;
/// `decimals` digits after the point; the caption line above it when not empty.
std::string FormatErrorTable(const ErrorTable& table, std::string_view caption, std::string_view frame = "G",
                             int decimals = 4);

/// How the taught vectors' errors compare with their reported uncertainty: per component of
/// the error (position x, y, z in W, mm; rotation error about W's x, y, z, the rotation vector
/// of R_true R_taught^T), the RMS over the vectors of error / sigma (sigma from PathPoint::cov).
/// Near 1: the covariance is honest; below: too cautious; above: overconfident.
struct ErrorOverSigma {
  std::array<double, 6> rms{};  ///< x, y, z, rx, ry, rz
  int count = 0;                ///< vectors with a known covariance
};
/// Over the points with a covariance; `truth` holds one state per point of `taught` (same order).
/// kInvalidArgument when the sizes differ; count 0 when no point has a covariance.
Expected<ErrorOverSigma> ComputeErrorOverSigma(const std::vector<PathPoint>& taught, const std::vector<StateVector>& truth);
/// One line: "error / sigma RMS (N vectors): x 0.98 y 1.02 z 1.10 rx ... ry ... rz ...".
std::string FormatErrorOverSigma(const ErrorOverSigma& e);

}  // namespace hpt::path_store
