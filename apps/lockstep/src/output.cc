// Files and plots of a lockstep session (Figures 7-9 of the paper: y vs x, z vs y, angles vs
// sample; taught, true and played back).
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "hpt/lockstep/lockstep.h"

namespace hpt::lockstep {
namespace {

struct Series {
  std::string label;
  cv::Scalar colour;
  std::vector<cv::Point2d> points;
  bool markers = false;
};

std::string Fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// A "nice" tick step (1, 2 or 5 times a power of ten) for about `count` ticks over `span`.
double TickStep(double span, int count) {
  const double raw = span / count;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

// Draws the series on white with axes, ticks, labels and a legend. Equal scale on both axes when
// `equal_axes` (paths in space), independent scales otherwise.
cv::Mat Plot(const std::string& title, const std::string& x_label, const std::string& y_label,
             const std::vector<Series>& series, bool equal_axes) {
  const int W = 900, H = 700, left = 100, right = 30, top = 50, bottom = 80;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series) {
    for (const auto& p : s.points) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
  }
  if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  auto pad = [](double* a, double* b) {
    double span = *b - *a;
    if (span < 1e-6) span = 1e-3 + std::abs(*a) * 1e-6;
    *a -= 0.08 * span, *b += 0.08 * span;
  };
  pad(&x0, &x1);
  pad(&y0, &y1);
  const double pw = W - left - right, ph = H - top - bottom;
  if (equal_axes) {
    const double s = std::max((x1 - x0) / pw, (y1 - y0) / ph);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * s * pw, x1 = cx + 0.5 * s * pw, y0 = cy - 0.5 * s * ph, y1 = cy + 0.5 * s * ph;
  }
  auto map = [&](cv::Point2d p) {
    return cv::Point(static_cast<int>(std::lround(left + (p.x - x0) / (x1 - x0) * pw)),
                     static_cast<int>(std::lround(top + (y1 - p.y) / (y1 - y0) * ph)));
  };
  const cv::Scalar black(0, 0, 0), grey(220, 220, 220);
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  // Ticks and grid.
  const double xs = TickStep(x1 - x0, 8), ys = TickStep(y1 - y0, 8);
  const int xd = std::max(0, static_cast<int>(-std::floor(std::log10(xs)))),
            yd = std::max(0, static_cast<int>(-std::floor(std::log10(ys))));
  for (double x = std::ceil(x0 / xs) * xs; x <= x1; x += xs) {
    const cv::Point a = map({x, y0}), b = map({x, y1});
    cv::line(img, a, b, grey, 1);
    cv::line(img, a, a + cv::Point(0, 6), black, 1);
    cv::putText(img, Fmt(x, xd), a + cv::Point(-25, 24), font, 0.45, black, 1, cv::LINE_AA);
  }
  for (double y = std::ceil(y0 / ys) * ys; y <= y1; y += ys) {
    const cv::Point a = map({x0, y}), b = map({x1, y});
    cv::line(img, a, b, grey, 1);
    cv::line(img, a, a - cv::Point(6, 0), black, 1);
    cv::putText(img, Fmt(y, yd), a + cv::Point(-92, 5), font, 0.45, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, map({x0, y1}), map({x1, y0}), black, 1);
  cv::putText(img, title, cv::Point(left, 32), font, 0.7, black, 2, cv::LINE_AA);
  cv::putText(img, x_label, cv::Point(left + static_cast<int>(pw / 2) - 40, H - 25), font, 0.6, black, 1, cv::LINE_AA);
  cv::putText(img, y_label, cv::Point(8, top - 12), font, 0.6, black, 1, cv::LINE_AA);
  for (const auto& s : series) {
    for (std::size_t i = 1; i < s.points.size(); ++i) {
      cv::line(img, map(s.points[i - 1]), map(s.points[i]), s.colour, 2, cv::LINE_AA);
    }
    if (s.markers) {
      for (const auto& p : s.points) cv::circle(img, map(p), 3, s.colour, 1, cv::LINE_AA);
    }
  }
  // Legend, top right, on a white box so that it stays readable over the data.
  const int legend_h = 22 * static_cast<int>(series.size()) + 8;
  cv::rectangle(img, cv::Point(W - right - 240, top + 6), cv::Point(W - right - 4, top + 6 + legend_h),
                cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, cv::Point(W - right - 240, top + 6), cv::Point(W - right - 4, top + 6 + legend_h), grey, 1);
  int ly = top + 20;
  for (const auto& s : series) {
    const cv::Point a(W - right - 230, ly);
    cv::line(img, a, a + cv::Point(30, 0), s.colour, 3, cv::LINE_AA);
    cv::putText(img, s.label, a + cv::Point(38, 5), font, 0.5, black, 1, cv::LINE_AA);
    ly += 22;
  }
  return img;
}

Status WriteText(const std::filesystem::path& file, const std::string& text) {
  return WriteFileAtomically(file, text);
}

Status WritePng(const std::filesystem::path& file, const cv::Mat& img) {
  try {
    if (!cv::imwrite(file.string(), img)) {
      return MakeError(ErrorCode::kIoError, file.string() + ": the PNG could not be written");
    }
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, file.string() + ": " + e.what());
  }
  return Ok();
}

std::string StatesCsv(const std::vector<StateVector>& v, const std::vector<double>& t) {
  std::string s = "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n";
  char buf[256];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%zu,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", i, i < t.size() ? t[i] : 0.0, v[i].x_mm,
                  v[i].y_mm, v[i].z_mm, v[i].yaw_deg, v[i].pitch_deg, v[i].roll_deg);
    s += buf;
  }
  return s;
}

}  // namespace

