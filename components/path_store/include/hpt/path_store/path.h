#pragma once
/// @file
/// A taught path and its two file formats (the paper's section 4, step 10: "store the vector").
///
/// Segments and breaks. A path is one or more segments of vectors taught without interruption;
/// every gap in the teaching (robot states lost, the TOB lost, the operator's stop, the arm at the
/// limit of its reach, the end of teaching) is recorded as a PathBreak with its reason and times, never as a silent hole. A
/// break lies before point `before_index`; the points after it belong to the next segment
/// (PathPoint::segment counts the breaks before the point). The recording's time origin
/// (`origin_ns`, the stamp of its first cycle on the monotonic clock of the host that stamped the
/// TOB states) lets a reader put the relative times on that clock.
///
/// Plain text (the paper's file, e.g. `TeachingBS.txt`): one vector per line,
///     x y z yaw pitch roll
/// six decimal numbers separated by one space, "%.6f" (1e-6 mm / deg resolution), '\n' line
/// ends. A path with breaks or an origin also carries '#' lines, which the paper's readers (and
/// numpy.loadtxt) skip as comments:
///     # origin_ns <integer ns>                  (first line, when the origin is known)
///     # break <reason> <start_time_s> <end_time_s>   (where the gap lies, between the vectors)
///     # cov <6 sigmas> <15 correlations>       (after a vector whose covariance is known: the
///                                               CSV's sd_* and rho_* columns, space separated)
/// reason one of link_lost, tob_lost, operator_stop, end, reach_limit; times "%.6f" s from the
/// origin. Reading accepts any run of spaces or tabs between fields, a trailing '\r', skips empty
/// lines and other '#' lines; a file without '#' lines (the old single-list file) is one segment.
/// Times, sources and frame counts of the vectors are unknown there (0).
///
/// CSV: a header line, then one row per vector, comma separated, no quoting:
///     index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used,segment,
///     sd_x_mm,sd_y_mm,sd_z_mm,sd_rx_deg,sd_ry_deg,sd_rz_deg,rho_x_y,...,rho_ry_rz
/// index an integer >= 0; time_s "%.6f" seconds from the origin; the six state components "%.6f";
/// sources_seen an integer in [0, 3]; frames_used an integer >= 0; segment an integer >= 0 (0, 1,
/// ... in order). The vector's covariance (PathPoint::cov, uncertainty.h) follows as the 1-sigma
/// of its position (mm, W's axes) and of its rotation error about W's x, y, z (deg), then the 15
/// correlation coefficients of those six, in the order of kCsvHeader ("%.7g"; sd >= 0, rho in
/// [-1, 1]); all zero: unknown. Breaks and the origin are '#' rows where they lie (pandas:
/// comment='#'):
///     #origin_ns,<integer ns>
///     #break,<reason>,<start_time_s>,<end_time_s>
/// The header without the covariance (kCsvHeaderV2) and the old one without `segment`
/// (kCsvHeaderV1, one segment, no '#' rows) still read, with unknown covariances.
///
/// Both are written atomically (WriteFileAtomically: a reader never sees half a file). Read
/// errors are kProtocolError naming the file, the line number, the field and the bad value
/// ("path.csv:12: z_mm: '1.2.3' is not a number"); a missing file is kNotFound. Every number must
/// be finite, and an angle (yaw, pitch, roll) within [-kMaxAngleDeg, kMaxAngleDeg]
/// ("path.txt:3: yaw_deg: '7200' is outside [-360, 360] deg"): a larger one is no pose this
/// project writes, and compared modulo 360 it would pass for a small error. A break names a known
/// reason, its end is not before its start ("path.txt:7: reason: 'lunch' is not one of ...").
/// State vectors are in W: mm and degrees, R = Rz(yaw) Ry(pitch) Rx(roll) (state_vector.h).

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/config.h"
#include "hpt/core/state_vector.h"
#include "hpt/core/time.h"
#include "hpt/path_store/uncertainty.h"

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
  int segment = 0;        ///< The segment it belongs to: the number of breaks before it.
  /// Covariance of the vector: [position mm; rotation error rad] in W (uncertainty.h); zero:
  /// unknown (a file without the columns, a frame without a covariance).
  Matrix6d cov = Matrix6d::Zero();
  /// Stamp of the last cycle of its window (the stamping host's monotonic clock, ns), as the
  /// recorder saw it; not in the files (0 when read from one).
  TimeNs last_cycle_ns = 0;
};

/// Why teaching stopped for a while (or for good).
enum class BreakReason {
  kLinkLost = 0,      ///< Robot states stopped arriving (the ALTER link or the adapter is down).
  kTobLost = 1,       ///< The TOB was not seen (no usable frame) for a while.
  kOperatorStop = 2,  ///< Recording was switched off ("Save Robot Path Positions" off).
  kEnd = 3,           ///< Teaching ended (the last break of a finished path).
  /// The arm could not follow: the controller reported its limit (a refused or clamped step:
  /// joint limits, reach, singularity) for several cycles in a row (kRobotLimitHit).
  kReachLimit = 4,
};
std::span<const EnumName<BreakReason>> EnumNames(BreakReason);
/// The reason's file name: "link_lost", "tob_lost", "operator_stop", "end", "reach_limit".
std::string_view BreakReasonName(BreakReason reason);

/// One gap in the teaching.
struct PathBreak {
  /// The break lies before this point (= the number of points recorded before it).
  int before_index = 0;
  BreakReason reason = BreakReason::kEnd;
  /// The last cycle recorded before the gap, s from the origin.
  double start_time_s = 0.0;
  /// The first cycle recorded after it, s from the origin; for a break that ends the path, the
  /// time it was closed (the session's end). >= start_time_s.
  double end_time_s = 0.0;
};

/// A taught path.
struct Path {
  PathOf of = PathOf::kG;
  std::vector<PathPoint> points;
  /// Every gap, in order of before_index (then time).
  std::vector<PathBreak> breaks;
  /// Stamp of the recording's first cycle, ns on the stamping host's monotonic clock; 0 unknown.
  TimeNs origin_ns = 0;
};

/// The number of segments: the breaks between points + 1 (0 for an empty path). A break after
/// the last point (the end) delimits no new segment. The recorder never writes a break before the
/// first point (there is no hole yet) nor two breaks at one place (one break spans the gap).
int SegmentCount(const Path& path);

/// Sets every point's `segment` from `breaks` (the number of breaks at or before its index).
void AssignSegments(Path* path);

/// The distances between consecutive vectors of one segment (positions, mm), in path order; a
/// break's gap is not among them.
std::vector<double> StepsWithinSegments(const Path& path);

/// The largest magnitude of an angle a path file may hold, deg.
inline constexpr double kMaxAngleDeg = 360.0;

/// The CSV header line (without line end).
inline constexpr std::string_view kCsvHeader =
    "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used,segment,"
    "sd_x_mm,sd_y_mm,sd_z_mm,sd_rx_deg,sd_ry_deg,sd_rz_deg,"
    "rho_x_y,rho_x_z,rho_x_rx,rho_x_ry,rho_x_rz,rho_y_z,rho_y_rx,rho_y_ry,rho_y_rz,"
    "rho_z_rx,rho_z_ry,rho_z_rz,rho_rx_ry,rho_rx_rz,rho_ry_rz";
/// The header before the covariance columns (still read: no covariance).
inline constexpr std::string_view kCsvHeaderV2 =
    "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg,sources_seen,frames_used,segment";
/// The header of the old single-segment CSV (still read).
inline constexpr std::string_view kCsvHeaderV1 =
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
