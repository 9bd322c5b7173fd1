#pragma once
/// @file
/// Eigen assertions for GoogleTest that print both matrices and their difference.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <sstream>

namespace hpt::testing {

/// Passes when every |a(i,j) - b(i,j)| <= tol; otherwise prints a, b and a - b.
template <typename DA, typename DB>
::testing::AssertionResult EigenNear(const char* a_expr, const char* b_expr, const char* /*tol_expr*/,
                                     const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b,
                                     double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << a_expr << " is " << a.rows() << "x" << a.cols() << " but "
                                         << b_expr << " is " << b.rows() << "x" << b.cols();
  }
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  const Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "  [", "]");
  os << "max |" << a_expr << " - " << b_expr << "| = " << err << " > " << tol << "\n"
     << a_expr << " =\n" << a.format(fmt) << "\n" << b_expr << " =\n" << b.format(fmt) << "\ndifference =\n"
     << (a - b).format(fmt);
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace hpt::testing

#define EXPECT_EIGEN_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::hpt::testing::EigenNear, a, b, tol)
#define ASSERT_EIGEN_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::hpt::testing::EigenNear, a, b, tol)
