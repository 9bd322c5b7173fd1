#include "hpt/path_store/path.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "hpt/core/config.h"

namespace hpt::path_store {
namespace {

constexpr std::array<const char*, 6> kStateNames = {"x_mm", "y_mm", "z_mm", "yaw_deg", "pitch_deg", "roll_deg"};

void AppendFixed(std::string* out, double v) {
  char buf[64];
  const int n = std::snprintf(buf, sizeof(buf), "%.6f", v);
  out->append(buf, static_cast<std::size_t>(n));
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

}  // namespace

std::string FormatPathText(const Path& path) {
  std::string out;
  out.reserve(path.points.size() * 80);
  for (const PathPoint& p : path.points) {
    const auto a = p.w.ToArray();
    for (std::size_t i = 0; i < 6; ++i) {
      if (i > 0) out += ' ';
      AppendFixed(&out, a[i]);
    }
    out += '\n';
  }
  return out;
}

std::string FormatPathCsv(const Path& path) {
  std::string out(kCsvHeader);
  out += '\n';
  for (const PathPoint& p : path.points) {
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
    out += '\n';
  }
  return out;
}

Expected<Path> ParsePathText(std::string_view text, std::string_view source) {
  Path path;
  const auto lines = Lines(text);
  for (std::size_t ln = 0; ln < lines.size(); ++ln) {
    std::vector<std::string_view> fields;
    std::string_view line = lines[ln];
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      const std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
      if (i > start) fields.push_back(line.substr(start, i - start));
    }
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
  return path;
}

Expected<Path> ParsePathCsv(std::string_view text, std::string_view source) {
  const auto lines = Lines(text);
  if (lines.empty() || lines[0] != kCsvHeader) {
    return LineError(source, 1,
                     "header " + Quoted(lines.empty() ? std::string_view() : lines[0]) + " is not " +
                         Quoted(kCsvHeader));
  }
  Path path;
  for (std::size_t ln = 1; ln < lines.size(); ++ln) {
    const std::string_view line = lines[ln];
    if (line.empty()) continue;
    std::vector<std::string_view> f;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      f.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (f.size() != 10) {
      return LineError(source, ln + 1, "expected 10 comma-separated fields, got " + std::to_string(f.size()));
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
    path.points.push_back(p);
  }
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
