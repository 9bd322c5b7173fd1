#include "hpt/psvs_grabber/complex_image_twin.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "hpt/core/state_vector.h"

namespace hpt::psvs_grabber {

namespace {

const models::ParallelCamera& View(const models::PsvsCamera& cam, int view) {
  return view == 0 ? cam.right() : cam.left();
}

// The homography from ideal pixel coordinates (u, v, 1) of one view to homogeneous coordinates
// (a h, b h, h) on the disc plane, where (a, b) are along the disc axes e1, e2 about its centre
// (the back-projection of the sensor point onto the disc plane). The ray of (u, v) is O + t d with
// d = (x_n, y_n, 1); it meets the plane n . (X - C) = 0 at t = k / (n . d), k = n . (C - O); so
// a = e1 . (O - C) + k (e1 . d) / (n . d), likewise b: linear over linear in d, and d is affine in
// (u, v). The third component h = n . d carries the sign: a valid hit has t > 0, sign(h) = sign(k).
Eigen::Matrix3d DiscHomography(const models::ParallelCamera& V, const Eigen::Vector3d& C, const Eigen::Matrix3d& R) {
  const Eigen::Vector3d e1 = R.col(0), e2 = R.col(1), n = R.col(2);
  const Eigen::Vector3d q = V.centre_mm - C;
  const double k = n.dot(C - V.centre_mm);
  Eigen::Matrix3d Hd;
  Hd.row(0) = e1.dot(q) * n.transpose() + k * e1.transpose();
  Hd.row(1) = e2.dot(q) * n.transpose() + k * e2.transpose();
  Hd.row(2) = n.transpose();
  Eigen::Matrix3d M;
  M << 1.0 / V.a_u_px, -V.skew_px / (V.a_u_px * V.a_v_px), (-V.u0_px + V.skew_px * V.v0_px / V.a_v_px) / V.a_u_px,
      0.0, 1.0 / V.a_v_px, -V.v0_px / V.a_v_px, 0.0, 0.0, 1.0;
  // Normalise the sign so that valid hits have h > 0.
  return (k >= 0.0 ? 1.0 : -1.0) * Hd * M;
}

// Squared distance from the origin to segment pq.
double SegmentDistance2(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  const Eigen::Vector2d d = q - p;
  const double len2 = d.squaredNorm();
  double t = len2 > 0.0 ? -p.dot(d) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (p + t * d).squaredNorm();
}

// The part of [0, 1] where A s^2 + B s + C <= 0 (one interval, or one touching each end of
// [0, 1]): its length and its first moment, integral of s ds.
struct Covered {
  double length = 0.0;
  double moment = 0.0;
};
Covered Interval(double lo, double hi) {
  lo = std::clamp(lo, 0.0, 1.0);
  hi = std::clamp(hi, 0.0, 1.0);
  if (hi <= lo) return {};
  return {hi - lo, 0.5 * (hi * hi - lo * lo)};
}
Covered CoveredPart(double A, double B, double C) {
  const double scale = std::abs(A) + std::abs(B) + std::abs(C);
  if (scale == 0.0) return {1.0, 0.5};
  if (std::abs(A) <= 1e-13 * scale) {
    if (std::abs(B) <= 1e-13 * scale) return C <= 0.0 ? Covered{1.0, 0.5} : Covered{};
    const double root = -C / B;
    return B > 0.0 ? Interval(0.0, root) : Interval(root, 1.0);
  }
  const double disc = B * B - 4.0 * A * C;
  if (disc <= 0.0) return A < 0.0 ? Covered{1.0, 0.5} : Covered{};
  // Numerically stable roots.
  const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  double r1 = q / A, r2 = q != 0.0 ? C / q : r1;
  if (r1 > r2) std::swap(r1, r2);
  if (A > 0.0) return Interval(r1, r2);
  const Covered left = Interval(0.0, r1), right = Interval(r2, 1.0);
  return {left.length + right.length, left.moment + right.moment};
}

// Correlation kernels of the blur (cv::sepFilter2D correlates): the sampled Gaussian g (sum 1)
// and d, the correlation form of x / sigma^2 g(x) scaled so that sum_x x d(-x) = 1. A pixel
// whose lit part has first moment (mu, mv) about its centre spreads as c g + mu d_u + mv d_v,
// so the blurred image keeps the exact first moments of the area-sampled disc (its grey-weighted
// centroid is the centroid of the lit area, not of the pixel centres).
void BlurKernels(double sigma, cv::Mat* g, cv::Mat* d) {
  const int r = static_cast<int>(std::ceil(4.0 * sigma));
  *g = cv::Mat(2 * r + 1, 1, CV_32F);
  *d = cv::Mat(2 * r + 1, 1, CV_32F);
  double gs = 0.0;
  std::vector<double> gv(static_cast<std::size_t>(2 * r + 1));
  for (int k = -r; k <= r; ++k) {
    gv[static_cast<std::size_t>(k + r)] = std::exp(-0.5 * k * k / (sigma * sigma));
    gs += gv[static_cast<std::size_t>(k + r)];
  }
  double m = 0.0;
  for (int k = -r; k <= r; ++k) m += k * k * gv[static_cast<std::size_t>(k + r)] / gs;
  for (int k = -r; k <= r; ++k) {
    const double gk = gv[static_cast<std::size_t>(k + r)] / gs;
    g->at<float>(k + r) = static_cast<float>(gk);
    d->at<float>(k + r) = static_cast<float>(-k * gk / m);  // correlation offset k is x = -k
  }
}

}  // namespace

Status Glint::Validate() const {
  ConfigProblems p;
  p.Check(std::isfinite(u_px) && std::isfinite(v_px), "u_px", "glint position must be finite");
  p.Check(sigma_px > 0.0 && sigma_px <= 20.0, "sigma_px", ValueToString(sigma_px) + " is outside (0, 20]");
  p.Check(std::isfinite(peak_dn), "peak_dn", ValueToString(peak_dn) + " must be finite");
  return p.ToStatus("glint");
}

Status TwinConfig::Validate() const {
  ConfigProblems p;
  p.Merge("camera", camera.Validate());
  p.Merge("tob", tob.Validate());
  p.Check(x_f_c_mm.allFinite(), "x_f_c_mm", "must be finite");
  p.Check(x_f_c_ypr_deg.allFinite(), "x_f_c_ypr_deg", "must be finite");
  p.Check(background_dn >= 0.0 && background_dn <= 255.0, "background_dn", ValueToString(background_dn) + " is outside [0, 255]");
  p.Check(peak_dn > 0.0 && peak_dn <= 1000.0, "peak_dn", ValueToString(peak_dn) + " is outside (0, 1000]");
  p.Check(blur_sigma_px >= 0.0 && blur_sigma_px <= 5.0, "blur_sigma_px", ValueToString(blur_sigma_px) + " is outside [0, 5]");
  p.Check(read_noise_dn >= 0.0 && read_noise_dn <= 100.0, "read_noise_dn", ValueToString(read_noise_dn) + " is outside [0, 100]");
  p.Check(supersampling >= 1 && supersampling <= 64, "supersampling", ValueToString(supersampling) + " is outside [1, 64]");
  p.Check(std::isfinite(gradient_u_dn_per_px), "gradient_u_dn_per_px", "must be finite");
  p.Check(std::isfinite(gradient_v_dn_per_px), "gradient_v_dn_per_px", "must be finite");
  for (std::size_t i = 0; i < glints.size(); ++i) p.Merge("glints[" + std::to_string(i) + "]", glints[i].Validate());
  return p.ToStatus("complex-image twin config");
}

TwinConfig SxgaTwinConfig() {
  TwinConfig c;
  c.camera.image_width_px = 1280;
  c.camera.image_height_px = 1024;
  c.camera.a_u_px = 2000.0;
  c.camera.a_v_px = 2000.0;
  c.camera.u0_px = c.camera.u0_right_px = c.camera.u0_left_px = 639.5;
  c.camera.v0_px = c.camera.v0_right_px = c.camera.v0_left_px = 511.5;
  return c;
}

Expected<std::unique_ptr<ComplexImageTwin>> ComplexImageTwin::Create(const TwinConfig& config) {
  HPT_TRY(config.Validate());
  HPT_ASSIGN_OR_RETURN(models::PsvsCamera cam, models::PsvsCamera::Create(config.camera));
  HPT_ASSIGN_OR_RETURN(models::TobModel tob, models::TobModel::Create(config.tob));
  return std::unique_ptr<ComplexImageTwin>(new ComplexImageTwin(config, cam, tob));
}

ComplexImageTwin::ComplexImageTwin(const TwinConfig& config, models::PsvsCamera camera, models::TobModel tob)
    : config_(config), camera_(camera), tob_(tob), rng_(config.seed) {
  X_F_C_ = MakePose(RotationFromEulerZYX(DegToRad(config.x_f_c_ypr_deg.x()), DegToRad(config.x_f_c_ypr_deg.y()),
                                         DegToRad(config.x_f_c_ypr_deg.z())),
                    config.x_f_c_mm);
  const int w = width(), h = height();
  signal_ = cv::Mat::zeros(h, w, CV_32F);
  moment_u_ = cv::Mat::zeros(h, w, CV_32F);
  moment_v_ = cv::Mat::zeros(h, w, CV_32F);
  scratch_ = cv::Mat::zeros(h, w, CV_32F);
  if (config.blur_sigma_px > 0.0) BlurKernels(config.blur_sigma_px, &kernel_g_, &kernel_d_);
  blurred_ = cv::Mat::zeros(h, w, CV_32F);
  noise_ = cv::Mat::zeros(h, w, CV_32F);
  background_ = cv::Mat::zeros(h, w, CV_32F);
  background_u8_ = cv::Mat::zeros(h, w, CV_8UC1);
  composed_ = cv::Mat::zeros(h, w, CV_32F);
  base_ = cv::Mat(h, w, CV_32F);
  const double uc = (w - 1) / 2.0, vc = (h - 1) / 2.0;
  for (int v = 0; v < h; ++v) {
    float* row = base_.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      row[u] = static_cast<float>(config.background_dn + config.gradient_u_dn_per_px * (u - uc) +
                                  config.gradient_v_dn_per_px * (v - vc));
    }
  }
  dirty_ = cv::Rect(0, 0, 0, 0);
}

