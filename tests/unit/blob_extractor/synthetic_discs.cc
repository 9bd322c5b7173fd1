#include "synthetic_discs.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace hpt::blob_extractor::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;

// G(x) = integral of sqrt(r^2 - t^2) dt from -r to x, x clamped to [-r, r].
double HalfChordIntegral(double x, double r) {
  x = std::clamp(x, -r, r);
  return 0.5 * (x * std::sqrt(std::max(0.0, r * r - x * x)) + r * r * std::asin(x / r)) + 0.25 * kPi * r * r;
}

double H(double a, double b, double r) { return b > a ? HalfChordIntegral(b, r) - HalfChordIntegral(a, r) : 0.0; }

double Len(double a, double b) { return std::max(0.0, b - a); }

// Area of the centred disc of radius r inside {t <= x, s <= y}. With h(t) = sqrt(r^2 - t^2) the
// vertical extent at t is [-h, h]; its part below y is min(y, h) + h when positive.
double QuadrantArea(double x, double y, double r) {
  x = std::min(x, r);
  if (x <= -r) return 0.0;
  if (y >= r) return H(-r, x, r) * 2.0;
  if (y <= -r) return 0.0;
  const double a = std::sqrt(r * r - y * y);  // where h(t) = |y|
  if (y >= 0.0) {
    // |t| >= a: whole chord 2h; |t| < a: y + h.
    return H(-r, x, r) + H(-r, std::min(x, -a), r) + H(a, x, r) + y * Len(-a, std::min(x, a));
  }
  // y < 0: only |t| < a contributes y + h.
  return H(-a, std::min(x, a), r) + y * Len(-a, std::min(x, a));
}

}  // namespace

double DiscRectangleArea(double cu, double cv, double r, double u0, double u1, double v0, double v1) {
  u0 -= cu;
  u1 -= cu;
  v0 -= cv;
  v1 -= cv;
  return QuadrantArea(u1, v1, r) - QuadrantArea(u0, v1, r) - QuadrantArea(u1, v0, r) + QuadrantArea(u0, v0, r);
}

std::vector<std::uint8_t> RenderDiscs(const std::vector<Disc>& discs, const RenderOptions& opt) {
  const int w = opt.width_px, h = opt.height_px;
  std::vector<double> img(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), opt.bg_dn);
  const int k = opt.blur_px > 0.0 ? static_cast<int>(std::ceil(4.0 * opt.blur_px)) : 0;
  std::vector<double> kernel(static_cast<std::size_t>(2 * k + 1), 1.0);
  if (k > 0) {
    double sum = 0.0;
    for (int i = -k; i <= k; ++i)
      sum += kernel[static_cast<std::size_t>(i + k)] = std::exp(-0.5 * i * i / (opt.blur_px * opt.blur_px));
    for (double& x : kernel) x /= sum;
  }
  // Each disc is drawn into its own patch, blurred there and added: the blur is linear, and the
  // background is constant, so this equals blurring the whole image (away from its border).
  for (const Disc& d : discs) {
    const int pad = k + 2;
    const int u0 = static_cast<int>(std::floor(d.u_px - d.radius_px)) - pad;
    const int v0 = static_cast<int>(std::floor(d.v_px - d.radius_px)) - pad;
    const int pw = static_cast<int>(std::ceil(2.0 * d.radius_px)) + 2 * pad + 1;
    std::vector<double> patch(static_cast<std::size_t>(pw * pw), 0.0), tmp(patch.size(), 0.0);
    auto P = [&](std::vector<double>& a, int x, int y) -> double& { return a[static_cast<std::size_t>(y * pw + x)]; };
    const bool circle = d.minor_ratio >= 1.0;
    const double ca = std::cos(d.angle_rad), sa = std::sin(d.angle_rad);
    const double ra = d.radius_px, rb = d.radius_px * d.minor_ratio;
    constexpr int kSub = 32;
    for (int y = 0; y < pw; ++y) {
      for (int x = 0; x < pw; ++x) {
        const int u = u0 + x, v = v0 + y;
        double cover = 0.0;
        if (circle) {
          cover = DiscRectangleArea(d.u_px, d.v_px, d.radius_px, u - 0.5, u + 0.5, v - 0.5, v + 0.5);
        } else {
          // rho is 1 on the ellipse and changes by at most 1/rb per px: pixels farther than
          // 0.75 px (more than the half-diagonal) from the edge are fully in or out.
          const double xc = u - d.u_px, yc = v - d.v_px;
          const double pc = (ca * xc + sa * yc) / ra, qc = (-sa * xc + ca * yc) / rb;
          const double rho = std::sqrt(pc * pc + qc * qc);
          if (rho < 1.0 - 0.75 / rb) {
            cover = 1.0;
          } else if (rho <= 1.0 + 0.75 / rb) {
            int inside = 0;
            for (int j = 0; j < kSub; ++j) {
              for (int i = 0; i < kSub; ++i) {
                const double xs = xc - 0.5 + (i + 0.5) / kSub, ys = yc - 0.5 + (j + 0.5) / kSub;
                const double p = (ca * xs + sa * ys) / ra, q = (-sa * xs + ca * ys) / rb;
                inside += (p * p + q * q <= 1.0) ? 1 : 0;
              }
            }
            cover = static_cast<double>(inside) / (kSub * kSub);
          }
        }
        P(patch, x, y) = d.peak_dn * cover;
      }
    }
    for (int y = 0; y < pw; ++y)
      for (int x = 0; x < pw; ++x) {
        double s = 0.0;
        for (int i = -k; i <= k; ++i)
          if (x + i >= 0 && x + i < pw) s += kernel[static_cast<std::size_t>(i + k)] * P(patch, x + i, y);
        P(tmp, x, y) = s;
      }
    for (int y = 0; y < pw; ++y)
      for (int x = 0; x < pw; ++x) {
        double s = 0.0;
        for (int i = -k; i <= k; ++i)
          if (y + i >= 0 && y + i < pw) s += kernel[static_cast<std::size_t>(i + k)] * P(tmp, x, y + i);
        const int u = u0 + x, v = v0 + y;
        if (u >= 0 && u < w && v >= 0 && v < h)
          img[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] += s;
      }
  }
  std::mt19937 rng(opt.seed);
  std::normal_distribution<double> noise(0.0, opt.noise_dn > 0.0 ? opt.noise_dn : 1.0);
  std::vector<std::uint8_t> out(img.size());
  for (std::size_t i = 0; i < img.size(); ++i) {
    const double x = img[i] + (opt.noise_dn > 0.0 ? noise(rng) : 0.0);
    out[i] = static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L));
  }
  return out;
}

}  // namespace hpt::blob_extractor::testing
