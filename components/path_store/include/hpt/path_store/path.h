#pragma once
/// @file
/// A taught path and its two file formats (the paper's section 4, step 10: "store the vector").
///
/// Plain text (the paper's file, e.g. `TeachingBS.txt`): one vector per line,
///     x y z yaw pitch roll
/// six decimal numbers separated by one space, "%.6f" (1e-6 mm / deg resolution), '\n' line
/// ends, no header. Reading accepts any run of spaces or tabs between fields, a trailing '\r',
/// and skips empty lines; times, sources and frame counts are unknown there (0).
///
/// CSV: a header line, then one row per vector, comma separated, no quoting:
///     index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used
/// index an integer >= 0; time_s "%.6f" seconds from the start of recording; the six state
/// components "%.6f"; sources_seen an integer in [0, 3]; frames_used an integer >= 0.
///
/// Both are written atomically (WriteFileAtomically: a reader never sees half a file). Read
/// errors are kProtocolError naming the file, the line number, the field and the bad value
/// ("path.csv:12: z_mm: '1.2.3' is not a number"); a missing file is kNotFound. Every number must
/// be finite, and an angle (yaw, pitch, roll) within [-kMaxAngleDeg, kMaxAngleDeg]
/// ("path.txt:3: yaw_deg: '7200' is outside [-360, 360] deg"): a larger one is no pose this
/// project writes, and compared modulo 360 it would pass for a small error.
/// State vectors are in W: mm and degrees, R = Rz(yaw) Ry(pitch) Rx(roll) (state_vector.h).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/state_vector.h"

namespace hpt::path_store {

/// What a path records (as kPathOfG / kPathOfP of idl/teach.idl).
enum class PathOf {
  kG = 0,  ///< The TOB frame G.
  kP = 1,  ///< The driver tip P (X_W_P = X_W_G * X_G_P, eq. 9).
};

/// One recorded vector.
struct PathPoint {
  int index = 0;          ///< 0, 1, 2, ... in recording order.
  double time_s = 0.0;    ///< Seconds from the start of recording (the mean time of the frames used).
  StateVector w;          ///< The vector in W (mm, deg).
  int sources_seen = 0;   ///< Fewest sources seen among the frames used (0..3).
  int frames_used = 0;    ///< Frames combined into this vector.
};

/// A taught path.
struct Path {
  PathOf of = PathOf::kG;
  std::vector<PathPoint> points;
};

/// The largest magnitude of an angle a path file may hold, deg.
inline constexpr double kMaxAngleDeg = 360.0;

/// The CSV header line (without line end).
inline constexpr std::string_view kCsvHeader =
    "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used";

/// The plain text file contents of `path`.
std::string FormatPathText(const Path& path);
/// The CSV file contents of `path`.
std::string FormatPathCsv(const Path& path);

/// Parses plain text; `source` names the origin in errors.
Expected<Path> ParsePathText(std::string_view text, std::string_view source);
/// Parses CSV; `source` names the origin in errors.
Expected<Path> ParsePathCsv(std::string_view text, std::string_view source);

/// Writes the plain text file atomically.
Status WritePathText(const std::filesystem::path& file, const Path& path);
/// Writes the CSV file atomically.
Status WritePathCsv(const std::filesystem::path& file, const Path& path);
/// Reads a plain text file (of = kG unless set by the caller).
Expected<Path> ReadPathText(const std::filesystem::path& file);
/// Reads a CSV file (of = kG unless set by the caller).
Expected<Path> ReadPathCsv(const std::filesystem::path& file);

}  // namespace hpt::path_store
