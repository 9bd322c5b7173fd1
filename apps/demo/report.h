#pragma once
/// @file
/// The demo's analysis of a live session: the taught path against the truth, the played-back
/// tool path against the taught path, the loop's latencies and cycle times, and the files of the
/// output folder (tables, PNG plots, summary, metrics).
///
/// Truth of a taught vector. The path store combines the frames of one window of N robot cycles
/// (the recording delay) into one vector (path_recorder.h), its robust mean dropping outliers.
/// Its truth is the same combination of the true tip poses of the frames it kept (the path
/// point's kept_stamps_ns; the truth interpolated at each), mean position and chordal mean
/// rotation (CombinePoses, kMean). A point without them takes the frames_used full frames up to
/// the window's last image, the world's truth samples where the monitor missed the TOB states.
/// So the table measures the vision and recording error, not the averaging of a moving target.
///
/// Played back. The robot's tool path is X_W_T = X_W_F * X_F_T of every robot state from the
/// first set point on, as the polyline through consecutive states (poses interpolated along each
/// segment); each taught vector is paired with its nearest point (in position) on that path, and
/// the table gives played - taught; the deviation (RMS, max) is the distance. Not the nearest
/// state: states lie 1-2 mm apart, and a STATUS composed before the last CORRECTION landed repeats
/// the pose of the one before.
///
/// Latency (capture -> CORRECTION). A screw carries its image's capture time (the camera's
/// clock, put on the robot host's by the client); the ALTER adapter reports every CORRECTION it
/// hands to the line with the capture time of the screw it came from (msg::CorrectionReport).
/// Each latency runs from the STATUS that triggered the image (the latest robot state at most
/// 2 ms after the capture time, on the monitor's clock; the exposure follows it by the robot
/// state's delivery) to the image's TobState, screw, or first CORRECTION's hand-off, while
/// teaching.
/// The adapter waits, within the cycle's deadline, for the screw of the cycle's own image
/// (alter_adapter.h), so an image normally reaches the arm in the same cycle; the share of such
/// same-cycle answers is reported. The line then takes 9.90 ms more to carry it at 38 400 bps.
///
/// Breaks. The taught path's segments and breaks (path.h) are listed in the summary (the
/// segment count, the count per reason, then each break's reason, times and the distance the
/// gap spans) and counted in metrics.txt (segments, breaks, <reason>_breaks for every reason,
/// and the largest and median spacing of consecutive vectors inside one segment); the plots draw each segment's line apart, with a ring marker at both ends of a gap.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_errors.h"
#include "monitor.h"

