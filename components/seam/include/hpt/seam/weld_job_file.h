#pragma once
/// @file
/// The weld job file: a JSON document (RFC 8259) holding the weld jobs of a taught path's
/// segments, the breaks between them, the settings they were made with, and the files they came
/// from with their SHA-256 checksums. Its JSON Schema is schema/weld_job.schema.json (draft
/// 2020-12); the schema states the structure, ParseWeldJob also checks what a schema cannot (the
/// profile's limits, the order of the points, the indices).
///
/// Layout (every length mm, angle deg, time s, speed mm/s, frame W; a 3x3 covariance is its nine
/// entries row by row, mm^2):
///     {"format": "hpt_weld_job", "version": 1,
///      "source": {"path_file", "path_sha256", "of": "G" | "P"},
///      "calibration": [{"file", "sha256"}, ...],
///      "settings": {"tolerance_mm", "spacing_mm", "angle_window_mm", "keep_window_mm",
///                   "travel_speed_mm_s", "accel_mm_s2", "turn_speed_deg_s", "stop_turn_deg"},
///      "segments": [{"segment", "closed", "point_sigma_mm", "surface_normal", "length_mm",
///                    "duration_s", "smoothed_max_moved_mm",
///                    "primitives": [{"kind": "line" | "arc", "start_mm", "end_mm", "length_mm",
///                                    "length_sigma_mm", "first_point", "last_point",
///                                    "rms_deviation_mm", "max_deviation_mm",
///                                    arcs: "centre_mm", "normal", "radius_mm",
///                                    "radius_sigma_mm", "sweep_deg", "centre_cov_mm2"}],
///                    "corners": [{"before", "position_mm", "position_cov_mm2", "turn_deg"}],
///                    "points": [{"primitive", "s_mm", "position_mm", "position_cov_mm2",
///                                "tangent", "travel_deg", "work_deg", "twist_deg", "ypr_deg",
///                                "speed_mm_s", "time_s", "corner"}]}],
///      "breaks": [{"after_segment", "reason", "start_time_s", "end_time_s"}]}
/// `segment` is the taught segment's number (0, 1, ... as in the path file); `first_point` and
/// `last_point` index its taught points; `ypr_deg` is the torch R_W_T as the paper's yaw, pitch,
/// roll (R = Rz Ry Rx); a break's `reason` is one of link_lost, tob_lost, operator_stop, end,
/// reach_limit and lies after the job segment `after_segment` (an index into `segments`).
///
/// Errors of ParseWeldJob are kProtocolError naming the source, the line and the field by its
/// path in the document: "job.json:41: segments[0].points[3].speed_mm_s: 12.5 is above the
/// travel speed 10"; a malformed JSON text names line and column.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/seam/weld_job.h"

namespace hpt::seam {

/// A file a job was made with, and its checksum.
struct JobFile {
  std::string file;    ///< as given on the command line
  std::string sha256;  ///< 64 lowercase hex digits
};

/// The job of one taught segment.
struct JobSegment {
  int segment = 0;  ///< the taught segment's number in the path file
  WeldJob job;
};

/// A break between two job segments (the path file's break).
struct JobBreak {
  int after_segment = 0;   ///< index into WeldJobFile::segments
  std::string reason;      ///< link_lost, tob_lost, operator_stop, end, reach_limit
  double start_time_s = 0.0;
  double end_time_s = 0.0;
};

/// A weld job file's contents.
struct WeldJobFile {
  JobFile source;                    ///< the taught path file
  std::string of = "P";              ///< the taught frame: "G" or "P"
  std::vector<JobFile> calibration;  ///< the calibration files used
  double tolerance_mm = 0.3;         ///< the seam fit's tolerance (SeamConfig::tolerance_mm)
  WeldJobConfig config;              ///< the job's settings (surface_normal is per segment)
  std::vector<JobSegment> segments;
  std::vector<JobBreak> breaks;
};

/// The file's JSON text (one point per line). Every number must be finite (the builders make
/// only finite values; a non-finite one aborts).
std::string FormatWeldJob(const WeldJobFile& job);

/// Parses and checks a weld job file's text; `source` names it in errors (see the file comment).
/// Checked beyond the schema: the speeds within [0, travel speed], the acceleration between
/// points within accel_mm_s2, s_mm and time_s never decreasing, primitive, corner and break
/// indices in range, the covariances symmetric with a non-negative diagonal.
Expected<WeldJobFile> ParseWeldJob(std::string_view text, std::string_view source);

/// Writes the file atomically.
Status WriteWeldJob(const std::filesystem::path& file, const WeldJobFile& job);
/// Reads and checks a file (kNotFound for a missing one).
Expected<WeldJobFile> ReadWeldJob(const std::filesystem::path& file);

/// The SHA-256 of a file's bytes as 64 lowercase hex digits (OpenSSL's libcrypto). kNotFound
/// for a file that cannot be opened.
Expected<std::string> Sha256OfFile(const std::filesystem::path& file);

}  // namespace hpt::seam