void ComplexImageTwin::Reseed(std::uint64_t seed) {
  rng_ = cv::RNG(seed);
  prepared_ = false;
}

DiscTruth ComplexImageTwin::DiscGeometry(const models::PsvsCamera& camera, int view, const Eigen::Vector3d& centre_C,
                                         const Eigen::Matrix3d& R_C_G, double radius_mm, int width_px, int height_px) {
  const models::ImagedDisc d = models::ImageDisc(camera, view, centre_C, R_C_G, radius_mm);
  DiscTruth t;
  if (!d.visible) return t;
  t.rendered = true;
  t.centre_px = d.centre_px;
  t.area_centroid_px = d.area_centroid_px;
  t.centre_ideal_px = d.centre_ideal_px;
  t.area_px2 = d.area_px2;
  t.bbox_px = d.bbox_px;
  constexpr double kMarginPx = 4.0;
  t.inside_image = d.bbox_px[0] - kMarginPx >= 0.0 && d.bbox_px[1] - kMarginPx >= 0.0 &&
                   d.bbox_px[2] + kMarginPx <= width_px - 1.0 && d.bbox_px[3] + kMarginPx <= height_px - 1.0;
  return t;
}

TwinTruth ComplexImageTwin::RenderSignal(const Pose& X_C_G, double weight, bool accumulate) {
  const int W = width(), H = height();
  if (!accumulate) {
    if (dirty_.area() > 0) {
      signal_(dirty_).setTo(0.0f);
      moment_u_(dirty_).setTo(0.0f);
      moment_v_(dirty_).setTo(0.0f);
    }
    dirty_ = cv::Rect(0, 0, 0, 0);
  }
  TwinTruth truth;
  truth.X_C_G = X_C_G;
  const Eigen::Matrix3d R = X_C_G.linear();
  const double r = tob_.disc_radius_mm();
  const double r2 = r * r;
  const int ss = config_.supersampling;
  const int blur_margin = static_cast<int>(std::ceil(4.0 * config_.blur_sigma_px)) + 1;
  for (int s = 0; s < 3; ++s) {
    const Eigen::Vector3d C = X_C_G * tob_.sources_G()[static_cast<std::size_t>(s)];
    for (int view = 0; view < 2; ++view) {
      DiscTruth& dt = truth.discs[static_cast<std::size_t>(s)][static_cast<std::size_t>(view)];
      dt = DiscGeometry(camera_, view, C, R, r, W, H);
      if (!dt.rendered || config_.occluded[static_cast<std::size_t>(s)]) {
        dt.rendered = false;
        continue;
      }
      // The window: the disc's bounding box in sensor pixels plus one pixel.
      const int i0 = std::max(0, static_cast<int>(std::floor(dt.bbox_px[0])) - 1);
      const int i1 = std::min(W - 1, static_cast<int>(std::ceil(dt.bbox_px[2])) + 1);
      const int j0 = std::max(0, static_cast<int>(std::floor(dt.bbox_px[1])) - 1);
      const int j1 = std::min(H - 1, static_cast<int>(std::ceil(dt.bbox_px[3])) + 1);
      if (i1 < i0 || j1 < j0) continue;
      const int nx = i1 - i0 + 2, ny = j1 - j0 + 2;  // corners
      const Eigen::Matrix3d Hm = DiscHomography(View(camera_, view), C, R);
      // Homogeneous disc-plane coordinates of every pixel corner (exact undistortion).
      corners_.resize(static_cast<std::size_t>(nx * ny));
      valid_.assign(static_cast<std::size_t>(nx * ny), 0);
      for (int cj = 0; cj < ny; ++cj) {
        for (int ci = 0; ci < nx; ++ci) {
          const Eigen::Vector2d corner(i0 + ci - 0.5, j0 + cj - 0.5);
          const auto ideal = camera_.Undistort(corner);
          const std::size_t k = static_cast<std::size_t>(cj * nx + ci);
          if (!ideal) continue;
          corners_[k] = Hm * Eigen::Vector3d(ideal->x(), ideal->y(), 1.0);
          valid_[k] = corners_[k].z() > 0.0 ? 1 : 0;
        }
      }
      const double inv_ss = 1.0 / ss;
      for (int j = j0; j <= j1; ++j) {
        float* row = signal_.ptr<float>(j);
        float* mu_row = moment_u_.ptr<float>(j);
        float* mv_row = moment_v_.ptr<float>(j);
        for (int i = i0; i <= i1; ++i) {
          const std::size_t k00 = static_cast<std::size_t>((j - j0) * nx + (i - i0));
          const std::size_t k10 = k00 + 1, k01 = k00 + static_cast<std::size_t>(nx), k11 = k01 + 1;
          if (!(valid_[k00] && valid_[k10] && valid_[k01] && valid_[k11])) continue;
          const Eigen::Vector3d& h00 = corners_[k00];
          const Eigen::Vector3d& h10 = corners_[k10];
          const Eigen::Vector3d& h01 = corners_[k01];
          const Eigen::Vector3d& h11 = corners_[k11];
          const Eigen::Vector2d q00 = h00.head<2>() / h00.z(), q10 = h10.head<2>() / h10.z();
          const Eigen::Vector2d q01 = h01.head<2>() / h01.z(), q11 = h11.head<2>() / h11.z();
          const int inside = (q00.squaredNorm() <= r2) + (q10.squaredNorm() <= r2) + (q01.squaredNorm() <= r2) +
                             (q11.squaredNorm() <= r2);
          double cover;
          if (inside == 4) {
            cover = 1.0;
          } else if (inside == 0 && SegmentDistance2(q00, q10) > r2 && SegmentDistance2(q10, q11) > r2 &&
                     SegmentDistance2(q11, q01) > r2 && SegmentDistance2(q01, q00) > r2) {
            continue;
          } else {
            // Edge pixel: `ss` strips (midpoint rule across them), each covered exactly along
            // its length: along a strip the homogeneous plane coordinates are linear in the
            // sensor coordinate (the ideal pixel is interpolated bilinearly between the exactly
            // undistorted corners), so the covered part is where a quadratic is <= 0. Strips run
            // across the boundary (rows where it is steep, columns where it is flat), which keeps
            // the midpoint rule away from the square-root behaviour at tangencies.
            const double f00 = q00.squaredNorm(), f10 = q10.squaredNorm(), f01 = q01.squaredNorm(),
                         f11 = q11.squaredNorm();
            const bool rows = std::abs(f10 + f11 - f00 - f01) >= std::abs(f01 + f11 - f00 - f10);
            const Eigen::Vector3d& a0 = h00;
            const Eigen::Vector3d& a1 = rows ? h01 : h10;  // across the strips
            const Eigen::Vector3d& b0 = rows ? h10 : h01;  // along a strip
            const Eigen::Vector3d& b1 = h11;
            double covered = 0.0, along = 0.0, across = 0.0;
            for (int k = 0; k < ss; ++k) {
              const double f = (k + 0.5) * inv_ss;
              const Eigen::Vector3d start = a0 + f * (a1 - a0);
              const Eigen::Vector3d dh = b0 + f * (b1 - b0) - start;
              const Covered c = CoveredPart(dh.x() * dh.x() + dh.y() * dh.y() - r2 * dh.z() * dh.z(),
                                            2.0 * (start.x() * dh.x() + start.y() * dh.y() - r2 * start.z() * dh.z()),
                                            start.x() * start.x() + start.y() * start.y() - r2 * start.z() * start.z());
              covered += c.length;
              along += c.moment - 0.5 * c.length;   // about the pixel centre
              across += (f - 0.5) * c.length;
            }
            cover = covered * inv_ss;
            mu_row[i] += static_cast<float>(weight * (rows ? along : across) * inv_ss);
            mv_row[i] += static_cast<float>(weight * (rows ? across : along) * inv_ss);
          }
          row[i] += static_cast<float>(weight * cover);
        }
      }
      const cv::Rect win(i0 - blur_margin, j0 - blur_margin, i1 - i0 + 1 + 2 * blur_margin, j1 - j0 + 1 + 2 * blur_margin);
      dirty_ = dirty_.area() > 0 ? (dirty_ | win) : win;
    }
  }
  dirty_ &= cv::Rect(0, 0, W, H);
  return truth;
}

