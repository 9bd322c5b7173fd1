#include "hpt/seam/weld_job_file.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>

#include <openssl/evp.h>

#include "hpt/core/config.h"
#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "json.h"

namespace hpt::seam {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using internal::JsonValue;

constexpr std::string_view kFormat = "hpt_weld_job";
constexpr int kVersion = 1;

// ---- writing --------------------------------------------------------------------------------

std::string N(double v) {
  if (!std::isfinite(v)) {
    std::fprintf(stderr, "%s:%d: a weld job holds a non-finite number\n", __FILE__, __LINE__);
    std::abort();
  }
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v + 0.0);
  return b;
}
std::string V(const Vector3d& v) { return "[" + N(v.x()) + ", " + N(v.y()) + ", " + N(v.z()) + "]"; }
std::string M(const Matrix3d& m) {
  std::string s = "[";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s += (r || c ? ", " : "") + N(m(r, c));
  }
  return s + "]";
}
std::string Q(std::string_view s) { return internal::JsonQuote(s); }

std::string FormatPrimitive(const Primitive& p) {
  std::ostringstream o;
  const bool line = p.kind == Primitive::Kind::kLine;
  o << "{\"kind\": " << (line ? "\"line\"" : "\"arc\"") << ", \"start_mm\": " << V(line ? p.line.start_mm : p.arc.start_mm)
    << ", \"end_mm\": " << V(line ? p.line.end_mm : p.arc.end_mm) << ", \"length_mm\": " << N(p.length_mm)
    << ", \"length_sigma_mm\": " << N(p.length_sigma_mm) << ", \"first_point\": " << p.first_point
    << ", \"last_point\": " << p.last_point << ", \"rms_deviation_mm\": " << N(p.rms_deviation_mm)
    << ", \"max_deviation_mm\": " << N(p.max_deviation_mm);
  if (!line) {
    o << ", \"centre_mm\": " << V(p.arc.centre_mm) << ", \"normal\": " << V(p.arc.normal)
      << ", \"radius_mm\": " << N(p.arc.radius_mm) << ", \"radius_sigma_mm\": " << N(p.radius_sigma_mm)
      << ", \"sweep_deg\": " << N(p.arc.sweep_deg) << ", \"centre_cov_mm2\": " << M(p.centre_cov_mm2);
  }
  o << "}";
  return o.str();
}

std::string FormatPoint(const WeldPoint& w) {
  const Vector3d ypr = EulerZYXFromRotation(w.R_W_T) * kRadToDeg;
  std::ostringstream o;
  o << "{\"primitive\": " << w.primitive << ", \"s_mm\": " << N(w.s_mm) << ", \"position_mm\": " << V(w.position_mm)
    << ", \"position_cov_mm2\": " << M(w.position_cov_mm2) << ", \"tangent\": " << V(w.tangent)
    << ", \"travel_deg\": " << N(w.angles.travel_deg) << ", \"work_deg\": " << N(w.angles.work_deg)
    << ", \"twist_deg\": " << N(w.angles.twist_deg) << ", \"ypr_deg\": " << V(ypr)
    << ", \"speed_mm_s\": " << N(w.speed_mm_s) << ", \"time_s\": " << N(w.time_s)
    << ", \"corner\": " << (w.corner ? "true" : "false") << "}";
  return o.str();
}

// ---- reading --------------------------------------------------------------------------------

