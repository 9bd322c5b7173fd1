#include "report.h"

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>

#include "hpt/core/config.h"
#include "hpt/core/state_vector.h"
#include "hpt/host/host_timing.h"
#include "hpt/path_store/path_recorder.h"
#include "plot.h"

namespace hpt::demo {

std::string FrameName(path_store::PathOf of) {
  return of == path_store::PathOf::kG ? "TOB frame G" : "driver tip P";
}

Stats ComputeStats(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double f) { return v[std::min(v.size() - 1, static_cast<std::size_t>(std::floor(f * static_cast<double>(v.size() - 1) + 0.5)))]; };
  s.p50 = q(0.5);
  s.p90 = q(0.9);
  s.p99 = q(0.99);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

namespace {

// The camera stamps an exposure on its own host's clock when the triggering robot state arrives,
// and the monitor puts the robot states on that clock with an offset known to about a
// millisecond: the trigger of an exposure is the latest robot state at most this much after it...
constexpr TimeNs kTriggerSlackNs = 2 * kNsPerMs;
// ...that it follows by at most this much (a robot state is delivered well within a cycle).
constexpr TimeNs kTriggerWindowNs = 14 * kNsPerMs;

// The stamp of the robot state that triggered the exposure at `capture_ns` (`status` sorted),
// or empty when none did (a screw stamped with the time it was sent).
std::optional<TimeNs> TriggerOf(const std::vector<TimeNs>& status, TimeNs capture_ns) {
  auto it = std::upper_bound(status.begin(), status.end(), capture_ns + kTriggerSlackNs);
  if (it == status.begin()) return std::nullopt;
  --it;
  if (capture_ns - *it > kTriggerWindowNs) return std::nullopt;
  return *it;
}

// The number of breaks of each reason, in the order of EnumNames.
std::vector<std::pair<std::string, int>> BreaksPerReason(const std::vector<path_store::PathBreak>& breaks) {
  std::vector<std::pair<std::string, int>> out;
  for (const auto& e : EnumNames(path_store::BreakReason{})) {
    const auto n = std::count_if(breaks.begin(), breaks.end(), [&](const auto& b) { return b.reason == e.value; });
    out.emplace_back(std::string(e.name), static_cast<int>(n));
  }
  return out;
}

}  // namespace

DemoReport Analyse(const MonitorData& d, const path_store::Path& taught, const Pose& X_F_T) {
  DemoReport r;
  r.of = taught.of;
  r.taught_points = taught.points.size();
  for (const auto& p : taught.points) {
    const double step = r.taught.empty() ? 0.0
                                         : std::hypot(p.w.x_mm - r.taught.back().x_mm, p.w.y_mm - r.taught.back().y_mm,
                                                      p.w.z_mm - r.taught.back().z_mm);
    r.taught_arc_mm.push_back(r.taught_arc_mm.empty() ? 0.0 : r.taught_arc_mm.back() + step);
    r.taught.push_back(p.w);
    if (p.sources_seen == 3) ++r.points_with_three_sources;
  }
  r.breaks = taught.breaks;
  r.segments = path_store::SegmentCount(taught);
  {
    std::vector<double> steps = path_store::StepsWithinSegments(taught);
    if (!steps.empty()) {
      r.max_segment_step_mm = *std::max_element(steps.begin(), steps.end());
      std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
      r.median_step_mm = steps[steps.size() / 2];
    }
    for (const auto& b : taught.breaks) {
      const auto k = static_cast<std::size_t>(b.before_index);
      if (k == 0 || k >= taught.points.size()) {
        r.break_gap_mm.push_back(0.0);
        continue;
      }
      const auto& a = taught.points[k - 1].w;
      const auto& c = taught.points[k].w;
      r.break_gap_mm.push_back(std::hypot(c.x_mm - a.x_mm, c.y_mm - a.y_mm, c.z_mm - a.z_mm));
    }
  }
  // Truth of each taught vector: the combination of the truth at its window's frames (the
  // frame_used full-pose images up to the window's last, each at its capture time; the world's
  // samples, one per STATUS, interpolated there), of the frame the path records (G, or
  // P = G * X_G_P). A free-running camera's frames fall between the world's samples.
  std::vector<TruthSample> truth = d.truth;
  std::sort(truth.begin(), truth.end(), [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; });
  r.truth_samples = truth.size();
  std::vector<TimeNs> full_frames;
  for (const auto& f : d.tob) {
    if (f.status == msg::kTobFull) full_frames.push_back(f.stamp_ns);
  }
  std::sort(full_frames.begin(), full_frames.end());
  const bool of_g = taught.of == path_store::PathOf::kG;
  // The true pose at t between the world's samples; nullopt outside them.
  const auto truth_at = [&](TimeNs t) -> std::optional<Pose> {
    auto b = std::lower_bound(truth.begin(), truth.end(), t, [](const TruthSample& s, TimeNs v) { return s.stamp_ns < v; });
    if (b == truth.end() || (b == truth.begin() && b->stamp_ns != t)) return std::nullopt;
    const Pose& pb = of_g ? b->X_W_G : b->X_W_P;
    if (b->stamp_ns == t) return pb;
    const auto a = b - 1;
    const double f = static_cast<double>(t - a->stamp_ns) / static_cast<double>(b->stamp_ns - a->stamp_ns);
    return InterpolatePose(of_g ? a->X_W_G : a->X_W_P, pb, f);
  };
  path_store::PathRecorderConfig mean_cfg;
  mean_cfg.filter = path_store::PathFilter::kMean;
  // The monitor's readers may match a moment after the world and the client start publishing:
  // a vector whose path point or truth was not seen is left out of the comparison (and counted).
  std::vector<StateVector> truth_of_taught;
  std::vector<StateVector> taught_with_truth;
  std::vector<path_store::PathPoint> points_with_truth;
  std::vector<double> arc_with_truth;
  for (std::size_t k = 0; k < taught.points.size(); ++k) {
    const auto& p = taught.points[k];
    const PathPointSample* msg = nullptr;
    for (const auto& m : d.points) {
      if (static_cast<int>(m.index) == p.index) msg = &m;
    }
    if (msg == nullptr) {
      ++r.vectors_without_message;
      continue;
    }
    // The vector's frames: the ones it combines, as the path store sent them (its robust mean's
    // kept frames). Without them, its last frames_used full frames; when the monitor saw fewer
    // TOB states than that before the vector (it matched the client after the session began),
    // the world's truth samples stand for them: the world samples the truth at every exposure,
    // and its truth writer keeps its history for a late reader (topics.h, kSimTruthHistory).
    const std::ptrdiff_t want = std::max(p.frames_used, 1);
    std::vector<TimeNs> frames;
    const auto end = std::upper_bound(full_frames.begin(), full_frames.end(), msg->stamp_ns);
    if (!msg->kept_stamps_ns.empty()) {
      frames = msg->kept_stamps_ns;
    } else if (end - full_frames.begin() >= want) {
      frames.assign(end - want, end);
    } else {
      const auto t_end = std::upper_bound(truth.begin(), truth.end(), msg->stamp_ns,
                                          [](TimeNs v, const TruthSample& s) { return v < s.stamp_ns; });
      for (auto it = t_end - std::min<std::ptrdiff_t>(want, t_end - truth.begin()); it != t_end; ++it) {
        frames.push_back(it->stamp_ns);
      }
    }
    const auto n = static_cast<std::ptrdiff_t>(frames.size());
    std::vector<Pose> poses;
    for (const TimeNs f : frames) {
      if (auto x = truth_at(f)) poses.push_back(*x);
    }
    if (poses.empty() || static_cast<std::ptrdiff_t>(poses.size()) != n) {
      ++r.vectors_without_truth;
      continue;
    }
    ++r.vectors_with_truth;
    truth_of_taught.push_back(ToStateVector(path_store::CombinePoses(poses, mean_cfg)));
    points_with_truth.push_back(p);
    taught_with_truth.push_back(r.taught[k]);
    arc_with_truth.push_back(r.taught_arc_mm[k]);
  }
  if (!truth_of_taught.empty() && truth_of_taught.size() == taught_with_truth.size() &&
      truth_of_taught.size() * 10 >= r.taught.size() * 9) {
    if (auto t = path_store::ComputeErrors(taught_with_truth, truth_of_taught)) {
      r.taught_vs_truth = *t;
      r.have_truth = true;
      r.truth = truth_of_taught;
      r.taught_with_truth = taught_with_truth;
      for (const auto& p : points_with_truth) r.sigma_with_truth_mm.push_back(path_store::SigmasMmDeg(p.cov).head<3>());
      r.truth_arc_mm = arc_with_truth;
    }
    if (auto z = path_store::ComputeErrorOverSigma(points_with_truth, truth_of_taught); z && z->count > 0) {
      r.error_over_sigma = *z;
    }
  }
  for (const auto& sp : d.set_points) {
    if (sp.move == msg::kMoveTransit) {
      ++r.set_points_transit;
    } else if (sp.move == msg::kMoveHold) {
      ++r.set_points_hold;
    } else {
      ++r.set_points_weld;
    }
  }
  // Played back: the tool path from the first set point on.
  if (!d.set_points.empty() && !r.taught.empty()) {
    const TimeNs start = d.set_points.front().rx_ns;
    std::vector<Pose> tool;
    for (const auto& s : d.robot) {
      if (s.stamp_ns + d.robot_stamp_lead_ns < start) continue;
      tool.push_back(s.X_W_F * X_F_T);
      r.played_path.push_back({s.stamp_ns, s.cycle, ToStateVector(tool.back())});
    }
    if (!tool.empty()) {
      std::vector<StateVector> nearest;
      double sum2 = 0;
      for (const auto& p : taught.points) {
        const Eigen::Vector3d q(p.w.x_mm, p.w.y_mm, p.w.z_mm);
        // The nearest point of the played path (the polyline through the robot states, poses
        // interpolated along it), not the nearest state: states lie 1-2 mm apart, and a STATUS
        // composed before the last CORRECTION landed repeats the one before (alter_adapter.h).
        Pose best_pose = tool.front();
        double best_d = (tool.front().translation() - q).norm();
        for (std::size_t i = 0; i + 1 < tool.size(); ++i) {
          const Eigen::Vector3d a = tool[i].translation(), b = tool[i + 1].translation();
          const double len2 = (b - a).squaredNorm();
          const double u = len2 > 0 ? std::clamp((q - a).dot(b - a) / len2, 0.0, 1.0) : 0.0;
          const double d_seg = (a + u * (b - a) - q).norm();
          if (d_seg < best_d) best_d = d_seg, best_pose = InterpolatePose(tool[i], tool[i + 1], u);
        }
        nearest.push_back(ToStateVector(best_pose));
        r.played_max_deviation_mm = std::max(r.played_max_deviation_mm, best_d);
        sum2 += best_d * best_d;
      }
      r.played_rms_deviation_mm = std::sqrt(sum2 / static_cast<double>(nearest.size()));
      if (auto t = path_store::ComputeErrors(nearest, r.taught)) {
        r.played_vs_taught = *t;
        r.have_playback = true;
        r.played = nearest;
      }
    }
  }
  // Latencies, each from the STATUS that triggered the image (its robot state's stamp): the
  // exposure follows it by the robot state's delivery to the camera.
  std::vector<double> tob_ms, screw_ms, corr_ms, cycle_ms, screw_period_ms;
  std::vector<TimeNs> status_stamps;
  // The STATUS receptions (the camera's triggers): the sampling stamps plus their lead.
  for (const auto& s : d.robot) status_stamps.push_back(s.stamp_ns + d.robot_stamp_lead_ns);
  std::sort(status_stamps.begin(), status_stamps.end());
  for (const auto& t : d.tob) {
    ++r.tob_states;
    // A TOB seen without a flange pose at its capture time has no world pose: lost for the path.
    if (t.status == msg::kTobLost || t.status == msg::kTobNoWorldPose) ++r.lost_states;
    const auto trigger = TriggerOf(status_stamps, t.stamp_ns);
    tob_ms.push_back(static_cast<double>(t.rx_ns - (trigger ? *trigger : t.stamp_ns)) * 1e-6);
  }
  for (std::size_t i = 1; i < status_stamps.size(); ++i) cycle_ms.push_back(static_cast<double>(status_stamps[i] - status_stamps[i - 1]) * 1e-6);
  const TimeNs teach_end = d.set_points.empty() ? (d.screws.empty() ? 0 : d.screws.back().rx_ns) : d.set_points.front().rx_ns;
  TimeNs last_capture = -1;
  for (std::size_t i = 0; i < d.screws.size(); ++i) {
    const auto& s = d.screws[i];
    if (i > 0) screw_period_ms.push_back(static_cast<double>(s.rx_ns - d.screws[i - 1].rx_ns) * 1e-6);
    if (s.capture_ns == last_capture || s.rx_ns > teach_end) continue;
    last_capture = s.capture_ns;
    // Only screws of an image triggered by a robot state.
    const auto trigger = TriggerOf(status_stamps, s.capture_ns);
    if (!trigger) continue;
    screw_ms.push_back(static_cast<double>(s.rx_ns - *trigger) * 1e-6);
  }
  // capture -> CORRECTION: the first CORRECTION of each image, from the adapter's reports.
  std::vector<double> wait_ms;
  std::set<TimeNs> images_seen;
  for (const auto& c : d.corrections) {
    if (c.kind != msg::kCorrectionScrew || c.command_stamp_ns == 0 || c.sent_ns > teach_end) continue;
    const auto trigger = TriggerOf(status_stamps, c.command_stamp_ns);
    if (!trigger) continue;
    if (!images_seen.insert(c.command_stamp_ns).second) continue;
    corr_ms.push_back(static_cast<double>(c.sent_ns - *trigger) * 1e-6);
    wait_ms.push_back(static_cast<double>(c.wait_ns) * 1e-6);
    ++r.screw_corrections;
    if (c.same_cycle) ++r.same_cycle_corrections;
  }
  r.robot_clock = d.robot_clock;
  // Every cycle between the first and the last image screw while teaching: a screw that came
  // too late or never leaves its cycle without one (the count above cannot see it).
  TimeNs first_status = 0, last_status = 0;
  for (const auto& c : d.corrections) {
    if (c.kind != msg::kCorrectionScrew || c.command_stamp_ns == 0 || c.sent_ns > teach_end) continue;
    if (!TriggerOf(status_stamps, c.command_stamp_ns)) continue;
    if (first_status == 0) first_status = c.status_ns;
    last_status = c.status_ns;
  }
  for (const auto& c : d.corrections) {
    if (first_status == 0 || c.status_ns < first_status || c.status_ns > last_status) continue;
    if (c.kind != msg::kCorrectionScrew && c.kind != msg::kCorrectionStale && c.kind != msg::kCorrectionZero) continue;
    ++r.teach_cycles;
    if (c.kind == msg::kCorrectionScrew && c.same_cycle) ++r.teach_cycles_own_screw;
  }
  r.adapter_wait = ComputeStats(wait_ms);
  r.capture_to_tob = ComputeStats(tob_ms);
  r.capture_to_screw = ComputeStats(screw_ms);
  r.capture_to_correction = ComputeStats(corr_ms);
  r.robot_cycle = ComputeStats(cycle_ms);
  r.screw_period = ComputeStats(screw_period_ms);
  double sum = 0;
  std::size_t n = 0;
  for (const auto& s : d.status) {
    if (s.mode != msg::kControlTracking && s.mode != msg::kControlPositionOnly) continue;
    sum += s.position_error_mm;
    ++n;
    r.tracking_error_max_mm = std::max(r.tracking_error_max_mm, s.position_error_mm);
  }
  r.tracking_error_mean_mm = n ? sum / static_cast<double>(n) : 0;
  const TimeNs first_state_ns = d.robot.empty() ? 0 : d.robot.front().stamp_ns;
  std::size_t next_correction = 0;
  std::uint32_t last_kind = msg::kCorrectionZero;
  bool in_episode = false;
  for (const auto& s : d.robot) {
    while (next_correction < d.corrections.size() && d.corrections[next_correction].status_ns < s.stamp_ns) {
      last_kind = d.corrections[next_correction++].kind;
    }
    const bool limit = (s.flags & msg::kRobotLimitHit) != 0, error = (s.flags & msg::kRobotError) != 0;
    if (!limit && !error) {
      in_episode = false;
      continue;
    }
    ++r.limit_cycles;
    const double t_s = NsToSeconds(s.stamp_ns - first_state_ns);
    if (!in_episode) r.limit_episodes.push_back({s.cycle, s.cycle, t_s, t_s, false, false, last_kind});
    in_episode = true;
    auto& e = r.limit_episodes.back();
    e.last_cycle = s.cycle;
    e.end_s = t_s;
    e.limit = e.limit || limit;
    e.error = e.error || error;
  }
  return r;
}

namespace {

std::string StatsRow(const char* name, const Stats& s) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), "%-28s %7zu %9.2f %9.2f %9.2f %9.2f %9.2f\n", name, s.n, s.p50, s.p90, s.p99, s.max, s.mean);
  return buf;
}