void ComplexImageTwin::PrepareNextFrame() {
  if (prepared_) return;
  // Read noise over the whole frame, then the background.
  if (config_.read_noise_dn > 0.0) {
    rng_.fill(noise_, cv::RNG::NORMAL, 0.0, config_.read_noise_dn);
    cv::add(base_, noise_, background_);
  } else {
    base_.copyTo(background_);
  }
  // The pixels no disc reaches: background + noise + glints, quantised (convertTo rounds to
  // nearest and saturates to [0, 255]).
  if (config_.glints.empty()) {
    background_.convertTo(background_u8_, CV_8U);
  } else {
    background_.copyTo(composed_);
    AddGlints(cv::Rect(0, 0, width(), height()), composed_);
    composed_.convertTo(background_u8_, CV_8U);
  }
  prepared_ = true;
}

void ComplexImageTwin::AddGlints(const cv::Rect& roi, cv::Mat image) const {
  for (const Glint& g : config_.glints) {
    const int rad = static_cast<int>(std::ceil(4.0 * g.sigma_px));
    const int u0 = std::max(roi.x, static_cast<int>(std::floor(g.u_px)) - rad);
    const int u1 = std::min(roi.x + roi.width - 1, static_cast<int>(std::ceil(g.u_px)) + rad);
    const int v0 = std::max(roi.y, static_cast<int>(std::floor(g.v_px)) - rad);
    const int v1 = std::min(roi.y + roi.height - 1, static_cast<int>(std::ceil(g.v_px)) + rad);
    const double k = -0.5 / (g.sigma_px * g.sigma_px);
    for (int v = v0; v <= v1; ++v) {
      float* row = image.ptr<float>(v - roi.y);
      for (int u = u0; u <= u1; ++u) {
        const double du = u - g.u_px, dv = v - g.v_px;
        row[u - roi.x] += static_cast<float>(g.peak_dn * std::exp(k * (du * du + dv * dv)));
      }
    }
  }
}

