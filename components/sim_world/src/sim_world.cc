#include "hpt/sim_world/sim_world.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <random>

#include "hpt/core/state_vector.h"

namespace hpt::sim_world {

std::span<const EnumName<Script>> EnumNames(Script) {
  static constexpr EnumName<Script> kNames[] = {{Script::kStationary, "stationary"},
                                                {Script::kArc, "arc"},
                                                {Script::kTrapezium, "trapezium"},
                                                {Script::kCsv, "csv"},
                                                {Script::kLine, "line"}};
  return kNames;
}

std::span<const EnumName<TrapeziumStart>> EnumNames(TrapeziumStart) {
  static constexpr EnumName<TrapeziumStart> kNames[] = {{TrapeziumStart::kCorner, "corner"},
                                                        {TrapeziumStart::kBaseMidpoint, "base_midpoint"}};
  return kNames;
}

std::span<const EnumName<Driven>> EnumNames(Driven) {
  static constexpr EnumName<Driven> kNames[] = {{Driven::kG, "G"}, {Driven::kP, "P"}};
  return kNames;
}

Status SpeedProfileConfig::Validate() const {
  ConfigProblems p;
  p.Check(std::isfinite(speed_mm_s) && speed_mm_s > 0, "speed_mm_s", ValueToString(speed_mm_s) + " must be > 0");
  p.Check(std::isfinite(accel_mm_s2) && accel_mm_s2 > 0, "accel_mm_s2", ValueToString(accel_mm_s2) + " must be > 0");
  p.Check(std::isfinite(vertex_dwell_s) && vertex_dwell_s >= 0, "vertex_dwell_s",
          ValueToString(vertex_dwell_s) + " must be >= 0");
  return p.ToStatus("speed profile");
}

Status JitterConfig::Validate() const {
  ConfigProblems p;
  p.Check(std::isfinite(position_sigma_mm) && position_sigma_mm >= 0, "position_sigma_mm",
          ValueToString(position_sigma_mm) + " must be >= 0");
  p.Check(std::isfinite(angle_sigma_deg) && angle_sigma_deg >= 0, "angle_sigma_deg",
          ValueToString(angle_sigma_deg) + " must be >= 0");
  p.Check(std::isfinite(band_hz) && band_hz > 0.1, "band_hz", ValueToString(band_hz) + " must be > 0.1");
  p.Check(components >= 1 && components <= 256, "components", ValueToString(components) + " must be in [1, 256]");
  return p.ToStatus("hand jitter");
}

Status SimWorldConfig::Validate() const {
  ConfigProblems p;
  p.Check(tip_mm.allFinite(), "tip_mm", "must be finite");
  p.Check(tob_ypr_deg.allFinite(), "tob_ypr_deg", "must be finite");
  p.Check(std::isfinite(start_dwell_s) && start_dwell_s >= 0, "start_dwell_s",
          ValueToString(start_dwell_s) + " must be >= 0");
  p.Check(std::isfinite(end_dwell_s) && end_dwell_s >= 0, "end_dwell_s", ValueToString(end_dwell_s) + " must be >= 0");
  p.Check(std::isfinite(stationary_duration_s) && stationary_duration_s > 0, "stationary_duration_s",
          ValueToString(stationary_duration_s) + " must be > 0");
  p.Check(std::isfinite(arc_radius_mm) && arc_radius_mm > 0, "arc_radius_mm", ValueToString(arc_radius_mm) + " must be > 0");
  p.Check(arc_start_deg != arc_end_deg, "arc_end_deg", ValueToString(arc_end_deg) + " must differ from arc_start_deg");
  p.Check(trapezium_b1_mm > 0, "trapezium_b1_mm", ValueToString(trapezium_b1_mm) + " must be > 0");
  p.Check(trapezium_b2_mm > 0 && trapezium_b2_mm < trapezium_b1_mm, "trapezium_b2_mm",
          ValueToString(trapezium_b2_mm) + " must be in (0, trapezium_b1_mm)");
  p.Check(trapezium_h_mm > 0, "trapezium_h_mm", ValueToString(trapezium_h_mm) + " must be > 0");
  p.Check(line_start_mm.allFinite(), "line_start_mm", "must be finite");
  p.Check(line_direction.allFinite() && line_direction.norm() > 1e-9, "line_direction",
          "must be finite and not zero");
  p.Check(std::isfinite(line_length_mm) && line_length_mm > 0, "line_length_mm",
          ValueToString(line_length_mm) + " must be > 0");
  p.Check(std::isfinite(scale) && scale > 0, "scale", ValueToString(scale) + " must be > 0");
  p.Check(std::isfinite(length_mm) && length_mm >= 0, "length_mm", ValueToString(length_mm) + " must be >= 0");
  p.Check(script != Script::kCsv || !csv_file.empty(), "csv_file", "must name a file for script csv");
  p.Merge("speed", speed.Validate());
  p.Merge("jitter", jitter.Validate());
  return p.ToStatus("simulated world");
}

TrapezoidalProfile::TrapezoidalProfile(double length_mm, double speed_mm_s, double accel_mm_s2)
    : length_mm_(std::max(0.0, length_mm)), accel_(accel_mm_s2) {
  // Cruise is reached when the two ramps (v^2 / a together) fit in the length; else a triangle.
  v_peak_ = std::min(speed_mm_s, std::sqrt(length_mm_ * accel_));
  t_acc_ = v_peak_ / accel_;
  const double ramp_mm = v_peak_ * t_acc_;  // both ramps together
  t_cruise_ = v_peak_ > 0 ? (length_mm_ - ramp_mm) / v_peak_ : 0.0;
  duration_s_ = 2.0 * t_acc_ + std::max(0.0, t_cruise_);
}

double TrapezoidalProfile::DistanceAt(double t) const {
  t = std::clamp(t, 0.0, duration_s_);
  if (t < t_acc_) return 0.5 * accel_ * t * t;
  if (t < t_acc_ + t_cruise_) return 0.5 * v_peak_ * t_acc_ + v_peak_ * (t - t_acc_);
  const double left = duration_s_ - t;
  return length_mm_ - 0.5 * accel_ * left * left;
}

double TrapezoidalProfile::SpeedAt(double t) const {
  if (t <= 0.0 || t >= duration_s_) return 0.0;
  if (t < t_acc_) return accel_ * t;
  if (t < t_acc_ + t_cruise_) return v_peak_;
  return accel_ * (duration_s_ - t);
}

namespace {

Expected<double> ParseNumber(std::string_view field, std::string_view source, int line, std::string_view column) {
  double v = 0.0;
  const auto* b = field.data();
  const auto* e = field.data() + field.size();
  while (b < e && (*b == ' ' || *b == '\t')) ++b;
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) --e;
  const auto r = std::from_chars(b, e, v);
  if (b == e || r.ec != std::errc() || r.ptr != e || !std::isfinite(v)) {
    return MakeError(ErrorCode::kProtocolError, std::string(source) + ":" + std::to_string(line) + ": " +
                                                    std::string(column) + ": '" + std::string(field) +
                                                    "' is not a number");
  }
  return v;
}

}  // namespace