// Reads typed members, keeping the first error (later reads of a failed document return
// defaults and are not looked at).
class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  bool ok() const { return !error_; }
  const Error& error() const { return *error_; }

  void Fail(const JsonValue& at, const std::string& path, const std::string& what) {
    if (!error_) {
      error_ = MakeError(ErrorCode::kProtocolError,
                         source_ + ":" + std::to_string(at.line) + ": " + (path.empty() ? "(document)" : path) +
                             ": " + what);
    }
  }

  static std::string Describe(const JsonValue& v) {
    switch (v.type) {
      case JsonValue::Type::kNull: return "null";
      case JsonValue::Type::kBool: return v.boolean ? "true" : "false";
      case JsonValue::Type::kNumber: return N(v.number);
      case JsonValue::Type::kString: return internal::JsonQuote(v.string);
      case JsonValue::Type::kArray: return "an array";
      case JsonValue::Type::kObject: return "an object";
    }
    return "?";
  }

  // `v` must be an object whose members are among `keys`.
  bool Object(const JsonValue& v, const std::string& path, std::initializer_list<std::string_view> keys) {
    if (v.type != JsonValue::Type::kObject) {
      Fail(v, path, Describe(v) + " is not an object");
      return false;
    }
    for (const auto& [k, m] : v.object) {
      bool known = false;
      for (auto key : keys) known = known || key == k;
      if (!known) Fail(m, Join(path, k), "unknown member");
    }
    return ok();
  }

  const JsonValue* Member(const JsonValue& obj, const std::string& path, std::string_view key) {
    const JsonValue* m = obj.Find(key);
    if (m == nullptr) Fail(obj, path, "missing \"" + std::string(key) + "\"");
    return m;
  }

  double Number(const JsonValue& obj, const std::string& path, std::string_view key) {
    const JsonValue* m = Member(obj, path, key);
    if (m == nullptr) return 0.0;
    if (m->type != JsonValue::Type::kNumber) {
      Fail(*m, Join(path, key), Describe(*m) + " is not a number");
      return 0.0;
    }
    return m->number;
  }
  int Integer(const JsonValue& obj, const std::string& path, std::string_view key, int lo, int hi) {
    const double d = Number(obj, path, key);
    if (!ok()) return 0;
    if (d != std::floor(d) || d < lo || d > hi) {
      Fail(*obj.Find(key), Join(path, key), N(d) + " is not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return 0;
    }
    return static_cast<int>(d);
  }
  // A number in [lo, hi].
  double Ranged(const JsonValue& obj, const std::string& path, std::string_view key, double lo, double hi) {
    const double d = Number(obj, path, key);
    if (ok() && !(d >= lo && d <= hi)) Fail(*obj.Find(key), Join(path, key), N(d) + " is outside [" + N(lo) + ", " + N(hi) + "]");
    return d;
  }
  bool Bool(const JsonValue& obj, const std::string& path, std::string_view key) {
    const JsonValue* m = Member(obj, path, key);
    if (m == nullptr) return false;
    if (m->type != JsonValue::Type::kBool) Fail(*m, Join(path, key), Describe(*m) + " is not true or false");
    return m->boolean;
  }
  std::string String(const JsonValue& obj, const std::string& path, std::string_view key) {
    const JsonValue* m = Member(obj, path, key);
    if (m == nullptr) return {};
    if (m->type != JsonValue::Type::kString) Fail(*m, Join(path, key), Describe(*m) + " is not a string");
    return m->string;
  }
  std::vector<double> Numbers(const JsonValue& obj, const std::string& path, std::string_view key, std::size_t n) {
    const JsonValue* m = Member(obj, path, key);
    std::vector<double> out(n, 0.0);
    if (m == nullptr) return out;
    if (m->type != JsonValue::Type::kArray || m->array.size() != n) {
      Fail(*m, Join(path, key), Describe(*m) + (m->type == JsonValue::Type::kArray ? " of " + std::to_string(m->array.size()) : "") +
                                    " is not an array of " + std::to_string(n) + " numbers");
      return out;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (m->array[i].type != JsonValue::Type::kNumber) {
        Fail(m->array[i], Join(path, key) + "[" + std::to_string(i) + "]", Describe(m->array[i]) + " is not a number");
        return out;
      }
      out[i] = m->array[i].number;
    }
    return out;
  }
  Vector3d Vec(const JsonValue& obj, const std::string& path, std::string_view key) {
    const auto a = Numbers(obj, path, key, 3);
    return {a[0], a[1], a[2]};
  }
  Vector3d Unit(const JsonValue& obj, const std::string& path, std::string_view key) {
    const Vector3d v = Vec(obj, path, key);
    if (ok() && std::abs(v.norm() - 1.0) > 1e-6) Fail(*obj.Find(key), Join(path, key), "is not a unit vector (norm " + N(v.norm()) + ")");
    return v;
  }
  Matrix3d Cov(const JsonValue& obj, const std::string& path, std::string_view key) {
    const auto a = Numbers(obj, path, key, 9);
    Matrix3d m;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = a[static_cast<std::size_t>(i)];
    if (!ok()) return m;
    const double scale = std::max(1e-300, m.cwiseAbs().maxCoeff());
    if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
      Fail(*obj.Find(key), Join(path, key), "is not symmetric");
    } else if (m.diagonal().minCoeff() < 0.0) {
      Fail(*obj.Find(key), Join(path, key), "has a negative variance " + N(m.diagonal().minCoeff()));
    }
    return m;
  }
  const std::vector<JsonValue>* Array(const JsonValue& obj, const std::string& path, std::string_view key) {
    const JsonValue* m = Member(obj, path, key);
    if (m == nullptr) return nullptr;
    if (m->type != JsonValue::Type::kArray) {
      Fail(*m, Join(path, key), Describe(*m) + " is not an array");
      return nullptr;
    }
    return &m->array;
  }
  std::string Sha256(const JsonValue& obj, const std::string& path, std::string_view key) {
    const std::string s = String(obj, path, key);
    bool hex = s.size() == 64;
    for (char c : s) hex = hex && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
    if (ok() && !hex) Fail(*obj.Find(key), Join(path, key), internal::JsonQuote(s) + " is not 64 lowercase hex digits");
    return s;
  }

  static std::string Join(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
  }
  static std::string Index(const std::string& path, std::string_view key, std::size_t i) {
    return Join(path, key) + "[" + std::to_string(i) + "]";
  }

 private:
  std::string source_;
  std::optional<Error> error_;
};