// A series of component `iy` of `v` (x, y, z, yaw, pitch, roll) against component `ix`, or
// against `along` when given (the arc length of each vector).
Series Make(const std::string& name, const std::vector<StateVector>& v, int ix, int iy, const Series& look,
            const std::vector<double>* along = nullptr) {
  Series s = look;
  s.name = name;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto a = v[i].ToArray();
    s.x.push_back(along != nullptr && i < along->size() ? (*along)[i] : a[static_cast<std::size_t>(ix)]);
    s.y.push_back(a[static_cast<std::size_t>(iy)]);
  }
  return s;
}

// Component `i` of a - b against the arc length, for pairs a[k], b[k].
Series Difference(const std::string& name, const std::vector<StateVector>& a, const std::vector<StateVector>& b,
                  const std::vector<double>& arc_mm, int i, int bb, int gg, int rr) {
  Series s;
  s.name = name;
  s.b = bb, s.g = gg, s.r = rr;
  s.marker_radius_px = 2;
  for (std::size_t k = 0; k < a.size() && k < b.size() && k < arc_mm.size(); ++k) {
    s.x.push_back(arc_mm[k]);
    s.y.push_back(a[k].ToArray()[static_cast<std::size_t>(i)] - b[k].ToArray()[static_cast<std::size_t>(i)]);
  }
  return s;
}