Expected<std::vector<TimedPose>> ParsePoseCsv(std::string_view text, std::string_view source) {
  static constexpr const char* kColumns[] = {"time_s", "x_mm", "y_mm", "z_mm", "yaw_deg", "pitch_deg", "roll_deg"};
  std::vector<TimedPose> out;
  int line_no = 0;
  bool header = true;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    if (header) {
      header = false;
      continue;
    }
    std::array<double, 7> v{};
    std::size_t start = 0;
    for (int c = 0; c < 7; ++c) {
      const std::size_t comma = line.find(',', start);
      if (c < 6 && comma == std::string_view::npos) {
        return MakeError(ErrorCode::kProtocolError, std::string(source) + ":" + std::to_string(line_no) + ": " +
                                                        kColumns[c + 1] + ": missing (7 columns expected)");
      }
      if (c == 6 && comma != std::string_view::npos) {
        return MakeError(ErrorCode::kProtocolError,
                         std::string(source) + ":" + std::to_string(line_no) + ": more than 7 columns");
      }
      const std::string_view f = line.substr(start, c < 6 ? comma - start : std::string_view::npos);
      HPT_ASSIGN_OR_RETURN(v[static_cast<std::size_t>(c)], ParseNumber(f, source, line_no, kColumns[c]));
      start = comma + 1;
    }
    if (!out.empty() && v[0] <= out.back().time_s) {
      return MakeError(ErrorCode::kProtocolError, std::string(source) + ":" + std::to_string(line_no) +
                                                      ": time_s: " + ValueToString(v[0]) +
                                                      " is not after the previous row's time");
    }
    TimedPose tp;
    tp.time_s = v[0];
    tp.X = ToPose(StateVector{v[1], v[2], v[3], v[4], v[5], v[6]});
    out.push_back(tp);
  }
  if (out.size() < 2) {
    return MakeError(ErrorCode::kProtocolError,
                     std::string(source) + ": at least two pose rows are needed, found " + std::to_string(out.size()));
  }
  return out;
}

