#include "plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace hpt::demo {
namespace {

// Margins of a panel around its plotting area, px; the legend sits in the right margin.
constexpr int kLeftPx = 78, kRightPx = 210, kTopPx = 46, kBottomPx = 46;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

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
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  if (std::abs(v) < 0.5 * step) v = 0;  // no "-0.00"
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void Widen(double& a, double& b) {
  const double span = b - a;
  const double pad = span > 1e-9 ? 0.05 * span : std::max(1e-3, 0.05 * std::abs(a) + 0.5);
  a -= pad;
  b += pad;
}

// A polyline in `style`: the dash pattern runs on along the whole line (not restarted per
// segment), so short segments between close points still show the style.
void DrawStyled(cv::Mat& img, const std::vector<cv::Point2d>& pts, const cv::Scalar& c, int thickness, LineStyle style) {
  if (style == LineStyle::kNone || pts.size() < 2) return;
  if (style == LineStyle::kSolid) {
    std::vector<cv::Point> p;
    for (const auto& q : pts) p.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    cv::polylines(img, p, false, c, thickness, cv::LINE_AA);
    return;
  }
  const double on = style == LineStyle::kDashed ? 10.0 : 2.0, period = style == LineStyle::kDashed ? 16.0 : 6.0;
  double phase = 0;  // distance along the line, px
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const cv::Point2d a = pts[i], d = pts[i + 1] - pts[i];
    const double len = std::hypot(d.x, d.y);
    double t = 0;
    while (t < len) {
      const double in_period = std::fmod(phase + t, period);
      const double step = in_period < on ? std::min(on - in_period, len - t) : std::min(period - in_period, len - t);
      if (in_period < on) {
        const cv::Point2d p0 = a + d * (t / len), p1 = a + d * ((t + step) / len);
        cv::line(img, {static_cast<int>(std::lround(p0.x)), static_cast<int>(std::lround(p0.y))},
                 {static_cast<int>(std::lround(p1.x)), static_cast<int>(std::lround(p1.y))}, c, thickness, cv::LINE_AA);
      }
      t += std::max(step, 1e-6);
    }
    phase += len;
  }
}

void DrawPanel(cv::Mat& img, const cv::Rect& area, const Panel& p) {
  const cv::Rect plot(area.x + kLeftPx, area.y + kTopPx, area.width - kLeftPx - kRightPx,
                      area.height - kTopPx - kBottomPx);
  const AxesFit f = FitAxes(p, plot.width, plot.height);
  auto X = [&](double v) { return plot.x + (v - f.x0) / (f.x1 - f.x0) * plot.width; };
  auto Y = [&](double v) { return plot.y + plot.height - (v - f.y0) / (f.y1 - f.y0) * plot.height; };
  auto I = [](double v) { return static_cast<int>(std::lround(v)); };
  const cv::Scalar grid(228, 228, 228), ink(40, 40, 40);

  // Bands under everything else, clipped to the plotting area.
  for (const auto& b : p.bands) {
    const cv::Scalar c(b.b, b.g, b.r);
    const double lo = std::clamp(Y(b.lo), static_cast<double>(plot.y), static_cast<double>(plot.y + plot.height));
    const double hi = std::clamp(Y(b.hi), static_cast<double>(plot.y), static_cast<double>(plot.y + plot.height));
    if (b.filled) {
      if (lo - hi >= 1) cv::rectangle(img, cv::Point(plot.x + 1, I(hi)), cv::Point(plot.x + plot.width - 1, I(lo)), c, cv::FILLED);
    } else {
      for (double v : {b.lo, b.hi}) {
        if (v < f.y0 || v > f.y1) continue;
        DrawStyled(img, {{static_cast<double>(plot.x), Y(v)}, {static_cast<double>(plot.x + plot.width), Y(v)}}, c, 1,
                   LineStyle::kDashed);
      }
    }
  }
  // Grid and ticks.
  const double xs = NiceStep(f.x1 - f.x0, 8), ys = NiceStep(f.y1 - f.y0, 6);
  for (double v = std::ceil(f.x0 / xs) * xs; v <= f.x1 + 1e-9 * xs; v += xs) {
    cv::line(img, {I(X(v)), plot.y}, {I(X(v)), plot.y + plot.height}, grid, 1);
    const std::string s = Label(v, xs);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, 0.42, 1, &base);
    cv::putText(img, s, {I(X(v)) - sz.width / 2, plot.y + plot.height + 18}, kFont, 0.42, ink, 1, cv::LINE_AA);
  }
  for (double v = std::ceil(f.y0 / ys) * ys; v <= f.y1 + 1e-9 * ys; v += ys) {
    cv::line(img, {plot.x, I(Y(v))}, {plot.x + plot.width, I(Y(v))}, grid, 1);
    const std::string s = Label(v, ys);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, 0.42, 1, &base);
    cv::putText(img, s, {plot.x - 6 - sz.width, I(Y(v)) + 5}, kFont, 0.42, ink, 1, cv::LINE_AA);
  }
  if (f.y0 < 0 && f.y1 > 0) cv::line(img, {plot.x, I(Y(0))}, {plot.x + plot.width, I(Y(0))}, cv::Scalar(170, 170, 170), 1);

  // Labels; the stretched axis says so.
  std::string x_label = p.x_label, y_label = p.y_label;
  if (!f.equal_scale && p.equal_scale) {
    char buf[96];
    if (f.y_stretch >= 1) {
      std::snprintf(buf, sizeof(buf), ", stretched %.1fx against %s", f.y_stretch, p.x_label.substr(0, 1).c_str());
      y_label += buf;
    } else {
      std::snprintf(buf, sizeof(buf), ", stretched %.1fx against %s", 1 / f.y_stretch, p.y_label.substr(0, 1).c_str());
      x_label += buf;
    }
  } else if (f.equal_scale) {
    x_label += "  (equal scales)";
  }
  cv::putText(img, p.title, {plot.x, area.y + 20}, kFont, 0.6, ink, 1, cv::LINE_AA);
  cv::putText(img, y_label, {area.x + 8, plot.y - 8}, kFont, 0.45, ink, 1, cv::LINE_AA);
  {
    int base = 0;
    const cv::Size sz = cv::getTextSize(x_label, kFont, 0.45, 1, &base);
    cv::putText(img, x_label, {plot.x + plot.width / 2 - sz.width / 2, plot.y + plot.height + 38}, kFont, 0.45, ink, 1,
                cv::LINE_AA);
  }

  // The series, clipped to the plotting area (drawn on its sub-image).
  cv::Mat roi = img(plot);
  for (const auto& s : p.series) {
    const cv::Scalar c(s.b, s.g, s.r);
    // A non-finite point ends a run: the runs are drawn apart (a gap in the line).
    std::vector<cv::Point2d> pts, run;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        pts.emplace_back(X(s.x[i]) - plot.x, Y(s.y[i]) - plot.y);
        run.push_back(pts.back());
      } else {
        DrawStyled(roi, run, c, s.thickness, s.style);
        run.clear();
      }
    }
    DrawStyled(roi, run, c, s.thickness, s.style);
    const int radius = s.marker_radius_px > 0 ? s.marker_radius_px : (pts.size() == 1 ? 2 : 0);
    if (radius > 0) {
      for (const auto& q : pts) cv::circle(roi, {I(q.x), I(q.y)}, radius, c, cv::FILLED, cv::LINE_AA);
    }
  }
  cv::rectangle(img, plot, ink, 1);

  // The legend, right of the plotting area.
  const int lx = plot.x + plot.width + 14;
  int ly = plot.y + 14;
  for (const auto& s : p.series) {
    if (s.name.empty()) continue;
    const cv::Scalar c(s.b, s.g, s.r);
    DrawStyled(img, {{static_cast<double>(lx), ly - 4.0}, {lx + 34.0, ly - 4.0}}, c, std::max(s.thickness, 1), s.style);
    if (s.marker_radius_px > 0) cv::circle(img, {lx + 17, ly - 4}, s.marker_radius_px, c, cv::FILLED, cv::LINE_AA);
    cv::putText(img, s.name, {lx + 42, ly}, kFont, 0.42, ink, 1, cv::LINE_AA);
    ly += 20;
  }
  for (const auto& b : p.bands) {
    const cv::Scalar c(b.b, b.g, b.r);
    if (b.filled) {
      cv::rectangle(img, cv::Point(lx, ly - 10), cv::Point(lx + 34, ly + 2), c, cv::FILLED);
    } else {
      DrawStyled(img, {{static_cast<double>(lx), ly - 4.0}, {lx + 34.0, ly - 4.0}}, c, 1, LineStyle::kDashed);
    }
    cv::putText(img, b.name, {lx + 42, ly}, kFont, 0.42, ink, 1, cv::LINE_AA);
    if (b.hi > f.y1 && b.lo < f.y0) {  // neither edge in view
      ly += 16;
      cv::putText(img, "(beyond the axis)", {lx + 42, ly}, kFont, 0.42, ink, 1, cv::LINE_AA);
    }
    ly += 20;
  }
}

}  // namespace

