// The messages' covariances (msg_conversions.h): double[36] row by row, both ways.
#include <gtest/gtest.h>

#include "hpt/framework/msg_conversions.h"

namespace hpt::framework {
namespace {

TEST(CovarianceMsgTest, TheArrayHoldsTheMatrixRowByRowAndComesBackUnchanged) {
  Eigen::Matrix<double, 6, 6> c;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) c(i, j) = 10.0 * i + j;  // not symmetric: the order shows
  }
  const std::array<double, 36> m = CovarianceToMsg(c);
  EXPECT_EQ(m[1], 1.0);    // row 0, column 1
  EXPECT_EQ(m[6], 10.0);   // row 1, column 0
  EXPECT_EQ(m[35], 55.0);
  EXPECT_EQ(CovarianceFromMsg(m), c);
}

}  // namespace
}  // namespace hpt::framework