Pose SimWorld::X_G_P() const { return MakeTranslation(config_.tip_mm.x(), config_.tip_mm.y(), config_.tip_mm.z()); }

namespace {

/// Duration of a line or arc segment under the speed profile.
double MotionDuration(double length_mm, const SpeedProfileConfig& sp) {
  return TrapezoidalProfile(length_mm, sp.speed_mm_s, sp.accel_mm_s2).duration_s();
}

/// Arc length of the sample polyline.
double SamplesLength(const std::vector<TimedPose>& samples) {
  double l = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    l += (samples[i].X.translation() - samples[i - 1].X.translation()).norm();
  }
  return l;
}

}  // namespace

Expected<SimWorld> SimWorld::Create(const SimWorldConfig& config) {
  HPT_TRY(config.Validate());
  SimWorld w;
  w.config_ = config;
  w.R_W_G_ = RotationFromEulerZYX(DegToRad(config.tob_ypr_deg.x()), DegToRad(config.tob_ypr_deg.y()),
                                  DegToRad(config.tob_ypr_deg.z()));
  w.arc_end_rad_ = DegToRad(config.arc_end_deg);
  const auto& sp = config.speed;
  // The segments of the motion, first without their start times (scale and cut come next).
  auto add = [&](const Segment& s) { w.segments_.push_back(s); };
  auto dwell = [&](const Eigen::Vector3d& p, double d) {
    Segment s;
    s.kind = Segment::Kind::kDwell;
    s.a = p;
    s.duration_s = d;
    add(s);
  };
  auto line = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    Segment s;
    s.kind = Segment::Kind::kLine;
    s.a = a;
    s.b = b;
    s.length_mm = (b - a).norm();
    s.duration_s = MotionDuration(s.length_mm, sp);
    add(s);
  };
  switch (config.script) {
    case Script::kStationary:
      dwell(config.stationary_mm, config.start_dwell_s);
      dwell(config.stationary_mm, config.stationary_duration_s);
      break;
    case Script::kArc: {
      Segment s;
      s.kind = Segment::Kind::kArc;
      s.a = config.arc_centre_mm;
      s.radius_mm = config.arc_radius_mm;
      s.angle0_rad = DegToRad(config.arc_start_deg);
      s.angle1_rad = DegToRad(config.arc_end_deg);
      s.length_mm = s.radius_mm * std::abs(s.angle1_rad - s.angle0_rad);
      s.duration_s = MotionDuration(s.length_mm, sp);
      const Eigen::Vector3d start =
          s.a + s.radius_mm * Eigen::Vector3d(std::sin(s.angle0_rad), -std::cos(s.angle0_rad), 0.0);
      dwell(start, config.start_dwell_s);
      add(s);
      break;
    }
    case Script::kTrapezium: {
      w.driven_tip_ = true;
      const Eigen::Vector3d c = config.trapezium_centre_mm;
      const double b1 = config.trapezium_b1_mm / 2.0, b2 = config.trapezium_b2_mm / 2.0,
                   h = config.trapezium_h_mm / 2.0;
      std::vector<Eigen::Vector3d> v{c + Eigen::Vector3d(-b1, -h, 0), c + Eigen::Vector3d(b1, -h, 0),
                                     c + Eigen::Vector3d(b2, h, 0), c + Eigen::Vector3d(-b2, h, 0),
                                     c + Eigen::Vector3d(-b1, -h, 0)};
      if (config.trapezium_start == TrapeziumStart::kBaseMidpoint) {
        const Eigen::Vector3d m = c + Eigen::Vector3d(0, -h, 0);
        v = {m, v[1], v[2], v[3], v[0], m};
      }
      dwell(v[0], config.start_dwell_s);
      for (std::size_t i = 0; i + 1 < v.size(); ++i) {
        line(v[i], v[i + 1]);
        if (i + 2 < v.size() && sp.vertex_dwell_s > 0) dwell(v[i + 1], sp.vertex_dwell_s);
      }
      break;
    }
    case Script::kLine: {
      w.driven_tip_ = true;
      const Eigen::Vector3d a = config.line_start_mm;
      dwell(a, config.start_dwell_s);
      line(a, a + config.line_length_mm * config.line_direction.normalized());
      break;
    }
    case Script::kCsv: {
      w.driven_tip_ = config.csv_of == Driven::kP;
      HPT_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(config.csv_file));
      HPT_ASSIGN_OR_RETURN(w.samples_, ParsePoseCsv(text, config.csv_file));
      dwell(w.samples_.front().X.translation(), config.start_dwell_s);
      Segment s;
      s.kind = Segment::Kind::kSamples;
      s.duration_s = w.samples_.back().time_s - w.samples_.front().time_s;
      s.length_mm = SamplesLength(w.samples_);
      add(s);
      break;
    }
  }
  if (config.scale != 1.0) w.ScaleAboutStart(config.scale);
  if (config.length_mm > 0.0) w.CutAfter(config.length_mm);
  double t = 0.0;
  for (Segment& s : w.segments_) {
    s.t0_s = t;
    t += s.duration_s;
    w.path_length_mm_ += s.length_mm;
  }
  w.motion_start_s_ = config.start_dwell_s;
  w.motion_end_s_ = t;
  // The end dwell holds the last pose.
  {
    int seg = 0;
    const Pose last = w.Nominal(t, &seg);
    Segment s;
    s.kind = Segment::Kind::kDwell;
    s.a = last.translation();
    s.duration_s = config.end_dwell_s;
    s.t0_s = t;
    t += s.duration_s;
    w.segments_.push_back(s);
  }
  w.duration_s_ = t;
  // Jitter sinusoids (seeded, fixed for the world's lifetime).
  std::mt19937_64 rng(config.jitter.seed);
  std::uniform_real_distribution<double> freq(0.1, config.jitter.band_hz);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  const double n = static_cast<double>(config.jitter.components);
  for (std::size_t k = 0; k < 6; ++k) {
    const double sigma = k < 3 ? config.jitter.position_sigma_mm : DegToRad(config.jitter.angle_sigma_deg);
    for (int i = 0; i < config.jitter.components; ++i) {
      const double f = freq(rng);
      const double ph = phase(rng);
      w.jitter_[k].push_back({f, ph, sigma * std::sqrt(2.0 / n)});
    }
  }
  return w;
}