JobFile ReadJobFile(Reader& r, const JsonValue& v, const std::string& path, std::string_view file_key,
                    std::string_view sha_key) {
  JobFile f;
  f.file = r.String(v, path, file_key);
  if (r.ok() && f.file.empty()) r.Fail(*v.Find(file_key), Reader::Join(path, file_key), "is empty");
  f.sha256 = r.Sha256(v, path, sha_key);
  return f;
}

Primitive ReadPrimitive(Reader& r, const JsonValue& v, const std::string& path) {
  Primitive p;
  if (!r.Object(v, path, {"kind", "start_mm", "end_mm", "length_mm", "length_sigma_mm", "first_point", "last_point",
                          "rms_deviation_mm", "max_deviation_mm", "centre_mm", "normal", "radius_mm", "radius_sigma_mm",
                          "sweep_deg", "centre_cov_mm2"})) {
    return p;
  }
  const std::string kind = r.String(v, path, "kind");
  if (r.ok() && kind != "line" && kind != "arc") r.Fail(*v.Find("kind"), path + ".kind", internal::JsonQuote(kind) + " is not \"line\" or \"arc\"");
  p.kind = kind == "arc" ? Primitive::Kind::kArc : Primitive::Kind::kLine;
  const Vector3d start = r.Vec(v, path, "start_mm"), end = r.Vec(v, path, "end_mm");
  p.length_mm = r.Ranged(v, path, "length_mm", 0.0, 1e9);
  p.length_sigma_mm = r.Ranged(v, path, "length_sigma_mm", 0.0, 1e9);
  p.first_point = r.Integer(v, path, "first_point", 0, 1 << 30);
  p.last_point = r.Integer(v, path, "last_point", 0, 1 << 30);
  if (r.ok() && p.last_point < p.first_point) r.Fail(*v.Find("last_point"), path + ".last_point", std::to_string(p.last_point) + " is before first_point " + std::to_string(p.first_point));
  p.rms_deviation_mm = r.Ranged(v, path, "rms_deviation_mm", 0.0, 1e9);
  p.max_deviation_mm = r.Ranged(v, path, "max_deviation_mm", 0.0, 1e9);
  if (p.kind == Primitive::Kind::kLine) {
    p.line.start_mm = start, p.line.end_mm = end;
    p.line.point_mm = 0.5 * (start + end);
    if ((end - start).norm() > 0.0) p.line.direction = (end - start).normalized();
  } else {
    p.arc.start_mm = start, p.arc.end_mm = end;
    p.arc.centre_mm = r.Vec(v, path, "centre_mm");
    p.arc.normal = r.Unit(v, path, "normal");
    p.arc.radius_mm = r.Ranged(v, path, "radius_mm", 1e-9, 1e9);
    p.radius_sigma_mm = r.Ranged(v, path, "radius_sigma_mm", 0.0, 1e9);
    p.arc.sweep_deg = r.Ranged(v, path, "sweep_deg", -360.0, 360.0);
    p.centre_cov_mm2 = r.Cov(v, path, "centre_cov_mm2");
  }
  return p;
}

