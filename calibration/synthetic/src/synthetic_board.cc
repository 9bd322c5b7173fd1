#include "hpt/calib/synthetic_board.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "hpt/core/expected.h"

namespace hpt::calib {
namespace {

// Colour of the board at board-plane point (x, y): 0 dark, 1 light, -1 background.
double BoardColor(const ChessboardSpec& spec, double margin_squares, double x, double y) {
  const double sq = spec.square_mm;
  // Squares span i in [-1, cols - 1], j in [-1, rows - 1] (x in [-sq, cols * sq]); the light
  // margin is margin_squares wide around them.
  const double gx = x / sq, gy = y / sq;
  if (gx < -1.0 - margin_squares || gy < -1.0 - margin_squares || gx >= spec.cols + margin_squares ||
      gy >= spec.rows + margin_squares) {
    return -1.0;
  }
  const double fi = std::floor(gx), fj = std::floor(gy);
  if (fi < -1.0 || fj < -1.0 || fi > spec.cols - 0.5 || fj > spec.rows - 0.5) return 1.0;
  const auto parity = (static_cast<long>(fi) + static_cast<long>(fj)) & 1L;
  return parity == 0 ? 0.0 : 1.0;
}

// Whether every image border pixel's ray meets the board plane (in front of the camera) inside
// the region of the squares, x in [-sq, cols * sq], y in [-sq, rows * sq]. The border is sampled
// every 4 px (the squares span tens of pixels, so no gap between samples hides the margin).
bool BorderSeesTheSquares(const PinholeCamera& camera, const ChessboardSpec& spec, const Pose& X_C_B) {
  const Eigen::Matrix3d R = X_C_B.linear();
  const Eigen::Vector3d t = X_C_B.translation(), n = R.col(2);
  const double sq = spec.square_mm, W = camera.width_px - 0.5, H = camera.height_px - 0.5;
  auto sees = [&](double u, double v) {
    const Eigen::Vector2d xy = Unproject(camera, Eigen::Vector2d(u, v));
    const Eigen::Vector3d d(xy.x(), xy.y(), 1.0);
    const double nd = n.dot(d);
    if (std::abs(nd) < 1e-12 || n.dot(t) / nd <= 0.0) return false;
    const Eigen::Vector3d p_B = R.transpose() * ((n.dot(t) / nd) * d - t);
    return p_B.x() >= -sq && p_B.y() >= -sq && p_B.x() <= spec.cols * sq && p_B.y() <= spec.rows * sq;
  };
  for (double u = -0.5; u <= W; u += 4.0)
    if (!sees(u, -0.5) || !sees(u, H)) return false;
  for (double v = -0.5; v <= H; v += 4.0)
    if (!sees(-0.5, v) || !sees(W, v)) return false;
  return sees(W, -0.5) && sees(W, H);
}

}  // namespace

std::vector<Eigen::Vector3d> BoardCorners(const ChessboardSpec& spec) {
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j < spec.rows; ++j)
    for (int i = 0; i < spec.cols; ++i) pts.emplace_back(i * spec.square_mm, j * spec.square_mm, 0.0);
  return pts;
}

std::vector<Pose> RandomBoardPoses(const PinholeCamera& camera, const ChessboardSpec& spec, int count,
                                   const RandomViewOptions& options, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0), u01(0.0, 1.0);
  const double sq = spec.square_mm;
  // Outer extent of the printed squares (for the margin check).
  const std::vector<Eigen::Vector3d> hull = {
      {-sq, -sq, 0.0}, {spec.cols * sq, -sq, 0.0}, {-sq, spec.rows * sq, 0.0}, {spec.cols * sq, spec.rows * sq, 0.0}};
  const Eigen::Vector3d centre_B(0.5 * (spec.cols - 1) * sq, 0.5 * (spec.rows - 1) * sq, 0.0);
  std::vector<Pose> poses;
  for (int n = 0; n < count; ++n) {
    bool ok = false;
    for (int attempt = 0; attempt < 10000 && !ok; ++attempt) {
      // Tilt about a random in-plane axis, then a random spin about the normal.
      const double tilt = DegToRad(options.max_tilt_deg) * std::sqrt(u01(*rng));
      const double phi = 2.0 * kPi * u01(*rng);
      const Eigen::Vector3d axis(std::cos(phi), std::sin(phi), 0.0);
      const double spin = DegToRad(options.max_spin_deg) * unit(*rng);
      // Board faces the camera: board z axis along +z of the camera (camera looks at the face).
      const Eigen::Matrix3d R = RotationExp(tilt * axis) * RotationExp(Eigen::Vector3d(0, 0, spin));
      const double dist = options.min_distance_mm + (options.max_distance_mm - options.min_distance_mm) * u01(*rng);
      const Eigen::Vector2d c_px(camera.cx_px + options.centre_spread * camera.width_px * unit(*rng),
                                 camera.cy_px + options.centre_spread * camera.height_px * unit(*rng));
      const Eigen::Vector3d dir((c_px.x() - camera.cx_px) / camera.fx_px, (c_px.y() - camera.cy_px) / camera.fy_px, 1.0);
      const Eigen::Vector3d centre_C = dist * dir.normalized();
      const Pose X = MakePose(R, centre_C - R * centre_B);
      ok = true;
      std::vector<Eigen::Vector3d> check = BoardCorners(spec);
      if (!options.fill_image) check.insert(check.end(), hull.begin(), hull.end());
      for (const auto& p : check) {
        const Eigen::Vector3d p_C = X * p;
        if (p_C.z() <= 1.0) { ok = false; break; }
        const Eigen::Vector2d uv = Project(camera, p_C);
        if (uv.x() < options.margin_px || uv.y() < options.margin_px ||
            uv.x() > camera.width_px - 1 - options.margin_px || uv.y() > camera.height_px - 1 - options.margin_px) {
          ok = false;
          break;
        }
      }
      if (ok && options.fill_image) ok = BorderSeesTheSquares(camera, spec, X);
      if (ok) poses.push_back(X);
    }
    HPT_DEMAND(ok, "RandomBoardPoses: no pose fits the image; check distance and margin options");
  }
  return poses;
}

