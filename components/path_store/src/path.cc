#include "hpt/path_store/path.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/pose.h"

namespace hpt::path_store {
namespace {

constexpr std::array<const char*, 6> kStateNames = {"x_mm", "y_mm", "z_mm", "yaw_deg", "pitch_deg", "roll_deg"};

// A covariance field: 7 significant digits (a sigma of 0.0057 deg keeps its precision).
void AppendSignificant(std::string* out, double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof(buf), "%.7g", v);
  out->append(buf, static_cast<std::size_t>(std::clamp(n, 0, static_cast<int>(sizeof(buf)) - 1)));
}

void AppendFixed(std::string* out, double v) {
  // The largest double in %.6f is 309 digits, a sign, a point and 6 decimals.
  char buf[328];
  const int n = std::snprintf(buf, sizeof(buf), "%.6f", v);
  out->append(buf, static_cast<std::size_t>(std::clamp(n, 0, static_cast<int>(sizeof(buf)) - 1)));
}

// Splits text into lines; strips one trailing '\r'.
std::vector<std::string_view> Lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

Error LineError(std::string_view source, std::size_t line, const std::string& what) {
  return MakeError(ErrorCode::kProtocolError, std::string(source) + ":" + std::to_string(line) + ": " + what);
}

std::string Quoted(std::string_view s) {
  std::string q = "'";
  q.append(s);
  q += "'";
  return q;
}

Expected<double> ParseDouble(std::string_view s, std::string_view source, std::size_t line, const char* field) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end) {
    return LineError(source, line, std::string(field) + ": " + Quoted(s) + " is not a number");
  }
  if (!std::isfinite(v)) return LineError(source, line, std::string(field) + ": " + Quoted(s) + " is not finite");
  return v;
}

// One of x y z yaw pitch roll (k = 0..5); an angle (k >= 3) must lie in [-kMaxAngleDeg, kMaxAngleDeg].
Expected<double> ParseStateField(std::string_view s, std::string_view source, std::size_t line, std::size_t k) {
  HPT_ASSIGN_OR_RETURN(const double v, ParseDouble(s, source, line, kStateNames[k]));
  if (k >= 3 && std::abs(v) > kMaxAngleDeg) {
    return LineError(source, line, std::string(kStateNames[k]) + ": " + Quoted(s) + " is outside [-360, 360] deg");
  }
  return v;
}

Expected<int> ParseInt(std::string_view s, std::string_view source, std::size_t line, const char* field, int lo,
                       int hi) {
  int v = 0;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end) {
    return LineError(source, line, std::string(field) + ": " + Quoted(s) + " is not an integer");
  }
  if (v < lo || v > hi) {
    return LineError(source, line,
                     std::string(field) + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
  }
  return v;
}

Expected<TimeNs> ParseNs(std::string_view s, std::string_view source, std::size_t line) {
  long long v = 0;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end || v < 0) {
    return LineError(source, line, "origin_ns: " + Quoted(s) + " is not an integer >= 0");
  }
  return static_cast<TimeNs>(v);
}

// A break's fields (reason, start, end), `before_index` = points so far.
Expected<PathBreak> ParseBreak(std::string_view reason, std::string_view start, std::string_view end,
                               std::string_view source, std::size_t line, int before_index) {
  PathBreak b;
  b.before_index = before_index;
  bool known = false;
  std::string names;
  for (const auto& e : EnumNames(BreakReason{})) {
    if (!names.empty()) names += ", ";
    names += e.name;
    if (reason == e.name) b.reason = e.value, known = true;
  }
  if (!known) return LineError(source, line, "reason: " + Quoted(reason) + " is not one of " + names);
  HPT_ASSIGN_OR_RETURN(b.start_time_s, ParseDouble(start, source, line, "start_time_s"));
  HPT_ASSIGN_OR_RETURN(b.end_time_s, ParseDouble(end, source, line, "end_time_s"));
  if (b.end_time_s < b.start_time_s) {
    return LineError(source, line,
                     "end_time_s: " + Quoted(end) + " is before start_time_s " + Quoted(start));
  }
  return b;
}

// Fields of `line` split on runs of spaces or tabs.
std::vector<std::string_view> SplitBlank(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

std::vector<std::string_view> SplitComma(std::string_view line) {
  std::vector<std::string_view> f;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    f.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return f;
}

// Breaks at `index` (their before_index), in order, from position *next on.
template <typename F>
void EmitBreaksAt(const Path& path, int index, std::size_t* next, F&& emit) {
  while (*next < path.breaks.size() && path.breaks[*next].before_index <= index) emit(path.breaks[(*next)++]);
}

}  // namespace

