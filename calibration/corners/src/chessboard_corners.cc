#include "hpt/calib/chessboard_corners.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace hpt::calib {
namespace {

using Corners = std::vector<Eigen::Vector2d>;

double MedianSpacing(const Corners& pts) {
  std::vector<double> nn;
  for (size_t i = 0; i < pts.size(); ++i) {
    double best = 1e300;
    for (size_t j = 0; j < pts.size(); ++j)
      if (i != j) best = std::min(best, (pts[i] - pts[j]).norm());
    nn.push_back(best);
  }
  std::nth_element(nn.begin(), nn.begin() + static_cast<long>(nn.size() / 2), nn.end());
  return nn[nn.size() / 2];
}

// Orders unordered inner corners into the cols x rows grid: the convex hull reduced to a
// quadrilateral gives the four outer corners; a homography from them to grid coordinates must
// round every point to a distinct cell. Among the valid assignments, the one with the board's
// front-face handedness (x right, y down) and its (0, 0) nearest the image origin is kept.
std::optional<Corners> OrderGrid(const Corners& pts, int cols, int rows) {
  if (pts.size() != static_cast<size_t>(cols * rows)) return std::nullopt;
  std::vector<cv::Point2f> cvp;
  for (const auto& p : pts) cvp.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  std::vector<cv::Point2f> hull, quad;
  cv::convexHull(cvp, hull);
  const double perim = cv::arcLength(hull, true);
  for (double eps = 0.01; eps < 0.2 && quad.size() != 4; eps += 0.005) cv::approxPolyDP(hull, quad, eps * perim, true);
  if (quad.size() != 4) return std::nullopt;
  std::optional<Corners> best;
  double best_dist = 1e300;
  const std::vector<cv::Point2f> grid_cw = {{0.f, 0.f}, {static_cast<float>(cols - 1), 0.f},
                                            {static_cast<float>(cols - 1), static_cast<float>(rows - 1)},
                                            {0.f, static_cast<float>(rows - 1)}};
  for (int s = 0; s < 4; ++s) {
    for (int dir = 0; dir < 2; ++dir) {
      std::vector<cv::Point2f> src(4);
      for (int k = 0; k < 4; ++k) src[static_cast<size_t>(k)] = quad[static_cast<size_t>((s + (dir == 0 ? k : 4 - k)) % 4)];
      const cv::Mat H = cv::getPerspectiveTransform(src, grid_cw);
      std::vector<cv::Point2f> mapped;
      cv::perspectiveTransform(cvp, mapped, H);
      Corners ordered(pts.size());
      std::vector<bool> used(pts.size(), false);
      bool ok = true;
      for (size_t i = 0; i < mapped.size() && ok; ++i) {
        const int gi = static_cast<int>(std::lround(mapped[i].x)), gj = static_cast<int>(std::lround(mapped[i].y));
        if (gi < 0 || gj < 0 || gi >= cols || gj >= rows || std::abs(mapped[i].x - static_cast<float>(gi)) > 0.45f ||
            std::abs(mapped[i].y - static_cast<float>(gj)) > 0.45f) {
          ok = false;
          break;
        }
        const size_t idx = static_cast<size_t>(gj * cols + gi);
        if (used[idx]) ok = false;
        used[idx] = true;
        ordered[idx] = pts[i];
      }
      if (!ok) continue;
      // Handedness: (next column - origin) x (next row - origin) > 0 in image coordinates.
      const Eigen::Vector2d a = ordered[1] - ordered[0], b = ordered[static_cast<size_t>(cols)] - ordered[0];
      if (a.x() * b.y() - a.y() * b.x() <= 0.0) continue;
      const double d = ordered[0].norm();
      if (d < best_dist) {
        best_dist = d;
        best = ordered;
      }
    }
  }
  return best;
}

// Foerstner's gradient-orthogonality refinement (cv::cornerSubPix) on the image smoothed with a
// 1 px Gaussian in float, which suppresses the noise and the staircase of sharp edges.
void RefineSubpix(const cv::Mat& gray, int half_window, Corners* pts) {
  cv::Mat smooth;
  gray.convertTo(smooth, CV_32F);
  cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), 1.0);
  std::vector<cv::Point2f> cvp;
  for (const auto& p : *pts) cvp.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  cv::cornerSubPix(smooth, cvp, cv::Size(half_window, half_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-4));
  for (size_t i = 0; i < cvp.size(); ++i) (*pts)[i] = Eigen::Vector2d(cvp[i].x, cvp[i].y);
}

int WindowFor(const Corners& pts, const CornerOptions& options) {
  if (options.subpix_window_px > 0) return options.subpix_window_px;
  return std::max(2, static_cast<int>(std::lround(MedianSpacing(pts) / 4.0)));
}