std::vector<BoardView> ProjectViews(const PinholeCamera& camera, const ChessboardSpec& spec,
                                    const std::vector<Pose>& X_C_B) {
  const auto corners = BoardCorners(spec);
  std::vector<BoardView> views;
  for (const auto& X : X_C_B) {
    BoardView v;
    v.board_points = corners;
    for (const auto& p : corners) v.image_points.push_back(Project(camera, X * p));
    views.push_back(std::move(v));
  }
  return views;
}

void AddPixelNoise(double sigma_px, std::mt19937_64* rng, std::vector<BoardView>* views) {
  std::normal_distribution<double> n(0.0, sigma_px);
  for (auto& v : *views)
    for (auto& p : v.image_points) p += Eigen::Vector2d(n(*rng), n(*rng));
}

cv::Mat RenderBoard(const PinholeCamera& camera, const ChessboardSpec& spec, const Pose& X_C_B,
                    const RenderOptions& options) {
  const int W = camera.width_px, H = camera.height_px;
  // Board-plane coordinates of every pixel corner (u - 0.5, v - 0.5): ray-plane intersection.
  const Eigen::Matrix3d R = X_C_B.linear();
  const Eigen::Vector3d t = X_C_B.translation();
  const Eigen::Vector3d n = R.col(2);
  const double nt = n.dot(t);
  std::vector<Eigen::Vector2d> grid(static_cast<size_t>((W + 1) * (H + 1)));
  std::vector<bool> valid(grid.size(), true);
  for (int v = 0; v <= H; ++v) {
    for (int u = 0; u <= W; ++u) {
      const Eigen::Vector2d xy = Unproject(camera, Eigen::Vector2d(u - 0.5, v - 0.5));
      const Eigen::Vector3d d(xy.x(), xy.y(), 1.0);
      const double nd = n.dot(d);
      const size_t idx = static_cast<size_t>(v * (W + 1) + u);
      if (std::abs(nd) < 1e-12 || nt / nd <= 0.0) {
        valid[idx] = false;
        continue;
      }
      const Eigen::Vector3d p_B = R.transpose() * ((nt / nd) * d - t);
      grid[idx] = p_B.head<2>();
    }
  }
  auto to_dn = [&](double c) {
    return c < 0.0 ? options.background_dn : (c == 0.0 ? options.black_dn : options.white_dn);
  };
  cv::Mat img(H, W, CV_64F);
  const int S = std::max(1, options.supersampling);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const size_t i00 = static_cast<size_t>(v * (W + 1) + u), i10 = i00 + 1;
      const size_t i01 = i00 + static_cast<size_t>(W + 1), i11 = i01 + 1;
      if (!(valid[i00] && valid[i10] && valid[i01] && valid[i11])) {
        img.at<double>(v, u) = options.background_dn;
        continue;
      }
      const Eigen::Vector2d &a = grid[i00], &b = grid[i10], &c = grid[i01], &d = grid[i11];
      const double m = options.margin_squares;
      const double c00 = BoardColor(spec, m, a.x(), a.y()), c10 = BoardColor(spec, m, b.x(), b.y());
      const double c01 = BoardColor(spec, m, c.x(), c.y()), c11 = BoardColor(spec, m, d.x(), d.y());
      // A pixel whose corners agree lies inside one square (squares span many pixels).
      if (c00 == c10 && c00 == c01 && c00 == c11) {
        img.at<double>(v, u) = to_dn(c00);
        continue;
      }
      // Straddling pixel: bilinear map of the pixel area onto the board (exact to second order),
      // S x S samples at sub-cell centres.
      double sum = 0.0;
      for (int sy = 0; sy < S; ++sy) {
        const double fy = (sy + 0.5) / S;
        for (int sx = 0; sx < S; ++sx) {
          const double fx = (sx + 0.5) / S;
          const Eigen::Vector2d p = (1 - fx) * (1 - fy) * a + fx * (1 - fy) * b + (1 - fx) * fy * c + fx * fy * d;
          sum += to_dn(BoardColor(spec, m, p.x(), p.y()));
        }
      }
      img.at<double>(v, u) = sum / (S * S);
    }
  }
  if (options.blur_sigma_px > 0.0) {
    cv::GaussianBlur(img, img, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px, cv::BORDER_REPLICATE);
  }
  if (options.noise_dn > 0.0) {
    std::mt19937_64 rng(options.seed);
    std::normal_distribution<double> noise(0.0, options.noise_dn);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) img.at<double>(v, u) += noise(rng);
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);  // saturating, rounds to nearest
  return out;
}

}  // namespace hpt::calib