void ComplexImageTwin::ComposeWindow() {
  if (dirty_.area() <= 0) return;
  cv::Mat out = composed_(dirty_);
  background_(dirty_).copyTo(out);
  cv::Mat src = signal_(dirty_);
  cv::Mat blurred = blurred_(dirty_);
  if (config_.blur_sigma_px > 0.0) {
    cv::sepFilter2D(src, blurred, CV_32F, kernel_g_, kernel_g_, cv::Point(-1, -1), 0.0, cv::BORDER_CONSTANT);
    if (config_.moment_preserving_blur) {
      cv::Mat tmp = scratch_(dirty_);
      cv::sepFilter2D(moment_u_(dirty_), tmp, CV_32F, kernel_d_, kernel_g_, cv::Point(-1, -1), 0.0, cv::BORDER_CONSTANT);
      blurred += tmp;
      cv::sepFilter2D(moment_v_(dirty_), tmp, CV_32F, kernel_g_, kernel_d_, cv::Point(-1, -1), 0.0, cv::BORDER_CONSTANT);
      blurred += tmp;
    }
  } else {
    src.copyTo(blurred);
  }
  cv::scaleAdd(blurred, config_.peak_dn, out, out);
  AddGlints(dirty_, out);
}

void ComplexImageTwin::Compose(cv::Mat* out) {
  PrepareNextFrame();
  if (out->rows != height() || out->cols != width() || out->type() != CV_8UC1) out->create(height(), width(), CV_8UC1);
  // Outside the discs' windows the prepared frame; inside, background + blurred signal + glints,
  // summed in the same order as there, so the image is what one full-frame pass would give.
  background_u8_.copyTo(*out);
  if (dirty_.area() > 0) {
    ComposeWindow();
    cv::Mat window = (*out)(dirty_);
    composed_(dirty_).convertTo(window, CV_8U);
  }
  prepared_ = false;
}

