#include "hpt/psvs_grabber/device_clock.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "hpt/core/config.h"

namespace hpt::psvs_grabber {

Status DeviceClockConfig::Validate() const {
  ConfigProblems p;
  p.Check(window_s > 0.0 && window_s <= 3600.0, "window_s", ValueToString(window_s) + " is not in (0, 3600] s");
  p.Check(max_points >= 2 && max_points <= 65536, "max_points", ValueToString(max_points) + " is not in [2, 65536]");
  p.Check(min_drift_span_s >= 0.0 && min_drift_span_s <= window_s, "min_drift_span_s",
          ValueToString(min_drift_span_s) + " is not in [0, window_s = " + ValueToString(window_s) + "] s");
  p.Check(max_drift_ppm > 0.0 && max_drift_ppm <= 1e5, "max_drift_ppm",
          ValueToString(max_drift_ppm) + " is not in (0, 1e5] ppm");
  p.Check(max_step_ms > 0.0 && std::isfinite(max_step_ms), "max_step_ms", ValueToString(max_step_ms) + " must be > 0 ms");
  return p.ToStatus("device clock config");
}

DeviceClockMapper::DeviceClockMapper(const DeviceClockConfig& config) : config_(config) {}

void DeviceClockMapper::Reset() {
  points_.clear();
  have_last_mapped_ = false;
  estimate_ = {};
}

TimeNs DeviceClockMapper::Map(TimeNs device_ns, TimeNs host_received_ns) {
  const auto restart = [&] {
    points_.clear();
    base_device_ns_ = device_ns;
    base_offset_ns_ = host_received_ns - device_ns;
  };
  if (points_.empty()) {
    restart();
  } else if (device_ns <= last_device_ns_) {
    restart();  // the device clock went back (reset, or another camera at the same address)
    ++steps_;
  }
  Point p{static_cast<double>(device_ns - base_device_ns_),
          static_cast<double>((host_received_ns - device_ns) - base_offset_ns_)};
  if (!points_.empty() && p.y < LineAt(p.x) - config_.max_step_ms * 1e6) {
    restart();  // earlier than any latency allows: the device clock stepped forward
    ++steps_;
    p = Point{0.0, 0.0};
  }
  last_device_ns_ = device_ns;
  points_.push_back(p);
  const double window_ns = config_.window_s * 1e9;
  while (points_.size() > static_cast<std::size_t>(config_.max_points) || points_.front().x < p.x - window_ns) {
    points_.pop_front();
  }
  Fit();
  TimeNs mapped = device_ns + base_offset_ns_ + static_cast<TimeNs>(std::llround(LineAt(p.x)));
  if (have_last_mapped_ && mapped <= last_mapped_ns_) mapped = last_mapped_ns_ + 1;
  last_mapped_ns_ = mapped;
  have_last_mapped_ = true;
  return mapped;
}

void DeviceClockMapper::Fit() {
  double min_y = points_.front().y;
  double sum_x = 0.0;
  for (const Point& q : points_) {
    min_y = std::min(min_y, q.y);
    sum_x += q.x;
  }
  // Fallback: the least offset, no drift.
  line_a_ = min_y;
  line_k_ = 0.0;
  line_x0_ = 0.0;
  const double span = points_.back().x - points_.front().x;
  const bool long_enough = points_.size() >= 2 && span >= config_.min_drift_span_s * 1e9 && span > 0.0;
  bool estimated = false;
  if (long_enough) {
    // The lower convex hull (points arrive sorted by x, strictly increasing).
    std::vector<Point> hull;
    hull.reserve(points_.size());
    for (const Point& q : points_) {
      while (hull.size() >= 2) {
        const Point& o = hull[hull.size() - 2];
        const Point& a = hull.back();
        const double cross = (a.x - o.x) * (q.y - o.y) - (a.y - o.y) * (q.x - o.x);
        if (cross > 0.0) break;
        hull.pop_back();
      }
      hull.push_back(q);
    }
    const double mean_x = sum_x / static_cast<double>(points_.size());
    std::size_t i = 0;
    while (i + 2 < hull.size() && hull[i + 1].x < mean_x) ++i;
    if (hull.size() >= 2) {
      const Point& a = hull[i];
      const Point& b = hull[i + 1];
      const double k = (b.y - a.y) / (b.x - a.x);
      if (std::abs(k) <= config_.max_drift_ppm * 1e-6) {
        line_k_ = k;
        line_x0_ = mean_x;
        line_a_ = a.y + k * (mean_x - a.x);
        estimated = true;
      }
    }
  }
  estimate_.reference_device_ns = base_device_ns_ + static_cast<TimeNs>(std::llround(line_x0_));
  estimate_.offset_ns = base_offset_ns_ + static_cast<TimeNs>(std::llround(line_a_));
  estimate_.drift = line_k_;
  estimate_.points = points_.size();
  estimate_.drift_estimated = estimated;
}

}  // namespace hpt::psvs_grabber