AxesFit FitAxes(const Panel& p, int width_px, int height_px) {
  AxesFit f;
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
  for (const auto& b : p.bands) {
    if (!b.fit) continue;
    y0 = std::min(y0, b.lo);
    y1 = std::max(y1, b.hi);
  }
  if (p.y_symmetric) {
    const double m = std::max(std::abs(y0), std::abs(y1));
    y0 = -m, y1 = m;
  }
  Widen(x0, x1);
  Widen(y0, y1);
  const double w = std::max(width_px, 1), h = std::max(height_px, 1);
  const double sx = (x1 - x0) / w, sy = (y1 - y0) / h;  // units per px of each axis fitted alone
  f.x0 = x0, f.x1 = x1, f.y0 = y0, f.y1 = y1;
  f.y_stretch = sx / sy;
  if (p.equal_scale) {
    const double s = std::max(sx, sy);
    // The share of its axis the narrower extent keeps under the common scale s.
    if (std::min(sx, sy) / s >= kSliverFraction) {
      const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
      f.x0 = cx - 0.5 * s * w;
      f.x1 = cx + 0.5 * s * w;
      f.y0 = cy - 0.5 * s * h;
      f.y1 = cy + 0.5 * s * h;
      f.equal_scale = true;
      f.y_stretch = 1.0;
    }
  }
  return f;
}

Status WritePlotPng(const std::filesystem::path& file, const std::vector<Panel>& panels, int width, int panel_height) {
  if (panels.empty()) return MakeError(ErrorCode::kInvalidArgument, file.string() + ": no panel to plot");
  try {
    cv::Mat img(panel_height * static_cast<int>(panels.size()), width, CV_8UC3, cv::Scalar(255, 255, 255));
    for (std::size_t i = 0; i < panels.size(); ++i) {
      DrawPanel(img, cv::Rect(0, static_cast<int>(i) * panel_height, width, panel_height), panels[i]);
    }
    // Smallest files (lossless either way): a figure is written once and read many times.
    if (!cv::imwrite(file.string(), img, {cv::IMWRITE_PNG_COMPRESSION, 9})) return MakeError(ErrorCode::kIoError, file.string() + ": cannot write the PNG");
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, file.string() + ": " + e.what());
  }
  return Ok();
}

}  // namespace hpt::demo