WeldPoint ReadPoint(Reader& r, const JsonValue& v, const std::string& path, std::size_t primitives) {
  WeldPoint w;
  if (!r.Object(v, path, {"primitive", "s_mm", "position_mm", "position_cov_mm2", "tangent", "travel_deg", "work_deg",
                          "twist_deg", "ypr_deg", "speed_mm_s", "time_s", "corner"})) {
    return w;
  }
  w.primitive = r.Integer(v, path, "primitive", 0, static_cast<int>(primitives) - 1);
  w.s_mm = r.Ranged(v, path, "s_mm", 0.0, 1e9);
  w.position_mm = r.Vec(v, path, "position_mm");
  w.position_cov_mm2 = r.Cov(v, path, "position_cov_mm2");
  w.tangent = r.Unit(v, path, "tangent");
  w.angles.travel_deg = r.Ranged(v, path, "travel_deg", -90.0, 90.0);
  w.angles.work_deg = r.Ranged(v, path, "work_deg", -180.0, 180.0);
  w.angles.twist_deg = r.Ranged(v, path, "twist_deg", -180.0, 180.0);
  const Vector3d ypr = r.Vec(v, path, "ypr_deg") / kRadToDeg;
  w.R_W_T = RotationFromEulerZYX(ypr.x(), ypr.y(), ypr.z());
  w.speed_mm_s = r.Ranged(v, path, "speed_mm_s", 0.0, 100.0);
  w.time_s = r.Ranged(v, path, "time_s", 0.0, 1e9);
  w.corner = r.Bool(v, path, "corner");
  return w;
}

}  // namespace