// The paper's template detector (see the header for the steps).
std::optional<Corners> DetectTemplate(const cv::Mat& gray, const CornerOptions& options) {
  cv::Mat dark;
  cv::threshold(gray, dark, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  cv::Mat eroded;
  cv::erode(dark, eroded, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)), cv::Point(-1, -1), 2);
  const int W = gray.cols, H = gray.rows;
  // Seeds: centre of an all-dark 9x9 cross (17 pixels), else of a 5x5 cross (9 pixels).
  auto cross_ok = [&](int u, int v, int h) {
    if (u < h || v < h || u >= W - h || v >= H - h) return false;
    for (int k = -h; k <= h; ++k)
      if (!eroded.at<uchar>(v, u + k) || !eroded.at<uchar>(v + k, u)) return false;
    return true;
  };
  std::vector<std::pair<int, int>> seeds;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      if (eroded.at<uchar>(v, u) && (cross_ok(u, v, 4) || cross_ok(u, v, 2))) seeds.emplace_back(u, v);
  // Ordered segmentation: seeds by distance from the initial point (the image origin).
  std::sort(seeds.begin(), seeds.end(), [](const auto& a, const auto& b) {
    return a.first * a.first + a.second * a.second < b.first * b.first + b.second * b.second;
  });
  cv::Mat labels(H, W, CV_32S, cv::Scalar(0));
  struct Square {
    std::vector<cv::Point> pixels;
    bool touches_border = false;
  };
  std::vector<Square> squares;
  for (const auto& [su, sv] : seeds) {
    if (labels.at<int>(sv, su) != 0) continue;
    Square sq;
    const int id = static_cast<int>(squares.size()) + 1;
    std::deque<cv::Point> q{cv::Point(su, sv)};
    labels.at<int>(sv, su) = id;
    while (!q.empty()) {
      const cv::Point p = q.front();
      q.pop_front();
      sq.pixels.push_back(p);
      if (p.x == 0 || p.y == 0 || p.x == W - 1 || p.y == H - 1) sq.touches_border = true;
      const cv::Point nb[4] = {{p.x + 1, p.y}, {p.x - 1, p.y}, {p.x, p.y + 1}, {p.x, p.y - 1}};
      for (const auto& n : nb) {
        if (n.x < 0 || n.y < 0 || n.x >= W || n.y >= H) continue;
        if (!eroded.at<uchar>(n) || labels.at<int>(n) != 0) continue;
        labels.at<int>(n) = id;
        q.push_back(n);
      }
    }
    squares.push_back(std::move(sq));
  }
  // Corners of each square by the X templates.
  std::vector<Eigen::Vector2d> found;
  std::vector<int> found_count;
  std::vector<double> sides;
  for (const auto& sq : squares) {
    if (sq.touches_border || sq.pixels.size() < 50) continue;
    std::vector<cv::Point> hull, poly;
    cv::convexHull(sq.pixels, hull);
    const double perim = cv::arcLength(hull, true);
    for (double eps = 0.02; eps < 0.15 && poly.size() != 4; eps += 0.01) cv::approxPolyDP(hull, poly, eps * perim, true);
    if (poly.size() != 4) continue;
    const double side = perim / 4.0;
    sides.push_back(side);
    Eigen::Vector2d c(0, 0);
    for (const auto& p : poly) c += Eigen::Vector2d(p.x, p.y);
    c /= 4.0;
    for (const auto& vtx : poly) {
      const Eigen::Vector2d vp(vtx.x, vtx.y);
      const Eigen::Vector2d d = (vp - c).normalized();  // diagonal through this vertex, outwards
      // The other diagonal, through the neighbouring vertices' midpoint directions.
      const Eigen::Vector2d e(-d.y(), d.x());
      const int R = std::max(3, static_cast<int>(0.15 * side));
      // Template response: the number of the 16 leg pixels with the expected colour. The
      // cluster is the set of pixels at the peak response (at least 14 of 16).
      std::vector<std::pair<int, Eigen::Vector2d>> resp;
      int best = 0;
      for (int dv = -R; dv <= R; ++dv) {
        for (int du = -R; du <= R; ++du) {
          const Eigen::Vector2d p = vp + Eigen::Vector2d(du, dv);
          int score = 0;
          for (int k = 2; k <= 5; ++k) {
            const Eigen::Vector2d legs[4] = {p + k * d, p - k * d, p + k * e, p - k * e};
            const bool want_dark[4] = {true, true, false, false};
            for (int l = 0; l < 4; ++l) {
              const int x = static_cast<int>(std::lround(legs[l].x())), y = static_cast<int>(std::lround(legs[l].y()));
              if (x >= 0 && y >= 0 && x < W && y < H && (dark.at<uchar>(y, x) != 0) == want_dark[l]) ++score;
            }
          }
          // "C" type (centre square colour) and "S" type (centre substrate) both count.
          resp.emplace_back(score, p);
          best = std::max(best, score);
        }
      }
      if (best < 14) continue;  // outer board corner (opposite leg on substrate) or no corner
      Eigen::Vector2d sum(0, 0);
      int n = 0;
      for (const auto& [score, p] : resp) {
        if (score == best) {
          sum += p;
          ++n;
        }
      }
      const Eigen::Vector2d peak = sum / n;
      bool merged = false;
      for (size_t i = 0; i < found.size(); ++i) {
        if ((found[i] - peak).norm() < 0.25 * side) {
          found[i] = (found[i] * found_count[i] + peak) / (found_count[i] + 1);
          ++found_count[i];
          merged = true;
          break;
        }
      }
      if (!merged) {
        found.push_back(peak);
        found_count.push_back(1);
      }
    }
  }
  auto ordered = OrderGrid(found, options.cols, options.rows);
  if (!ordered) return std::nullopt;
  if (options.refine_subpixel) RefineSubpix(gray, WindowFor(*ordered, options), &*ordered);
  return ordered;
}