std::string FormatReport(const LockstepConfig& config, const LockstepResult& r) {
  const std::string frame = r.path.of == path_store::PathOf::kP ? "P" : "G";
  std::string s;
  s += "Experiment " + config.name + ": " + std::to_string(r.path.points.size()) + " vectors of " + frame + ", " +
       std::to_string(r.cycles) + " cycles, " + std::to_string(r.frames) + " frames (" +
       std::to_string(r.frames_full) + " with three sources, " + std::to_string(r.frames_position_only) +
       " position only, " + std::to_string(r.frames_lost) + " lost), flange pose " +
       (config.tracker.flange_mode == tob_tracker::FlangeMode::kLatest ? "latest (zero-order hold)"
                                                                        : "time-aligned") +
       "\n";
  const auto& cam = config.camera_timing;
  s += "Camera: " +
       std::string(cam.trigger == psvs_grabber::CameraTrigger::kFreeRun
                       ? "free-running at " + ValueToString(cam.frame_rate_hz) + " Hz"
                       : "triggered at STATUS arrival (" + ValueToString(config.status_arrival_ms) + " ms)") +
       ", exposure " + ValueToString(cam.exposure_ms) + " ms (" + std::to_string(cam.blur_samples) +
       " sub-exposures), transfer " + ValueToString(cam.transfer_ms) + " ms, stamp error " +
       ValueToString(cam.stamp_jitter_ms) + " ms; operator " + ValueToString(config.world.speed.speed_mm_s) +
       " mm/s; " + std::to_string(r.frames_dropped) + " frames superseded\n";
  if (!r.stop_reason.empty()) s += "STOPPED: " + r.stop_reason + "\n";
  s += "Segments: " + std::to_string(path_store::SegmentCount(r.path)) + ", breaks: " + std::to_string(r.path.breaks.size()) +
       "\n";
  for (const auto& b : r.path.breaks) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "  break before vector %d: %s from %.3f s to %.3f s\n", b.before_index,
                  std::string(path_store::BreakReasonName(b.reason)).c_str(), b.start_time_s, b.end_time_s);
    s += buf;
  }
  if (r.taught_errors) {
    s += path_store::FormatErrorTable(*r.taught_errors, "Taught vs true (mm, deg), this run", frame, 4) + "\n";
  }
  if (r.taught_error_over_sigma) s += "Taught vs true, " + path_store::FormatErrorOverSigma(*r.taught_error_over_sigma) + "\n\n";
  if (const auto paper = PaperTable(config.name)) {
    const char* cap = config.name == "stationary" ? "Paper, Table 1 (stationary TOB)" : "Paper, Table 2 (circular path; no SD published, shown as 0)";
    s += path_store::FormatErrorTable(*paper, cap, "G", 4) + "\n";
  } else if (config.name == "trapezium") {
    s += "Paper, Table 3 (trapezium): its numbers are not given in the reference text.\n\n";
  }
  if (r.played_errors) {
    s += path_store::FormatErrorTable(*r.played_errors, "Played back (torch tip) vs taught (mm, deg)", "T", 4) + "\n";
  }
  return s;
}