// The error panel's target bands.
std::vector<Band> TargetBands() {
  char mae[64], maxe[64];
  std::snprintf(mae, sizeof(mae), "MAE target %.1f mm", kTargetMaeMm);
  std::snprintf(maxe, sizeof(maxe), "MaxE limit %.1f mm", kTargetMaxEMm);
  return {Band{mae, -kTargetMaeMm, kTargetMaeMm, 200, 235, 200, true, true},
          Band{maxe, -kTargetMaxEMm, kTargetMaxEMm, 40, 40, 210, false, false}};
}

}  // namespace

std::string FormatErrorTables(const DemoReport& r) {
  std::ostringstream errors;
  if (r.have_truth) {
    const std::string frame = FrameName(r.of), short_name = r.of == path_store::PathOf::kG ? "G" : "P";
    errors << path_store::FormatErrorTable(r.taught_vs_truth,
                                           "Taught " + frame + " against the true " + short_name + " (mm, deg), " +
                                               std::to_string(r.taught_vs_truth.count) + " vectors",
                                           short_name, 4)
           << "\n";
  }
  if (r.have_playback) {
    errors << path_store::FormatErrorTable(r.played_vs_taught,
                                           "Played-back torch tip T against the taught path (mm, deg), nearest point "
                                           "of the played path to each vector",
                                           "T", 4)
           << "\n";
  }
  return errors.str();
}