// One concrete detector (not kAuto) on a grey image.
std::optional<Corners> RunDetector(const cv::Mat& gray, CornerDetector detector, const CornerOptions& options) {
  const cv::Size size(options.cols, options.rows);
  switch (detector) {
    case CornerDetector::kTemplate:
      return DetectTemplate(gray, options);
    case CornerDetector::kOpenCv: {
      std::vector<cv::Point2f> c;
      if (!cv::findChessboardCorners(gray, size, c, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
        return std::nullopt;
      Corners pts;
      for (const auto& p : c) pts.emplace_back(p.x, p.y);
      if (options.refine_subpixel) RefineSubpix(gray, WindowFor(pts, options), &pts);
      return OrderGrid(pts, options.cols, options.rows);
    }
    case CornerDetector::kOpenCvSectorBased: {
      std::vector<cv::Point2f> c;
      if (!cv::findChessboardCornersSB(gray, size, c, cv::CALIB_CB_ACCURACY | cv::CALIB_CB_NORMALIZE_IMAGE))
        return std::nullopt;
      Corners pts;
      for (const auto& p : c) pts.emplace_back(p.x, p.y);
      // The SB corners carry a position-dependent error of ~0.15 px RMS on rendered boards (not
      // a constant offset); the same refinement as the other detectors removes it.
      if (options.refine_subpixel) RefineSubpix(gray, WindowFor(pts, options), &pts);
      return OrderGrid(pts, options.cols, options.rows);
    }
    case CornerDetector::kAuto:
      break;
  }
  HPT_DEMAND(false, "RunDetector: kAuto is resolved by the caller");
  return std::nullopt;
}

}  // namespace

const char* CornerDetectorName(CornerDetector detector) {
  switch (detector) {
    case CornerDetector::kTemplate: return "template";
    case CornerDetector::kOpenCv: return "opencv";
    case CornerDetector::kOpenCvSectorBased: return "opencv_sb";
    case CornerDetector::kAuto: return "auto";
  }
  return "?";
}

Expected<CornerDetector> ParseCornerDetector(std::string_view name) {
  for (const auto d : {CornerDetector::kAuto, CornerDetector::kTemplate, CornerDetector::kOpenCv,
                       CornerDetector::kOpenCvSectorBased}) {
    if (name == CornerDetectorName(d)) return d;
  }
  return MakeError(ErrorCode::kInvalidArgument,
                   "detector '" + std::string(name) + "' is not one of auto, template, opencv, opencv_sb");
}

Expected<std::optional<ChessboardDetection>> FindChessboard(const cv::Mat& image, const CornerOptions& options) {
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, "DetectChessboard: empty image");
  if (options.cols < 2 || options.rows < 2) {
    return MakeError(ErrorCode::kInvalidArgument, "DetectChessboard: cols " + std::to_string(options.cols) +
                                                      " and rows " + std::to_string(options.rows) + " must be >= 2");
  }
  try {
    cv::Mat gray;
    if (image.channels() == 3) {
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    } else if (image.channels() == 1 && image.depth() == CV_8U) {
      gray = image;
    } else {
      return MakeError(ErrorCode::kInvalidArgument, "DetectChessboard: need 8-bit grey or BGR, got type " +
                                                        std::to_string(image.type()));
    }
    // kAuto: the paper's detector first, OpenCV's as the fallback (see the header).
    const std::vector<CornerDetector> order =
        options.detector == CornerDetector::kAuto
            ? std::vector<CornerDetector>{CornerDetector::kTemplate, CornerDetector::kOpenCv,
                                          CornerDetector::kOpenCvSectorBased}
            : std::vector<CornerDetector>{options.detector};
    for (const CornerDetector d : order) {
      auto corners = RunDetector(gray, d, options);
      if (corners) return std::optional<ChessboardDetection>(ChessboardDetection{std::move(*corners), d});
    }
    return std::optional<ChessboardDetection>{};
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, std::string("DetectChessboard: OpenCV failed: ") + e.what());
  }
}

Expected<std::optional<std::vector<Eigen::Vector2d>>> DetectChessboard(const cv::Mat& image,
                                                                       const CornerOptions& options) {
  HPT_ASSIGN_OR_RETURN(auto found, FindChessboard(image, options));
  if (!found) return std::optional<Corners>{};
  return std::optional<Corners>(std::move(found->corners));
}

}  // namespace hpt::calib