std::span<const EnumName<BreakReason>> EnumNames(BreakReason) {
  static constexpr EnumName<BreakReason> kNames[] = {{BreakReason::kLinkLost, "link_lost"},
                                                     {BreakReason::kTobLost, "tob_lost"},
                                                     {BreakReason::kOperatorStop, "operator_stop"},
                                                     {BreakReason::kEnd, "end"},
                                                     {BreakReason::kReachLimit, "reach_limit"}};
  return kNames;
}

std::string_view BreakReasonName(BreakReason reason) {
  for (const auto& e : EnumNames(BreakReason{})) {
    if (e.value == reason) return e.name;
  }
  return "?";
}

std::vector<double> StepsWithinSegments(const Path& path) {
  std::vector<double> steps;
  for (std::size_t k = 1; k < path.points.size(); ++k) {
    if (path.points[k].segment != path.points[k - 1].segment) continue;
    const StateVector& a = path.points[k - 1].w;
    const StateVector& b = path.points[k].w;
    steps.push_back(std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm, b.z_mm - a.z_mm));
  }
  return steps;
}

int SegmentCount(const Path& path) {
  if (path.points.empty()) return 0;
  int n = 1;
  for (const PathBreak& b : path.breaks) {
    if (b.before_index > 0 && b.before_index < static_cast<int>(path.points.size())) ++n;
  }
  return n;
}

void AssignSegments(Path* path) {
  std::size_t next = 0;
  int segment = 0;
  for (std::size_t i = 0; i < path->points.size(); ++i) {
    while (next < path->breaks.size() && path->breaks[next].before_index <= static_cast<int>(i)) {
      if (path->breaks[next].before_index > 0) ++segment;
      ++next;
    }
    path->points[i].segment = segment;
  }
}

namespace {

// The covariance as the files write it: six sigmas (mm, deg) and the 15 correlations of the
// upper triangle, row by row.
std::array<double, 21> CovarianceFields(const Matrix6d& cov) {
  std::array<double, 21> f{};
  const Eigen::Matrix<double, 6, 1> sd = SigmasMmDeg(cov);
  for (int i = 0; i < 6; ++i) f[static_cast<std::size_t>(i)] = sd[i];
  std::size_t k = 6;
  for (int i = 0; i < 6; ++i) {
    for (int j = i + 1; j < 6; ++j) {
      const double d = std::sqrt(cov(i, i) * cov(j, j));
      f[k++] = d > 0.0 ? std::clamp(cov(i, j) / d, -1.0, 1.0) : 0.0;
    }
  }
  return f;
}

// The covariance (mm, rad) from the files' 21 fields.
Matrix6d CovarianceFromFields(const std::array<double, 21>& f) {
  Eigen::Matrix<double, 6, 1> sd;
  for (int i = 0; i < 6; ++i) sd[i] = f[static_cast<std::size_t>(i)] * (i < 3 ? 1.0 : DegToRad(1.0));
  Matrix6d cov = Matrix6d::Zero();
  for (int i = 0; i < 6; ++i) cov(i, i) = sd[i] * sd[i];
  std::size_t k = 6;
  for (int i = 0; i < 6; ++i) {
    for (int j = i + 1; j < 6; ++j) cov(i, j) = cov(j, i) = f[k++] * sd[i] * sd[j];
  }
  return cov;
}

// The names of the 21 covariance fields, as kCsvHeader has them.
const char* CovarianceFieldName(std::size_t k) {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> n;
    std::string_view rest = kCsvHeader.substr(kCsvHeaderV2.size() + 1);
    while (!rest.empty()) {
      const auto comma = rest.find(',');
      n.emplace_back(rest.substr(0, comma));
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
    return n;
  }();
  return kNames[k].c_str();
}

// Parses the 21 covariance fields of one line.
template <typename Fields>
Expected<Matrix6d> ParseCovariance(const Fields& fields, std::size_t first, std::string_view source, std::size_t line) {
  std::array<double, 21> f{};
  for (std::size_t k = 0; k < 21; ++k) {
    const char* name = CovarianceFieldName(k);
    HPT_ASSIGN_OR_RETURN(f[k], ParseDouble(fields[first + k], source, line, name));
    const bool ok = k < 6 ? f[k] >= 0.0 : std::abs(f[k]) <= 1.0;
    if (!ok) {
      return LineError(source, line, std::string(name) + ": " + Quoted(fields[first + k]) +
                                         (k < 6 ? " is negative" : " is outside [-1, 1]"));
    }
  }
  return CovarianceFromFields(f);
}

}  // namespace