Expected<std::string> WriteReport(const std::filesystem::path& out, const DemoReport& r, const std::string& headline) {
  HPT_TRY(WriteFileAtomically(out / "errors.txt", FormatErrorTables(r)));
  std::ostringstream lat;
  lat << "Latency and cycle times of the live loop (ms)\n";
  lat << "what                               n       p50       p90       p99       max      mean\n";
  lat << StatsRow("capture -> TobState *", r.capture_to_tob) << StatsRow("capture -> FlangeScrew *", r.capture_to_screw)
      << StatsRow("capture -> CORRECTION", r.capture_to_correction) << StatsRow("robot cycle (STATUS period)", r.robot_cycle)
      << StatsRow("screw period", r.screw_period) << StatsRow("adapter wait for the screw", r.adapter_wait);
  char same[160];
  std::snprintf(same, sizeof(same), "images answered in their own ALTER cycle: %zu of %zu\n", r.same_cycle_corrections,
                r.screw_corrections);
  lat << same;
  lat << "* arrival at the demo's monitor, a normal-priority process (the chain runs under SCHED_FIFO where allowed)\n";
  for (const std::string& note : host::HostTimingNotes()) lat << "host: " << note << "\n";
  HPT_TRY(WriteFileAtomically(out / "latency.txt", lat.str()));
  if (!r.played_path.empty()) {
    std::ostringstream csv;
    csv << "time_s,cycle,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n";
    char row[256];
    for (const auto& p : r.played_path) {
      const auto a = p.X_W_T.ToArray();
      std::snprintf(row, sizeof(row), "%.6f,%u,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f\n",
                    static_cast<double>(p.stamp_ns - r.played_path.front().stamp_ns) * 1e-9, p.cycle, a[0], a[1], a[2],
                    a[3], a[4], a[5]);
      csv << row;
    }
    HPT_TRY(WriteFileAtomically(out / "played_path.csv", csv.str()));
  }

  // The paths (Figures 7-9): true thick and light, taught dashed with a dot at each vector,
  // played back thin and solid; each panel fitted to its data.
  const std::string frame = FrameName(r.of);
  Series true_look, taught_look, played_look;
  true_look.b = 150, true_look.g = 210, true_look.r = 150, true_look.thickness = 5;
  taught_look.b = 190, taught_look.g = 90, taught_look.r = 20, taught_look.style = LineStyle::kDashed;
  taught_look.marker_radius_px = 2;
  played_look.b = 30, played_look.g = 30, played_look.r = 210;
  std::vector<Panel> xy(1), zy(1), ang(3);
  xy[0] = {"y vs x (" + frame + ", W)", "x (mm)", "y (mm)", {}, true, {}, false};
  zy[0] = {"z vs y (" + frame + ", W)", "y (mm)", "z (mm)", {}, true, {}, false};
  const char* names[3] = {"yaw (deg)", "pitch (deg)", "roll (deg)"};
  for (int i = 0; i < 3; ++i) {
    ang[static_cast<std::size_t>(i)] = {std::string(names[i]) + " along the path (" + frame + ")",
                                        "arc length along the taught path (mm)", names[i], {}, false, {}, false};
  }
  auto add = [&](const std::vector<StateVector>& v, const std::vector<double>& arc, const std::string& name,
                 const Series& look) {
    if (v.empty()) return;
    xy[0].series.push_back(Make(name, v, 0, 1, look));
    zy[0].series.push_back(Make(name, v, 1, 2, look));
    for (int i = 0; i < 3; ++i) ang[static_cast<std::size_t>(i)].series.push_back(Make(name, v, 0, 3 + i, look, &arc));
  };
  // The taught and played series (aligned with the taught vectors) break at each path break.
  std::vector<std::size_t> gaps;
  for (const auto& b : r.breaks) {
    if (b.before_index > 0 && static_cast<std::size_t>(b.before_index) < r.taught.size()) {
      gaps.push_back(static_cast<std::size_t>(b.before_index));
    }
  }
  auto add_gapped = [&](const std::vector<StateVector>& v, const std::vector<double>& arc, const std::string& name,
                        const Series& look) {
    if (v.empty()) return;
    const std::size_t first = xy[0].series.size();
    add(v, arc, name, look);
    auto split = [&](Series* s) {
      for (auto it = gaps.rbegin(); it != gaps.rend(); ++it) {
        if (*it >= s->x.size()) continue;
        s->x.insert(s->x.begin() + static_cast<std::ptrdiff_t>(*it), std::nan(""));
        s->y.insert(s->y.begin() + static_cast<std::ptrdiff_t>(*it), std::nan(""));
      }
    };
    split(&xy[0].series[first]);
    split(&zy[0].series.back());
    for (auto& a : ang) split(&a.series.back());
  };
  add(r.truth, r.truth_arc_mm, "true", true_look);
  add_gapped(r.taught, r.taught_arc_mm, "taught", taught_look);
  add_gapped(r.played, r.taught_arc_mm, "played back", played_look);
  // A ring at both ends of each gap, one series per reason.
  for (const auto& e : EnumNames(path_store::BreakReason{})) {
    std::vector<StateVector> ends;
    std::vector<double> ends_arc;
    for (const auto& b : r.breaks) {
      const auto k = static_cast<std::size_t>(b.before_index);
      if (b.reason != e.value || k == 0 || k > r.taught.size()) continue;
      for (std::size_t j : {k - 1, k}) {
        if (j >= r.taught.size()) continue;
        ends.push_back(r.taught[j]);
        ends_arc.push_back(r.taught_arc_mm[j]);
      }
    }
    if (ends.empty()) continue;
    Series look;
    look.b = 0, look.g = 0, look.r = 230;
    if (e.value == path_store::BreakReason::kTobLost) look.g = 140;
    if (e.value == path_store::BreakReason::kEnd) look.b = 120, look.r = 120;
    if (e.value == path_store::BreakReason::kOperatorStop) look.b = 200, look.r = 0;
    if (e.value == path_store::BreakReason::kReachLimit) look.b = 200, look.r = 160;
    look.style = LineStyle::kNone;
    look.marker_radius_px = 6;
    add(ends, ends_arc, "break: " + std::string(e.name), look);
  }
  HPT_TRY(WritePlotPng(out / "plot_y_vs_x.png", xy, 1000, 560));
  HPT_TRY(WritePlotPng(out / "plot_z_vs_y.png", zy, 1000, 560));
  HPT_TRY(WritePlotPng(out / "plot_angles.png", ang, 1000, 300));

  // The errors along the path, position only (mm): what the path plots cannot show.
  const std::string short_name = r.of == path_store::PathOf::kG ? "G" : "P";
  std::vector<Panel> err(2);
  err[0] = {"taught minus true, " + frame + " (W)", "arc length along the taught path (mm)", "error (mm)", {},
            false, TargetBands(), true};
  err[1] = {"played minus taught, torch tip T (W), nearest point of the played path", "arc length along the taught path (mm)",
            "error (mm)", {}, false, TargetBands(), true};
  const char* axes[3] = {"x", "y", "z"};
  const int colour[3][3] = {{200, 100, 20}, {20, 140, 240}, {150, 40, 150}};
  for (int i = 0; i < 3; ++i) {
    const auto& c = colour[i];
    if (r.have_truth) {
      err[0].series.push_back(Difference(std::string(axes[i]) + " taught - true", r.taught_with_truth, r.truth,
                                         r.truth_arc_mm, i, c[0], c[1], c[2]));
      // The vector's own +-2 sigma: an honest covariance keeps about 95 % of the errors inside.
      Series lo, hi;
      for (Series* e : {&lo, &hi}) {
        e->b = c[0], e->g = c[1], e->r = c[2];
        e->style = LineStyle::kDotted;
      }
      hi.name = std::string(axes[i]) + " +-2 sigma";
      for (std::size_t k = 0; k < r.sigma_with_truth_mm.size() && k < r.truth_arc_mm.size(); ++k) {
        const double s2 = 2.0 * r.sigma_with_truth_mm[k][i];
        const double y = s2 > 0.0 ? s2 : std::numeric_limits<double>::quiet_NaN();  // unknown: a gap
        lo.x.push_back(r.truth_arc_mm[k]);
        hi.x.push_back(r.truth_arc_mm[k]);
        lo.y.push_back(-y);
        hi.y.push_back(y);
      }
      if (!hi.x.empty()) {
        err[0].series.push_back(hi);
        err[0].series.push_back(lo);
      }
    }
    if (r.have_playback) {
      err[1].series.push_back(Difference(std::string(axes[i]) + " played - taught", r.played, r.taught, r.taught_arc_mm, i,
                                         c[0], c[1], c[2]));
    }
  }
  // A panel without data (no truth observed, no playback) is left out; with neither, one says so.
  std::vector<Panel> shown;
  if (r.have_truth) shown.push_back(err[0]);
  if (r.have_playback) shown.push_back(err[1]);
  if (shown.empty()) {
    shown.push_back(err[0]);
    shown.back().title = "errors along the path: no truth observed and no playback";
  }
  HPT_TRY(WritePlotPng(out / "plot_errors.png", shown, 1000, 380));

  std::ostringstream m;
  auto axis = [&](const char* prefix, const path_store::ErrorTable& t) {
    const char* ax[6] = {"x", "y", "z", "yaw", "pitch", "roll"};
    for (int i = 0; i < 6; ++i) {
      const auto& a = t.axes[static_cast<std::size_t>(i)];
      m << prefix << "_" << ax[i] << "_mae " << a.mae << "\n" << prefix << "_" << ax[i] << "_maxe " << a.max_e << "\n";
    }
  };
  m.precision(9);
  if (r.error_over_sigma) {
    static constexpr const char* kAxes[] = {"x", "y", "z", "rx", "ry", "rz"};
    for (std::size_t i = 0; i < 6; ++i) m << "error_over_sigma_" << kAxes[i] << " " << r.error_over_sigma->rms[i] << "\n";
  }
  m << "taught_points " << r.taught_points << "\n"
    << "points_with_three_sources " << r.points_with_three_sources << "\n"
    << "path_of_g " << (r.of == path_store::PathOf::kG ? 1 : 0) << "\n"
    << "have_truth " << (r.have_truth ? 1 : 0) << "\n"
    << "have_playback " << (r.have_playback ? 1 : 0) << "\n"
    << "played_max_deviation_mm " << r.played_max_deviation_mm << "\n"
    << "played_rms_deviation_mm " << r.played_rms_deviation_mm << "\n"
    << "set_points_weld " << r.set_points_weld << "\n"
    << "set_points_transit " << r.set_points_transit << "\n"
    << "set_points_hold " << r.set_points_hold << "\n"
    << "latency_correction_p50_ms " << r.capture_to_correction.p50 << "\n"
    << "latency_correction_p99_ms " << r.capture_to_correction.p99 << "\n"
    << "same_cycle_corrections " << r.same_cycle_corrections << "\n"
    << "screw_corrections " << r.screw_corrections << "\n"
    << "teach_cycles " << r.teach_cycles << "\n"
    << "teach_cycles_own_screw " << r.teach_cycles_own_screw << "\n"
    << "latency_tob_p50_ms " << r.capture_to_tob.p50 << "\n"
    << "latency_tob_p99_ms " << r.capture_to_tob.p99 << "\n"
    << "robot_cycle_p50_ms " << r.robot_cycle.p50 << "\n"
    << "tracking_error_mean_mm " << r.tracking_error_mean_mm << "\n"
    << "tracking_error_max_mm " << r.tracking_error_max_mm << "\n"
    << "limit_cycles " << r.limit_cycles << "\n"
    << "lost_states " << r.lost_states << "\n"
    << "segments " << r.segments << "\n"
    << "breaks " << r.breaks.size() << "\n";
  for (const auto& [reason, n] : BreaksPerReason(r.breaks)) m << reason << "_breaks " << n << "\n";
  m << "max_segment_step_mm " << r.max_segment_step_mm << "\n"
    << "median_step_mm " << r.median_step_mm << "\n";
  if (r.have_truth) axis("taught", r.taught_vs_truth);
  if (r.have_playback) axis("played", r.played_vs_taught);
  if (r.robot_clock) {
    m << "robot_clock_offset_s " << std::setprecision(15) << NsToSeconds(r.robot_clock->offset_ns) << "\n"
      << "robot_clock_uncertainty_ms " << static_cast<double>(r.robot_clock->uncertainty_ns) * 1e-6 << "\n";
  }
  HPT_TRY(WriteFileAtomically(out / "metrics.txt", m.str()));

  std::ostringstream s;
  char buf[400];
  s << headline << "\n";
  std::snprintf(buf, sizeof(buf), "taught: %zu vectors of the %s, %zu with all three sources seen\n", r.taught_points,
                frame.c_str(), r.points_with_three_sources);
  s << buf;
  std::string per_reason;
  for (const auto& [reason, n] : BreaksPerReason(r.breaks)) {
    if (n > 0) per_reason += (per_reason.empty() ? " (" : ", ") + reason + " " + std::to_string(n);
  }
  if (!per_reason.empty()) per_reason += ")";
  std::snprintf(buf, sizeof(buf), "segments: %d, breaks: %zu%s; vector spacing within a segment median %.2f mm, max %.2f mm\n",
                r.segments, r.breaks.size(), per_reason.c_str(), r.median_step_mm, r.max_segment_step_mm);
  s << buf;
  for (std::size_t i = 0; i < r.breaks.size(); ++i) {
    const auto& b = r.breaks[i];
    std::snprintf(buf, sizeof(buf), "  break before vector %d: %s from %.3f s to %.3f s (%.2f s), gap %.1f mm\n",
                  b.before_index, std::string(path_store::BreakReasonName(b.reason)).c_str(), b.start_time_s,
                  b.end_time_s, b.end_time_s - b.start_time_s, i < r.break_gap_mm.size() ? r.break_gap_mm[i] : 0.0);
    s << buf;
  }
  if (r.have_truth) {
    const auto& a = r.taught_vs_truth.axes;
    std::snprintf(buf, sizeof(buf),
                  "taught %s vs true %s: MAE x %.3f y %.3f z %.3f mm, MaxE %.3f %.3f %.3f mm; angles MAE %.3f %.3f %.3f deg\n",
                  short_name.c_str(), short_name.c_str(), a[0].mae, a[1].mae, a[2].mae, a[0].max_e, a[1].max_e, a[2].max_e, a[3].mae, a[4].mae, a[5].mae);
    s << buf;
  }
  if (!r.have_truth) {
    std::snprintf(buf, sizeof(buf),
                  "no comparison with the truth: %zu of %zu vectors have it (90 %% needed); %zu whose path point the "
                  "monitor missed, %zu with a frame outside the world's truth samples (%zu samples)\n",
                  r.vectors_with_truth, r.taught_points, r.vectors_without_message, r.vectors_without_truth,
                  r.truth_samples);
    s << buf;
  }
  if (r.error_over_sigma) s << "taught vs true, " << path_store::FormatErrorOverSigma(*r.error_over_sigma) << "\n";
  if (r.have_playback) {
    std::snprintf(buf, sizeof(buf),
                  "played back vs taught: position deviation RMS %.3f mm, max %.3f mm; set points: %zu weld, %zu transit, "
                  "%zu hold\n",
                  r.played_rms_deviation_mm, r.played_max_deviation_mm, r.set_points_weld, r.set_points_transit,
                  r.set_points_hold);
    s << buf;
  }
  std::snprintf(buf, sizeof(buf),
                "loop: capture -> CORRECTION p50 %.2f ms p99 %.2f ms (%zu of %zu images in their own cycle); capture -> "
                "TobState p50 %.2f p99 %.2f ms; robot cycle p50 %.2f ms; tracking error mean %.2f mm max %.2f mm\n",
                r.capture_to_correction.p50, r.capture_to_correction.p99, r.same_cycle_corrections, r.screw_corrections,
                r.capture_to_tob.p50, r.capture_to_tob.p99,
                r.robot_cycle.p50, r.tracking_error_mean_mm, r.tracking_error_max_mm);
  s << buf;
  for (const auto& e : r.limit_episodes) {
    static constexpr const char* kKinds[] = {"no command", "a screw", "a set point", "a stale command", "enter", "leave"};
    const char* kind = e.correction_kind < std::size(kKinds) ? kKinds[e.correction_kind] : "?";
    std::snprintf(buf, sizeof(buf), "robot: %s%s%s in cycles %u-%u (%.2f-%.2f s after the first state), after a CORRECTION of %s\n",
                  e.limit ? "limit" : "", e.limit && e.error ? " and " : "", e.error ? "error" : "", e.first_cycle,
                  e.last_cycle, e.start_s, e.end_s, kind);
    s << buf;
  }
  if (r.robot_clock) {
    std::snprintf(buf, sizeof(buf), "clocks: the robot host's clock %+.6f s from this one, +- %.3f ms\n",
                  NsToSeconds(r.robot_clock->offset_ns), static_cast<double>(r.robot_clock->uncertainty_ns) * 1e-6);
    s << buf;
  }
  s << "files in " << out.string()
    << ": taught_path.txt taught_path.csv errors.txt latency.txt plot_y_vs_x.png plot_z_vs_y.png plot_angles.png plot_errors.png "
    << (r.played_path.empty() ? "" : "played_path.csv ")
    << (std::filesystem::exists(out / "weld_job.json") ? "weld_job.json " : "") << "metrics.txt summary.txt\n";
  HPT_TRY(WriteFileAtomically(out / "summary.txt", s.str()));
  return s.str();
}

}  // namespace hpt::demo