std::string FormatWeldJob(const WeldJobFile& f) {
  std::ostringstream o;
  o << "{\n  \"format\": " << Q(kFormat) << ",\n  \"version\": " << kVersion << ",\n";
  o << "  \"source\": {\"path_file\": " << Q(f.source.file) << ", \"path_sha256\": " << Q(f.source.sha256)
    << ", \"of\": " << Q(f.of) << "},\n";
  o << "  \"calibration\": [";
  for (std::size_t i = 0; i < f.calibration.size(); ++i) {
    o << (i ? ",\n    " : "\n    ") << "{\"file\": " << Q(f.calibration[i].file) << ", \"sha256\": " << Q(f.calibration[i].sha256) << "}";
  }
  o << (f.calibration.empty() ? "],\n" : "\n  ],\n");
  const WeldJobConfig& c = f.config;
  o << "  \"settings\": {\"tolerance_mm\": " << N(f.tolerance_mm) << ", \"spacing_mm\": " << N(c.spacing_mm)
    << ", \"angle_window_mm\": " << N(c.angle_window_mm) << ", \"keep_window_mm\": " << N(c.smooth.keep_window_mm)
    << ", \"travel_speed_mm_s\": " << N(c.travel_speed_mm_s) << ", \"accel_mm_s2\": " << N(c.accel_mm_s2)
    << ", \"turn_speed_deg_s\": " << N(c.turn_speed_deg_s) << ", \"stop_turn_deg\": " << N(c.stop_turn_deg) << "},\n";
  o << "  \"segments\": [";
  for (std::size_t s = 0; s < f.segments.size(); ++s) {
    const WeldJob& j = f.segments[s].job;
    o << (s ? ",\n" : "\n") << "    {\"segment\": " << f.segments[s].segment << ", \"closed\": " << (j.seam.closed ? "true" : "false")
      << ", \"closes_inside_line\": " << (j.seam.closes_inside_line ? "true" : "false")
      << ", \"closing_line_length_mm\": " << N(j.seam.closing_line_length_mm)
      << ", \"closing_line_length_sigma_mm\": " << N(j.seam.closing_line_length_sigma_mm)
      << ", \"point_sigma_mm\": " << N(j.seam.point_sigma_mm) << ", \"surface_normal\": " << V(j.surface_normal)
      << ", \"length_mm\": " << N(j.length_mm) << ", \"duration_s\": " << N(j.duration_s)
      << ", \"smoothed_max_moved_mm\": " << N(j.smoothed_max_moved_mm) << ",\n     \"primitives\": [";
    for (std::size_t k = 0; k < j.seam.primitives.size(); ++k) o << (k ? ",\n      " : "\n      ") << FormatPrimitive(j.seam.primitives[k]);
    o << "\n     ],\n     \"corners\": [";
    for (std::size_t k = 0; k < j.seam.corners.size(); ++k) {
      const Corner& cr = j.seam.corners[k];
      o << (k ? ",\n      " : "\n      ") << "{\"before\": " << cr.before << ", \"position_mm\": " << V(cr.position_mm)
        << ", \"position_cov_mm2\": " << M(cr.position_cov_mm2) << ", \"turn_deg\": " << N(cr.turn_deg) << "}";
    }
    o << (j.seam.corners.empty() ? "],\n" : "\n     ],\n") << "     \"points\": [";
    for (std::size_t k = 0; k < j.points.size(); ++k) o << (k ? ",\n      " : "\n      ") << FormatPoint(j.points[k]);
    o << "\n     ]}";
  }
  o << (f.segments.empty() ? "],\n" : "\n  ],\n") << "  \"breaks\": [";
  for (std::size_t b = 0; b < f.breaks.size(); ++b) {
    o << (b ? ",\n    " : "\n    ") << "{\"after_segment\": " << f.breaks[b].after_segment << ", \"reason\": " << Q(f.breaks[b].reason)
      << ", \"start_time_s\": " << N(f.breaks[b].start_time_s) << ", \"end_time_s\": " << N(f.breaks[b].end_time_s) << "}";
  }
  o << (f.breaks.empty() ? "]\n}\n" : "\n  ]\n}\n");
  return o.str();
}