TwinTruth ComplexImageTwin::Render(const Pose& X_C_G, cv::Mat* out) {
  TwinTruth truth = RenderSignal(X_C_G);
  Compose(out);
  return truth;
}

TwinTruth ComplexImageTwin::RenderExposure(std::span<const Pose> X_C_G_sub, const Pose& X_C_G_mid, cv::Mat* out) {
  if (X_C_G_sub.empty()) return Render(X_C_G_mid, out);
  const double w = 1.0 / static_cast<double>(X_C_G_sub.size());
  for (std::size_t i = 0; i < X_C_G_sub.size(); ++i) RenderSignal(X_C_G_sub[i], w, i > 0);
  // The truth of the mid-exposure pose, with the occlusion flags as rendered.
  TwinTruth truth;
  truth.X_C_G = X_C_G_mid;
  for (std::size_t s = 0; s < 3; ++s) {
    for (int view = 0; view < 2; ++view) {
      DiscTruth& dt = truth.discs[s][static_cast<std::size_t>(view)];
      dt = DiscGeometry(camera_, view, X_C_G_mid * tob_.sources_G()[s], X_C_G_mid.linear(), tob_.disc_radius_mm(),
                        width(), height());
      if (config_.occluded[s]) dt.rendered = false;
    }
  }
  Compose(out);
  return truth;
}

TwinTruth ComplexImageTwin::RenderFromWorld(const Pose& X_W_G, const Pose& X_W_F, cv::Mat* out) {
  return Render((X_W_F * X_F_C_).inverse() * X_W_G, out);
}

TwinTruth ComplexImageTwin::RenderFloat(const Pose& X_C_G, cv::Mat* out_float) {
  TwinTruth truth = RenderSignal(X_C_G);
  PrepareNextFrame();
  background_.copyTo(composed_);
  AddGlints(cv::Rect(0, 0, width(), height()), composed_);
  ComposeWindow();
  composed_.copyTo(*out_float);
  prepared_ = false;
  if (config_.quantise) {
    for (int v = 0; v < out_float->rows; ++v) {
      float* row = out_float->ptr<float>(v);
      for (int u = 0; u < out_float->cols; ++u) row[u] = std::clamp(std::nearbyint(row[u]), 0.0f, 255.0f);
    }
  }
  return truth;
}

}  // namespace hpt::psvs_grabber
