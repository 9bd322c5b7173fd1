#include "hpt/path_store/path_errors.h"

#include <cmath>
#include <cstdio>

namespace hpt::path_store {

Expected<ErrorTable> ComputeErrors(const std::vector<StateVector>& taught, const std::vector<StateVector>& truth) {
  if (taught.size() != truth.size() || taught.empty()) {
    return MakeError(ErrorCode::kInvalidArgument, "path errors: taught has " + std::to_string(taught.size()) +
                                                      " vectors and truth " + std::to_string(truth.size()) +
                                                      " (they must be equal and non-zero)");
  }
  ErrorTable t;
  t.count = static_cast<int>(taught.size());
  const double n = static_cast<double>(taught.size());
  for (std::size_t a = 0; a < 6; ++a) {
    std::vector<double> e(taught.size());
    for (std::size_t i = 0; i < taught.size(); ++i) {
      double d = taught[i].ToArray()[a] - truth[i].ToArray()[a];
      if (a >= 3) d = std::remainder(d, 360.0);
      e[i] = d;
    }
    AxisErrors& s = t.axes[a];
    for (double d : e) {
      s.me += d;
      s.mae += std::abs(d);
      s.max_e = std::max(s.max_e, std::abs(d));
    }
    s.me /= n;
    s.mae /= n;
    double ss = 0.0;
    for (double d : e) ss += (d - s.me) * (d - s.me);
    s.sd = taught.size() > 1 ? std::sqrt(ss / (n - 1.0)) : 0.0;
  }
  return t;
}

std::string FormatErrorTable(const ErrorTable& table, std::string_view caption, std::string_view frame, int decimals) {
  std::string out;
  if (!caption.empty()) {
    out.append(caption);
    out += '\n';
  }
  const std::string f(frame);
  const std::string names[6] = {"x_W" + f, "y_W" + f, "z_W" + f, "psi_W" + f, "theta_W" + f, "phi_W" + f};
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%-6s", "Error");
  out += buf;
  for (const auto& n : names) {
    std::snprintf(buf, sizeof(buf), " %12s", n.c_str());
    out += buf;
  }
  out += '\n';
  const char* rows[4] = {"ME", "MAE", "MaxE", "SD"};
  for (int r = 0; r < 4; ++r) {
    std::snprintf(buf, sizeof(buf), "%-6s", rows[r]);
    out += buf;
    for (const AxisErrors& a : table.axes) {
      const double v = r == 0 ? a.me : r == 1 ? a.mae : r == 2 ? a.max_e : a.sd;
      std::snprintf(buf, sizeof(buf), " %12.*f", decimals, v);
      out += buf;
    }
    out += '\n';
  }
  return out;
}

Expected<ErrorOverSigma> ComputeErrorOverSigma(const std::vector<PathPoint>& taught, const std::vector<StateVector>& truth) {
  if (taught.size() != truth.size()) {
    return MakeError(ErrorCode::kInvalidArgument, "error / sigma: " + std::to_string(taught.size()) + " taught vectors but " +
                                                      std::to_string(truth.size()) + " true ones");
  }
  ErrorOverSigma out;
  std::array<double, 6> sum{};
  for (std::size_t k = 0; k < taught.size(); ++k) {
    const Matrix6d& cov = taught[k].cov;
    if (cov.isZero(0.0)) continue;
    const Pose X = ToPose(taught[k].w), T = ToPose(truth[k]);
    Eigen::Matrix<double, 6, 1> e;
    e << T.translation() - X.translation(), RotationLog(T.linear() * X.linear().transpose());
    for (int i = 0; i < 6; ++i) {
      if (cov(i, i) <= 0.0) continue;
      sum[static_cast<std::size_t>(i)] += e[i] * e[i] / cov(i, i);
    }
    ++out.count;
  }
  for (std::size_t i = 0; i < 6; ++i) out.rms[i] = out.count > 0 ? std::sqrt(sum[i] / out.count) : 0.0;
  return out;
}

std::string FormatErrorOverSigma(const ErrorOverSigma& e) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "error / sigma RMS (%d vectors): x %.2f y %.2f z %.2f rx %.2f ry %.2f rz %.2f", e.count,
                e.rms[0], e.rms[1], e.rms[2], e.rms[3], e.rms[4], e.rms[5]);
  return buf;
}

}  // namespace hpt::path_store