Expected<WeldJobFile> ParseWeldJob(std::string_view text, std::string_view source) {
  auto doc = internal::ParseJson(text, source);
  if (!doc) return doc.error();
  Reader r(source);
  WeldJobFile f;
  const JsonValue& d = *doc;
  if (!r.Object(d, "", {"format", "version", "source", "calibration", "settings", "segments", "breaks"})) return r.error();
  const std::string format = r.String(d, "", "format");
  if (r.ok() && format != kFormat) r.Fail(*d.Find("format"), "format", Q(format) + " is not " + Q(kFormat));
  const int version = r.Integer(d, "", "version", 0, 1 << 20);
  if (r.ok() && version != kVersion) r.Fail(*d.Find("version"), "version", std::to_string(version) + " is not 1 (this reader's)");
  if (const JsonValue* s = r.Member(d, "", "source"); s && r.Object(*s, "source", {"path_file", "path_sha256", "of"})) {
    f.source = ReadJobFile(r, *s, "source", "path_file", "path_sha256");
    f.of = r.String(*s, "source", "of");
    if (r.ok() && f.of != "G" && f.of != "P") r.Fail(*s->Find("of"), "source.of", Q(f.of) + " is not \"G\" or \"P\"");
  }
  if (const auto* cal = r.Array(d, "", "calibration")) {
    for (std::size_t i = 0; i < cal->size() && r.ok(); ++i) {
      const std::string path = Reader::Index("", "calibration", i);
      if (r.Object((*cal)[i], path, {"file", "sha256"})) f.calibration.push_back(ReadJobFile(r, (*cal)[i], path, "file", "sha256"));
    }
  }
  if (const JsonValue* s = r.Member(d, "", "settings");
      s && r.Object(*s, "settings", {"tolerance_mm", "spacing_mm", "angle_window_mm", "keep_window_mm", "travel_speed_mm_s",
                                     "accel_mm_s2", "turn_speed_deg_s", "stop_turn_deg"})) {
    const std::string p = "settings";
    f.tolerance_mm = r.Ranged(*s, p, "tolerance_mm", 1e-9, 1e6);
    f.config.spacing_mm = r.Ranged(*s, p, "spacing_mm", 1e-9, 100.0);
    f.config.angle_window_mm = r.Ranged(*s, p, "angle_window_mm", 0.0, 10000.0);
    f.config.smooth.keep_window_mm = r.Ranged(*s, p, "keep_window_mm", 0.0, 10000.0);
    f.config.travel_speed_mm_s = r.Ranged(*s, p, "travel_speed_mm_s", 1e-9, 100.0);
    f.config.accel_mm_s2 = r.Ranged(*s, p, "accel_mm_s2", 1e-9, 10000.0);
    f.config.turn_speed_deg_s = r.Ranged(*s, p, "turn_speed_deg_s", 1e-9, 60.0);
    f.config.stop_turn_deg = r.Ranged(*s, p, "stop_turn_deg", 0.0, 180.0);
  }
  const auto* segs = r.Array(d, "", "segments");
  for (std::size_t si = 0; segs && si < segs->size() && r.ok(); ++si) {
    const std::string sp = Reader::Index("", "segments", si);
    const JsonValue& sv = (*segs)[si];
    if (!r.Object(sv, sp, {"segment", "closed", "closes_inside_line", "closing_line_length_mm", "closing_line_length_sigma_mm", "point_sigma_mm", "surface_normal", "length_mm", "duration_s",
                           "smoothed_max_moved_mm", "primitives", "corners", "points"})) {
      break;
    }
    JobSegment seg;
    WeldJob& j = seg.job;
    seg.segment = r.Integer(sv, sp, "segment", 0, 1 << 30);
    if (r.ok() && si > 0 && seg.segment <= f.segments.back().segment) {
      r.Fail(*sv.Find("segment"), sp + ".segment", std::to_string(seg.segment) + " does not follow segment " + std::to_string(f.segments.back().segment));
    }
    j.seam.closed = r.Bool(sv, sp, "closed");
    // Absent in the files written before it existed: those seams closed at a corner.
    j.seam.closes_inside_line = sv.Find("closes_inside_line") != nullptr && r.Bool(sv, sp, "closes_inside_line");
    if (r.ok() && j.seam.closes_inside_line && !j.seam.closed) {
      r.Fail(*sv.Find("closes_inside_line"), sp + ".closes_inside_line", "true for a seam that is not closed");
    }
    for (auto [key, value] : {std::pair{"closing_line_length_mm", &j.seam.closing_line_length_mm},
                              std::pair{"closing_line_length_sigma_mm", &j.seam.closing_line_length_sigma_mm}}) {
      if (sv.Find(key) != nullptr) *value = r.Ranged(sv, sp, key, 0.0, 1e9);
    }
    j.seam.point_sigma_mm = r.Ranged(sv, sp, "point_sigma_mm", 0.0, 1e6);
    j.surface_normal = r.Unit(sv, sp, "surface_normal");
    j.length_mm = r.Ranged(sv, sp, "length_mm", 0.0, 1e9);
    j.duration_s = r.Ranged(sv, sp, "duration_s", 0.0, 1e9);
    j.smoothed_max_moved_mm = r.Ranged(sv, sp, "smoothed_max_moved_mm", 0.0, 1e9);
    if (const auto* prims = r.Array(sv, sp, "primitives")) {
      if (r.ok() && prims->empty()) r.Fail(*sv.Find("primitives"), sp + ".primitives", "is empty");
      for (std::size_t k = 0; k < prims->size() && r.ok(); ++k) j.seam.primitives.push_back(ReadPrimitive(r, (*prims)[k], Reader::Index(sp, "primitives", k)));
    }
    const std::size_t np = j.seam.primitives.size();
    if (const auto* corners = r.Array(sv, sp, "corners")) {
      const std::size_t want = np == 0 ? 0 : (j.seam.HasClosingCorner() ? np : np - 1);
      if (r.ok() && corners->size() != want) {
        r.Fail(*sv.Find("corners"), sp + ".corners", std::to_string(corners->size()) + " corners for " + std::to_string(np) +
                                                         " primitives of a" + (j.seam.closed ? " closed" : "n open") + " seam, not " + std::to_string(want));
      }
      for (std::size_t k = 0; k < corners->size() && r.ok(); ++k) {
        const std::string cp = Reader::Index(sp, "corners", k);
        const JsonValue& cv = (*corners)[k];
        if (!r.Object(cv, cp, {"before", "position_mm", "position_cov_mm2", "turn_deg"})) break;
        Corner c;
        c.before = r.Integer(cv, cp, "before", 0, static_cast<int>(np) - 1);
        if (r.ok() && c.before != static_cast<int>(k)) r.Fail(*cv.Find("before"), cp + ".before", std::to_string(c.before) + " is not " + std::to_string(k));
        c.position_mm = r.Vec(cv, cp, "position_mm");
        c.position_cov_mm2 = r.Cov(cv, cp, "position_cov_mm2");
        c.turn_deg = r.Ranged(cv, cp, "turn_deg", 0.0, 180.0);
        j.seam.corners.push_back(c);
      }
    }
    if (const auto* points = r.Array(sv, sp, "points")) {
      if (r.ok() && points->size() < 2) r.Fail(*sv.Find("points"), sp + ".points", std::to_string(points->size()) + " points, a job needs at least 2");
      for (std::size_t k = 0; k < points->size() && r.ok(); ++k) {
        const std::string pp = Reader::Index(sp, "points", k);
        const JsonValue& pv = (*points)[k];
        WeldPoint w = ReadPoint(r, pv, pp, np);
        if (!r.ok()) break;
        if (w.speed_mm_s > f.config.travel_speed_mm_s * (1 + 1e-9)) {
          r.Fail(*pv.Find("speed_mm_s"), pp + ".speed_mm_s", N(w.speed_mm_s) + " is above the travel speed " + N(f.config.travel_speed_mm_s));
        }
        if (!j.points.empty()) {
          const WeldPoint& prev = j.points.back();
          const double ds = w.s_mm - prev.s_mm;
          if (ds < -1e-9) r.Fail(*pv.Find("s_mm"), pp + ".s_mm", N(w.s_mm) + " is before the previous point's " + N(prev.s_mm));
          if (w.time_s < prev.time_s - 1e-9) r.Fail(*pv.Find("time_s"), pp + ".time_s", N(w.time_s) + " is before the previous point's " + N(prev.time_s));
          if (w.primitive < prev.primitive) r.Fail(*pv.Find("primitive"), pp + ".primitive", std::to_string(w.primitive) + " is before the previous point's " + std::to_string(prev.primitive));
          if (ds > 1e-9) {
            const double accel = (w.speed_mm_s * w.speed_mm_s - prev.speed_mm_s * prev.speed_mm_s) / (2 * ds);
            if (std::abs(accel) > f.config.accel_mm_s2 * (1 + 1e-6) + 1e-9) {
              r.Fail(*pv.Find("speed_mm_s"), pp + ".speed_mm_s", "from " + N(prev.speed_mm_s) + " to " + N(w.speed_mm_s) + " over " + N(ds) +
                                                                     " mm is an acceleration of " + N(accel) + " mm/s^2, beyond accel_mm_s2 " + N(f.config.accel_mm_s2));
            }
          } else if (r.ok() && (w.speed_mm_s != 0.0 || prev.speed_mm_s != 0.0)) {
            r.Fail(*pv.Find("speed_mm_s"), pp + ".speed_mm_s", "a turn on the spot (s_mm unchanged) at a speed of " + N(w.speed_mm_s) + ", not 0");
          }
        }
        j.points.push_back(w);
      }
      if (r.ok() && !j.points.empty() && (j.points.front().speed_mm_s != 0.0 || j.points.back().speed_mm_s != 0.0)) {
        r.Fail(*sv.Find("points"), sp + ".points", "the job does not start and end at rest");
      }
    }
    f.segments.push_back(std::move(seg));
  }
  if (const auto* breaks = r.Array(d, "", "breaks")) {
    for (std::size_t b = 0; b < breaks->size() && r.ok(); ++b) {
      const std::string bp = Reader::Index("", "breaks", b);
      const JsonValue& bv = (*breaks)[b];
      if (!r.Object(bv, bp, {"after_segment", "reason", "start_time_s", "end_time_s"})) break;
      JobBreak k;
      k.after_segment = r.Integer(bv, bp, "after_segment", 0, std::max(0, static_cast<int>(f.segments.size()) - 1));
      k.reason = r.String(bv, bp, "reason");
      if (r.ok() && k.reason != "link_lost" && k.reason != "tob_lost" && k.reason != "operator_stop" && k.reason != "end" &&
                    k.reason != "reach_limit") {
        r.Fail(*bv.Find("reason"), bp + ".reason", Q(k.reason) + " is not one of link_lost, tob_lost, operator_stop, end, reach_limit");
      }
      k.start_time_s = r.Ranged(bv, bp, "start_time_s", 0.0, 1e9);
      k.end_time_s = r.Ranged(bv, bp, "end_time_s", 0.0, 1e9);
      if (r.ok() && k.end_time_s < k.start_time_s) r.Fail(*bv.Find("end_time_s"), bp + ".end_time_s", N(k.end_time_s) + " is before start_time_s " + N(k.start_time_s));
      f.breaks.push_back(k);
    }
  }
  if (!r.ok()) return r.error();
  return f;
}

Status WriteWeldJob(const std::filesystem::path& file, const WeldJobFile& job) {
  return WriteFileAtomically(file, FormatWeldJob(job));
}

Expected<WeldJobFile> ReadWeldJob(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return MakeError(ErrorCode::kNotFound, "weld job file " + file.string() + " cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseWeldJob(text.str(), file.string());
}

Expected<std::string> Sha256OfFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return MakeError(ErrorCode::kNotFound, "file " + file.string() + " cannot be opened for its checksum");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (ctx == nullptr || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx);
    return MakeError(ErrorCode::kInvalidArgument, "SHA-256 is not available from libcrypto");
  }
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    if (in.gcount() > 0) EVP_DigestUpdate(ctx, buf, static_cast<std::size_t>(in.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  for (unsigned int i = 0; i < len; ++i) {
    char b[3];
    std::snprintf(b, sizeof b, "%02x", md[i]);
    hex += b;
  }
  return hex;
}

}  // namespace hpt::seam