void SimWorld::ScaleAboutStart(double k) {
  const Eigen::Vector3d p0 = segments_.front().a;  // every script starts with its start dwell
  auto scale = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return p0 + k * (p - p0); };
  for (Segment& s : segments_) {
    s.a = scale(s.a);
    s.b = scale(s.b);
    s.radius_mm *= k;
    s.length_mm *= k;
    if (s.kind == Segment::Kind::kLine || s.kind == Segment::Kind::kArc) {
      s.duration_s = MotionDuration(s.length_mm, config_.speed);
    }
  }
  for (TimedPose& tp : samples_) tp.X.translation() = scale(tp.X.translation());
}

void SimWorld::CutAfter(double length_mm) {
  double done_mm = 0.0;
  std::size_t keep = segments_.size();
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    Segment& s = segments_[i];
    if (s.kind == Segment::Kind::kDwell) continue;
    if (done_mm + s.length_mm < length_mm) {
      done_mm += s.length_mm;
      continue;
    }
    // The cut falls in this segment: shorten it to the remaining length and drop what follows.
    const double rest = length_mm - done_mm;
    const double f = s.length_mm > 0 ? rest / s.length_mm : 1.0;
    switch (s.kind) {
      case Segment::Kind::kLine:
        s.b = s.a + f * (s.b - s.a);
        s.duration_s = MotionDuration(rest, config_.speed);
        break;
      case Segment::Kind::kArc:
        s.angle1_rad = s.angle0_rad + f * (s.angle1_rad - s.angle0_rad);
        arc_end_rad_ = s.angle1_rad;
        s.duration_s = MotionDuration(rest, config_.speed);
        break;
      case Segment::Kind::kSamples: {
        // The row where the polyline reaches the remaining length; the last kept row is
        // interpolated onto the cut.
        double l = 0.0;
        std::size_t k = 1;
        for (; k < samples_.size(); ++k) {
          const double d = (samples_[k].X.translation() - samples_[k - 1].X.translation()).norm();
          if (l + d >= rest) {
            const double g = d > 0 ? (rest - l) / d : 1.0;
            TimedPose cut;
            cut.time_s = samples_[k - 1].time_s + g * (samples_[k].time_s - samples_[k - 1].time_s);
            cut.X = InterpolatePose(samples_[k - 1].X, samples_[k].X, g);
            samples_.resize(k);
            if (cut.time_s > samples_.back().time_s) samples_.push_back(cut);
            break;
          }
          l += d;
        }
        s.duration_s = samples_.back().time_s - samples_.front().time_s;
        break;
      }
      case Segment::Kind::kDwell:
        break;
    }
    s.length_mm = rest;
    keep = i + 1;
    break;
  }
  segments_.resize(keep);
}

void SimWorld::Place(const Pose& X_W_G_start) {
  placed_ = false;
  X_place_ = X_W_G_start * StartPose().inverse();
  placed_ = true;
}