Status WriteOutputs(const LockstepConfig& config, const LockstepResult& r, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, dir.string() + ": cannot create the folder: " + ec.message());
  HPT_TRY(path_store::WritePathText(dir / "taught.txt", r.path));
  HPT_TRY(path_store::WritePathCsv(dir / "taught.csv", r.path));
  std::vector<double> times;
  for (const auto& p : r.path.points) times.push_back(p.time_s);
  HPT_TRY(WriteText(dir / "truth.csv", StatesCsv(r.truth, times)));
  HPT_TRY(WriteText(dir / "played.csv", StatesCsv(r.played, r.played_time_s)));
  HPT_TRY(WriteText(dir / "errors.txt", FormatReport(config, r)));

  const cv::Scalar blue(200, 80, 0), green(40, 160, 40), red(40, 40, 220);
  auto series = [&](const std::string& label, cv::Scalar colour, const std::vector<StateVector>& v,
                    const std::function<cv::Point2d(std::size_t, const StateVector&)>& f, bool markers) {
    Series s{label, colour, {}, markers};
    for (std::size_t i = 0; i < v.size(); ++i) s.points.push_back(f(i, v[i]));
    return s;
  };
  std::vector<StateVector> taught;
  for (const auto& p : r.path.points) taught.push_back(p.w);
  const std::string frame = r.path.of == path_store::PathOf::kP ? "P" : "G";
  auto xy = [](std::size_t, const StateVector& s) { return cv::Point2d(s.x_mm, s.y_mm); };
  auto zy = [](std::size_t, const StateVector& s) { return cv::Point2d(s.y_mm, s.z_mm); };
  {
    std::vector<Series> ss{series("taught", blue, taught, xy, true), series("true", green, r.truth, xy, false)};
    if (!r.played.empty()) ss.push_back(series("played back", red, r.played, xy, false));
    HPT_TRY(WritePng(dir / "xy.png", Plot(config.name + ": y vs x of " + frame + " (W)", "x (mm)", "y (mm)", ss, true)));
  }
  {
    std::vector<Series> ss{series("taught", blue, taught, zy, true), series("true", green, r.truth, zy, false)};
    if (!r.played.empty()) ss.push_back(series("played back", red, r.played, zy, false));
    HPT_TRY(WritePng(dir / "zy.png", Plot(config.name + ": z vs y of " + frame + " (W)", "y (mm)", "z (mm)", ss, true)));
  }
  {
    std::vector<Series> ss;
    const std::array<const char*, 3> names{"yaw", "pitch", "roll"};
    const std::array<cv::Scalar, 3> colours{blue, green, red};
    for (int a = 0; a < 3; ++a) {
      auto ang = [a](std::size_t i, const StateVector& s) {
        return cv::Point2d(static_cast<double>(i), a == 0 ? s.yaw_deg : a == 1 ? s.pitch_deg : s.roll_deg);
      };
      ss.push_back(series(std::string(names[static_cast<std::size_t>(a)]) + " taught",
                          colours[static_cast<std::size_t>(a)], taught, ang, true));
      ss.push_back(series(std::string(names[static_cast<std::size_t>(a)]) + " true",
                          colours[static_cast<std::size_t>(a)] * 0.5, r.truth, ang, false));
      if (!r.played.empty()) {
        ss.push_back(series(std::string(names[static_cast<std::size_t>(a)]) + " played back",
                            colours[static_cast<std::size_t>(a)] * 0.5 + cv::Scalar(127, 127, 127), r.played, ang,
                            false));
      }
    }
    HPT_TRY(WritePng(dir / "angles.png", Plot(config.name + ": angles of " + frame + " vs sample", "sample",
                                              "angle (deg)", ss, false)));
  }
  return Ok();
}

}  // namespace hpt::lockstep