std::string FormatPathText(const Path& path) {
  std::string out;
  out.reserve(path.points.size() * 80);
  if (path.origin_ns != 0) out += "# origin_ns " + std::to_string(path.origin_ns) + "\n";
  std::size_t next = 0;
  auto emit = [&](const PathBreak& b) {
    out += "# break ";
    out += BreakReasonName(b.reason);
    out += ' ';
    AppendFixed(&out, b.start_time_s);
    out += ' ';
    AppendFixed(&out, b.end_time_s);
    out += '\n';
  };
  for (std::size_t k = 0; k < path.points.size(); ++k) {
    EmitBreaksAt(path, static_cast<int>(k), &next, emit);
    const auto a = path.points[k].w.ToArray();
    for (std::size_t i = 0; i < 6; ++i) {
      if (i > 0) out += ' ';
      AppendFixed(&out, a[i]);
    }
    out += '\n';
    if (!path.points[k].cov.isZero(0.0)) {
      out += "# cov";
      for (double v : CovarianceFields(path.points[k].cov)) {
        out += ' ';
        AppendSignificant(&out, v);
      }
      out += '\n';
    }
  }
  EmitBreaksAt(path, std::numeric_limits<int>::max(), &next, emit);
  return out;
}

std::string FormatPathCsv(const Path& path) {
  std::string out(kCsvHeader);
  out += '\n';
  if (path.origin_ns != 0) out += "#origin_ns," + std::to_string(path.origin_ns) + "\n";
  std::size_t next = 0;
  int segment = 0;  // from the breaks written so far (AssignSegments' rule), whatever the points say
  auto emit = [&](const PathBreak& b) {
    if (b.before_index > 0) ++segment;
    out += "#break,";
    out += BreakReasonName(b.reason);
    out += ',';
    AppendFixed(&out, b.start_time_s);
    out += ',';
    AppendFixed(&out, b.end_time_s);
    out += '\n';
  };
  for (std::size_t k = 0; k < path.points.size(); ++k) {
    EmitBreaksAt(path, static_cast<int>(k), &next, emit);
    const PathPoint& p = path.points[k];
    out += std::to_string(p.index);
    out += ',';
    AppendFixed(&out, p.time_s);
    for (double v : p.w.ToArray()) {
      out += ',';
      AppendFixed(&out, v);
    }
    out += ',';
    out += std::to_string(p.sources_seen);
    out += ',';
    out += std::to_string(p.frames_used);
    out += ',';
    out += std::to_string(segment);
    for (double v : CovarianceFields(p.cov)) {
      out += ',';
      AppendSignificant(&out, v);
    }
    out += '\n';
  }
  EmitBreaksAt(path, std::numeric_limits<int>::max(), &next, emit);
  return out;
}

Expected<Path> ParsePathText(std::string_view text, std::string_view source) {
  Path path;
  const auto lines = Lines(text);
  for (std::size_t ln = 0; ln < lines.size(); ++ln) {
    const std::string_view line = lines[ln];
    const std::size_t first = line.find_first_not_of(" \t");
    if (first != std::string_view::npos && line[first] == '#') {
      const auto f = SplitBlank(line.substr(first + 1));
      if (!f.empty() && f[0] == "break") {
        if (f.size() != 4) {
          return LineError(source, ln + 1,
                           "expected '# break <reason> <start_time_s> <end_time_s>', got " +
                               std::to_string(f.size() - 1) + " fields after 'break'");
        }
        HPT_ASSIGN_OR_RETURN(auto b, ParseBreak(f[1], f[2], f[3], source, ln + 1, static_cast<int>(path.points.size())));
        path.breaks.push_back(b);
      } else if (!f.empty() && f[0] == "origin_ns") {
        if (f.size() != 2) return LineError(source, ln + 1, "expected '# origin_ns <integer>'");
        HPT_ASSIGN_OR_RETURN(path.origin_ns, ParseNs(f[1], source, ln + 1));
      } else if (!f.empty() && f[0] == "cov") {
        if (f.size() != 22) {
          return LineError(source, ln + 1, "expected '# cov' and 21 numbers (6 sigmas, 15 correlations), got " +
                                               std::to_string(f.size() - 1));
        }
        if (path.points.empty()) return LineError(source, ln + 1, "'# cov' before the first vector");
        HPT_ASSIGN_OR_RETURN(path.points.back().cov, ParseCovariance(f, 1, source, ln + 1));
      }
      continue;  // any other '#' line is a comment
    }
    const std::vector<std::string_view> fields = SplitBlank(line);
    if (fields.empty()) continue;
    if (fields.size() != 6) {
      return LineError(source, ln + 1,
                       "expected 6 numbers (x y z yaw pitch roll), got " + std::to_string(fields.size()));
    }
    std::array<double, 6> a{};
    for (std::size_t k = 0; k < 6; ++k) {
      HPT_ASSIGN_OR_RETURN(a[k], ParseStateField(fields[k], source, ln + 1, k));
    }
    PathPoint p;
    p.index = static_cast<int>(path.points.size());
    p.w = StateVector::FromArray(a);
    path.points.push_back(p);
  }
  AssignSegments(&path);
  return path;
}

