#include "plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace hpt::demo {
namespace {

double NiceStep(double range, int ticks) {
  const double raw = range / std::max(ticks, 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

std::string Label(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step)));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void DrawPanel(cv::Mat& img, const cv::Rect& area, const Panel& p) {
  const int left = 80, right = 20, top = 34, bottom = 50;
  const cv::Rect plot(area.x + left, area.y + top, area.width - left - right, area.height - top - bottom);
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : p.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  auto widen = [](double& a, double& b) {
    const double span = b - a;
    const double pad = span > 1e-9 ? 0.05 * span : std::max(1e-3, 0.05 * std::abs(a) + 0.5);
    a -= pad;
    b += pad;
  };
  widen(x0, x1);
  widen(y0, y1);
  if (p.equal_scale) {
    const double sx = (x1 - x0) / plot.width, sy = (y1 - y0) / plot.height;
    const double s = std::max(sx, sy);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * plot.width;
    x1 = cx + 0.5 * s * plot.width;
    y0 = cy - 0.5 * s * plot.height;
    y1 = cy + 0.5 * s * plot.height;
  }
  auto X = [&](double v) { return plot.x + static_cast<int>(std::lround((v - x0) / (x1 - x0) * plot.width)); };
  auto Y = [&](double v) { return plot.y + plot.height - static_cast<int>(std::lround((v - y0) / (y1 - y0) * plot.height)); };
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  const double xs = NiceStep(x1 - x0, 8), ys = NiceStep(y1 - y0, 6);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1; v += xs) {
    cv::line(img, {X(v), plot.y}, {X(v), plot.y + plot.height}, grid, 1);
    cv::putText(img, Label(v, xs), {X(v) - 18, plot.y + plot.height + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  }
  for (double v = std::ceil(y0 / ys) * ys; v <= y1; v += ys) {
    cv::line(img, {plot.x, Y(v)}, {plot.x + plot.width, Y(v)}, grid, 1);
    cv::putText(img, Label(v, ys), {area.x + 8, Y(v) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink, 1, cv::LINE_AA);
  }
  cv::rectangle(img, plot, ink, 1);
  cv::putText(img, p.title, {area.x + left, area.y + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, ink, 1, cv::LINE_AA);
  cv::putText(img, p.x_label, {plot.x + plot.width / 2 - 30, area.y + area.height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              ink, 1, cv::LINE_AA);
  cv::putText(img, p.y_label, {area.x + 8, area.y + 22 + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  cv::Mat roi = img(plot);
  int legend_y = plot.y + 16;
  for (const auto& s : p.series) {
    const cv::Scalar c(s.b, s.g, s.r);
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) pts.emplace_back(X(s.x[i]) - plot.x, Y(s.y[i]) - plot.y);
    }
    if (pts.size() >= 2) cv::polylines(roi, pts, false, c, s.thickness, cv::LINE_AA);
    else if (pts.size() == 1) cv::circle(roi, pts[0], 2, c, -1);
    cv::line(img, {plot.x + plot.width - 170, legend_y - 4}, {plot.x + plot.width - 140, legend_y - 4}, c, 2);
    cv::putText(img, s.name, {plot.x + plot.width - 134, legend_y}, cv::FONT_HERSHEY_SIMPLEX, 0.42, ink, 1, cv::LINE_AA);
    legend_y += 16;
  }
}

}  // namespace

Status WritePlotPng(const std::filesystem::path& file, const std::vector<Panel>& panels, int width, int panel_height) {
  if (panels.empty()) return MakeError(ErrorCode::kInvalidArgument, file.string() + ": no panel to plot");
  try {
    cv::Mat img(panel_height * static_cast<int>(panels.size()), width, CV_8UC3, cv::Scalar(255, 255, 255));
    for (std::size_t i = 0; i < panels.size(); ++i) {
      DrawPanel(img, cv::Rect(0, static_cast<int>(i) * panel_height, width, panel_height), panels[i]);
    }
    if (!cv::imwrite(file.string(), img)) return MakeError(ErrorCode::kIoError, file.string() + ": cannot write the PNG");
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, file.string() + ": " + e.what());
  }
  return Ok();
}

}  // namespace hpt::demo