Pose SimWorld::StartPose() const {
  int seg = 0;
  const Pose driven = Nominal(0.0, &seg);
  const Pose placed = placed_ ? X_place_ * driven : driven;
  return driven_tip_ ? placed * X_G_P().inverse() : placed;
}

Pose SimWorld::Nominal(double t_s, int* segment) const {
  // The last segment whose start is not after t (the first before the start).
  std::size_t i = 0;
  while (i + 1 < segments_.size() && segments_[i + 1].t0_s <= t_s) ++i;
  *segment = static_cast<int>(i);
  const Segment& s = segments_[i];
  const double local = std::clamp(t_s - s.t0_s, 0.0, s.duration_s);
  const auto& sp = config_.speed;
  Eigen::Matrix3d R = R_W_G_;
  Eigen::Vector3d p = s.a;
  switch (s.kind) {
    case Segment::Kind::kDwell:
      if (s.kind == Segment::Kind::kDwell && config_.script == Script::kCsv && !samples_.empty()) {
        // The csv's dwell poses keep the file's orientation at the nearest end.
        R = (t_s < motion_start_s_ ? samples_.front().X : samples_.back().X).linear();
      } else if (config_.script == Script::kArc && config_.rotate_with_base) {
        const double a = t_s < motion_start_s_ ? DegToRad(config_.arc_start_deg) : arc_end_rad_;
        R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_W_G_;
      }
      break;
    case Segment::Kind::kLine: {
      const TrapezoidalProfile prof(s.length_mm, sp.speed_mm_s, sp.accel_mm_s2);
      const double f = s.length_mm > 0 ? prof.DistanceAt(local) / s.length_mm : 1.0;
      p = s.a + f * (s.b - s.a);
      break;
    }
    case Segment::Kind::kArc: {
      const TrapezoidalProfile prof(s.length_mm, sp.speed_mm_s, sp.accel_mm_s2);
      const double f = prof.DistanceAt(local) / s.length_mm;
      const double a = s.angle0_rad + f * (s.angle1_rad - s.angle0_rad);
      p = s.a + s.radius_mm * Eigen::Vector3d(std::sin(a), -std::cos(a), 0.0);
      if (config_.rotate_with_base) R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_W_G_;
      break;
    }
    case Segment::Kind::kSamples: {
      const double ts = samples_.front().time_s + local;
      std::size_t k = 0;
      while (k + 2 < samples_.size() && samples_[k + 1].time_s <= ts) ++k;
      const double f = std::clamp((ts - samples_[k].time_s) / (samples_[k + 1].time_s - samples_[k].time_s), 0.0, 1.0);
      return InterpolatePose(samples_[k].X, samples_[k + 1].X, f);
    }
  }
  return MakePose(R, p);
}

Pose SimWorld::Jitter(double t_s) const {
  Eigen::Matrix<double, 6, 1> j = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t k = 0; k < 6; ++k) {
    for (const auto& s : jitter_[k]) {
      j[static_cast<Eigen::Index>(k)] += s.amplitude * std::sin(2.0 * kPi * s.f_hz * t_s + s.phase);
    }
  }
  return MakePose(RotationExp(j.tail<3>()), j.head<3>());
}

TruthSample SimWorld::At(TimeNs t_ns) const {
  const double t = NsToSeconds(t_ns);
  TruthSample out;
  out.stamp_ns = t_ns;
  Pose nominal = Nominal(t, &out.segment);
  if (placed_) nominal = X_place_ * nominal;
  // Jitter in W: the position offset adds, the rotation turns about the driven point.
  const Pose j = Jitter(t);
  const Pose driven = MakePose(j.linear() * nominal.linear(), nominal.translation() + j.translation());
  const Pose X_G_P_ = X_G_P();
  if (driven_tip_) {
    out.X_W_P = driven;
    out.X_W_G = driven * X_G_P_.inverse();
  } else {
    out.X_W_G = driven;
    out.X_W_P = driven * X_G_P_;
  }
  out.moving = t >= motion_start_s_ && t < motion_end_s_;
  out.done = t >= duration_s_;
  return out;
}

ScenePlacement DrawScenePlacement(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ScenePlacement p;
  for (int axis = 0; axis < 3; ++axis) {
    p.base_mm[axis] = 0.5 * u(rng);
    p.base_deg[axis] = 0.05 * u(rng);
    p.desired_mm[axis] = 1.0 * u(rng);
    p.desired_deg[axis] = 0.5 * u(rng);
  }
  return p;
}

}  // namespace hpt::sim_world