namespace hpt::demo {

/// Percentiles of a sample set, ms.
struct Stats {
  std::size_t n = 0;
  double p50 = 0, p90 = 0, p99 = 0, max = 0, mean = 0;
};
Stats ComputeStats(std::vector<double> values_ms);

/// The position targets the error plots draw (the lockstep bounds on the trapezium, mm): mean
/// absolute error and largest error per axis.
inline constexpr double kTargetMaeMm = 0.1;
inline constexpr double kTargetMaxEMm = 0.5;

/// What a path of `of` records, in words: "driver tip P" or "TOB frame G".
std::string FrameName(path_store::PathOf of);

/// The analysis.
struct DemoReport {
  /// What the taught path records (the session's record_of): its vectors are compared with the
  /// truth of that same frame, X_W_G or X_W_P.
  path_store::PathOf of = path_store::PathOf::kP;
  std::size_t taught_points = 0;
  std::size_t points_with_three_sources = 0;
  path_store::ErrorTable taught_vs_truth;
  /// Taught vs true against each vector's reported covariance (when the vectors carry one).
  std::optional<path_store::ErrorOverSigma> error_over_sigma;
  bool have_truth = false;
  path_store::ErrorTable played_vs_taught;
  bool have_playback = false;
  double played_max_deviation_mm = 0;   ///< largest position distance played -> taught
  double played_rms_deviation_mm = 0;
  /// Playback's set points by move (path_player.h): welds, transits between segments, holds.
  std::size_t set_points_weld = 0, set_points_transit = 0, set_points_hold = 0;
  Stats capture_to_tob, capture_to_screw, capture_to_correction, robot_cycle, screw_period, adapter_wait;
  std::size_t screw_corrections = 0;       ///< images that reached a CORRECTION while teaching
  std::size_t same_cycle_corrections = 0;  ///< of them, answered in their own cycle
  /// CORRECTIONs in ALTER from the first to the last one that carried an image's screw while
  /// teaching (every cycle in which a screw was due, whether it came in time or not).
  std::size_t teach_cycles = 0;
  std::size_t teach_cycles_own_screw = 0;  ///< of them, carrying the screw of their own cycle's image
  double tracking_error_mean_mm = 0, tracking_error_max_mm = 0;  ///< |E_F| position while teaching
  std::size_t limit_cycles = 0;          ///< robot states flagged limit or error
  /// Taught vectors whose message and the truth of all their frames the monitor saw (the
  /// comparison needs 90 % of them), and why the others were left out.
  std::size_t vectors_with_truth = 0, vectors_without_message = 0, vectors_without_truth = 0;
  std::size_t truth_samples = 0;  ///< the world's truth samples the monitor saw
  /// A run of consecutive robot states flagged limit or error: its cycles, its time from the
  /// first robot state (s), its flags, and what the CORRECTION before it carried.
  struct LimitEpisode {
    std::uint32_t first_cycle = 0, last_cycle = 0;
    double start_s = 0, end_s = 0;
    bool limit = false, error = false;
    std::uint32_t correction_kind = 0;  ///< msg::kCorrection* of the last CORRECTION before it
  };
  std::vector<LimitEpisode> limit_episodes;
  std::size_t lost_states = 0, tob_states = 0;  ///< TOB states lost or without a world pose, all
  // Series for the plots (positions in W and angles of the recorded frame). `taught` and
  // `played` (the nearest point of the played path to each taught vector) are aligned, and
  // taught_arc_mm is the arc length of each along the taught path (mm, 0 at the first vector).
  // `truth` pairs with `taught_with_truth` (the taught vectors whose truth was observed), and
  // truth_arc_mm is their arc length along the taught path.
  std::vector<StateVector> taught, played, truth, taught_with_truth;
  /// The 1-sigma of x, y, z (mm) of each of taught_with_truth (path_store/uncertainty.h; 0:
  /// unknown): the error plot's +-2 sigma envelope.
  std::vector<Eigen::Vector3d> sigma_with_truth_mm;
  std::vector<double> taught_arc_mm, truth_arc_mm;
  /// The played-back tool path: every robot state from the first set point on (played_path.csv).
  struct PlayedState {
    TimeNs stamp_ns = 0;
    std::uint32_t cycle = 0;
    StateVector X_W_T;
  };
  std::vector<PlayedState> played_path;
  /// The taught path's breaks (path.h) and segments.
  std::vector<path_store::PathBreak> breaks;
  int segments = 0;
  /// Spacing of consecutive taught vectors within one segment, mm: the largest and the median
  /// (0 with fewer than two vectors in any segment).
  double max_segment_step_mm = 0, median_step_mm = 0;
  /// For each break: the distance between the vectors either side of it, mm (0 at the path's end).
  std::vector<double> break_gap_mm;
  /// The robot host's clock as the monitor measured it (remote - this host); empty without a reply.
  std::optional<ClockOffset> robot_clock;
};

/// Analyses a session. `taught` is the saved path, its `of` set to what the session recorded
/// (the file does not say); `delay_cycles` the recording delay N.
DemoReport Analyse(const MonitorData& data, const path_store::Path& taught, const Pose& X_F_T);

/// The error tables of errors.txt: the taught vectors against the truth of the frame they
/// record (captioned with its name), then the played-back tool path against the taught path.
std::string FormatErrorTables(const DemoReport& r);

/// Writes errors.txt, latency.txt, plot_y_vs_x.png, plot_z_vs_y.png, plot_angles.png,
/// plot_errors.png (taught - true and played - taught, x, y, z in mm against the arc length along
/// the taught path, with the targets kTargetMaeMm and kTargetMaxEMm drawn in; a panel only for
/// what the session has), played_path.csv (time from the first set point, s; robot cycle; X_W_T in mm, deg; with a
/// header) when there was a playback, metrics.txt (one "key value" per line) and summary.txt
/// into `out`; returns the summary text.
Expected<std::string> WriteReport(const std::filesystem::path& out, const DemoReport& r, const std::string& headline);

}  // namespace hpt::demo