Expected<Path> ParsePathCsv(std::string_view text, std::string_view source) {
  const auto lines = Lines(text);
  const bool v1 = !lines.empty() && lines[0] == kCsvHeaderV1;
  const bool v2 = !lines.empty() && lines[0] == kCsvHeaderV2;
  if (lines.empty() || (lines[0] != kCsvHeader && !v1 && !v2)) {
    return LineError(source, 1,
                     "header " + Quoted(lines.empty() ? std::string_view() : lines[0]) + " is not " +
                         Quoted(kCsvHeader) + " (or an older one, " + Quoted(kCsvHeaderV2) + " or " +
                         Quoted(kCsvHeaderV1) + ")");
  }
  const std::size_t columns = v1 ? 10 : v2 ? 11 : 32;
  Path path;
  int segment_now = 0;  // the breaks between points so far
  for (std::size_t ln = 1; ln < lines.size(); ++ln) {
    const std::string_view line = lines[ln];
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (v1) return LineError(source, ln + 1, "a '#' row in a file with the old header " + Quoted(kCsvHeaderV1));
      const auto f = SplitComma(line.substr(1));
      if (f[0] == "break") {
        if (f.size() != 4) {
          return LineError(source, ln + 1,
                           "expected '#break,<reason>,<start_time_s>,<end_time_s>', got " + std::to_string(f.size()) +
                               " fields");
        }
        HPT_ASSIGN_OR_RETURN(auto b, ParseBreak(f[1], f[2], f[3], source, ln + 1, static_cast<int>(path.points.size())));
        path.breaks.push_back(b);
        if (b.before_index > 0) ++segment_now;
      } else if (f[0] == "origin_ns") {
        if (f.size() != 2) return LineError(source, ln + 1, "expected '#origin_ns,<integer>'");
        HPT_ASSIGN_OR_RETURN(path.origin_ns, ParseNs(f[1], source, ln + 1));
      } else {
        return LineError(source, ln + 1, "row " + Quoted(f[0]) + ": expected '#break' or '#origin_ns'");
      }
      continue;
    }
    const std::vector<std::string_view> f = SplitComma(line);
    if (f.size() != columns) {
      return LineError(source, ln + 1,
                       "expected " + std::to_string(columns) + " comma-separated fields, got " + std::to_string(f.size()));
    }
    PathPoint p;
    HPT_ASSIGN_OR_RETURN(p.index, ParseInt(f[0], source, ln + 1, "index", 0, 1 << 30));
    HPT_ASSIGN_OR_RETURN(p.time_s, ParseDouble(f[1], source, ln + 1, "time_s"));
    std::array<double, 6> a{};
    for (std::size_t k = 0; k < 6; ++k) {
      HPT_ASSIGN_OR_RETURN(a[k], ParseStateField(f[2 + k], source, ln + 1, k));
    }
    p.w = StateVector::FromArray(a);
    HPT_ASSIGN_OR_RETURN(p.sources_seen, ParseInt(f[8], source, ln + 1, "sources_seen", 0, 3));
    HPT_ASSIGN_OR_RETURN(p.frames_used, ParseInt(f[9], source, ln + 1, "frames_used", 0, 1 << 30));
    if (columns == 32) {
      HPT_ASSIGN_OR_RETURN(p.cov, ParseCovariance(f, 11, source, ln + 1));
    }
    path.points.push_back(p);
    if (!v1) {
      HPT_ASSIGN_OR_RETURN(const int segment, ParseInt(f[10], source, ln + 1, "segment", 0, 1 << 30));
      if (segment != segment_now) {
        return LineError(source, ln + 1,
                         "segment: " + std::to_string(segment) + " differs from the " + std::to_string(segment_now) +
                             " the '#break' rows above give");
      }
    }
  }
  AssignSegments(&path);
  return path;
}

Status WritePathText(const std::filesystem::path& file, const Path& path) {
  return WriteFileAtomically(file, FormatPathText(path));
}

Status WritePathCsv(const std::filesystem::path& file, const Path& path) {
  return WriteFileAtomically(file, FormatPathCsv(path));
}

Expected<Path> ReadPathText(const std::filesystem::path& file) {
  HPT_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(file));
  return ParsePathText(text, file.string());
}

Expected<Path> ReadPathCsv(const std::filesystem::path& file) {
  HPT_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(file));
  return ParsePathCsv(text, file.string());
}

}  // namespace hpt::path_store
