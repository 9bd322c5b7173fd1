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

}  // namespace hpt::path_store
