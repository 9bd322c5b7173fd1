#pragma once
/// @file
/// Lockstep mode (docs/architecture.md section 5): the algorithm classes of every stage (the twin renderer,
/// blob extractor, triangulator, TOB tracker, PBVS controller, ALTER controller core with the
/// PUMA 761 model, path recorder and player) driven in one process by a deterministic stepper on
/// simulated time, with modelled latencies. No threads, no DDS, no wall clock in the logic.
///
/// Timeline of robot cycle k (t_k = k * cycle_ms; W world, B robot base, X_W_F = X_W_B * X_B_F):
///  1. STATUS: the arm's flange pose X_B_F(t_k) (rounded to the ALTER STATUS resolution, 0.01 mm
///     and 0.001 deg, when quantise_status), stamped with its sampling instant t_k, reaches the
///     tracker's flange history status_arrival_ms later (the STATUS line time).
///  2. The newest image that the tracker took up by t_k (at its arrival on the host, mid-exposure
///     + exposure / 2 + transfer, or, with time alignment, at the next STATUS arrival when that
///     follows within status_wait_ms; older ones are dropped, as the live "latest wins") is
///     processed with the robot states that had reached the tracker then: blobs, triangulation
///     (eq. 4), tracker (eqs. 7-9; time alignment: the flange pose at the image's capture stamp,
///     interpolated, or extrapolated at most max_flange_extrapolation_ms; FlangeMode::kLatest:
///     the newest one, a zero-order hold), PBVS (V_F = K E_F) and the path recorder (one
///     vector every N cycles, filtered over the window's frames). The screw moves the arm in
///     cycle (k - 1) + correction_delay_cycles (so the default 1 applies it in this same cycle,
///     as ALTER does with a correction that arrives before its deadline).
///  3. CORRECTION: the cycle's screw as a tool-mode increment d = v T, r = w T (rounded to the
///     wire resolution), applied by the ALTER controller core with its per-cycle limits (100 mm/s,
///     60 deg/s), joint limits and singularity refusal; the arm moves from X(t_k) to X(t_{k+1})
///     during the cycle, linearly in position and by slerp in rotation.
///  4. Capture (camera_timing): triggered, an exposure starts trigger_delay_ms after the STATUS
///     arrives (t_k + status_arrival_ms), every frame_period_cycles cycles; free-running, one
///     exposure every 1 / frame_rate_hz from free_run_phase_ms on, whatever the cycle. The twin
///     renders the exposure with motion blur: the true TOB pose and the true flange pose
///     (interpolated inside the cycle, extrapolated at the cycle's velocity past its end) at each
///     sub-exposure instant, averaged. The image's stamp is its mid-exposure time plus the
///     camera's stamp error (Gaussian, seeded).
/// A refused correction (the operator's path leaves the robot's reach, a joint limit or a
/// singularity) stops the session: the arm holds where it is, the result says why and the path
/// ends in a reach_limit break (an `end` break when the script ran to its end). In the windows of
/// `tob_hidden_s` the twin renders none of the three sources (the operator's hand over the TOB):
/// the PBVS holds, and the recorder breaks the path (tob_lost) until the TOB is seen again.
///
/// After teaching, the recorded path is played back on the emulated arm (PathPlayer with the
/// torch X_F_T): one world-mode set-point correction per cycle; the tool pose reached at each
/// path point is the played-back path.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/blob_extractor/blob_extractor_config.h"
#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_errors.h"
#include "hpt/path_store/path_player.h"
#include "hpt/path_store/path_recorder.h"
#include "hpt/pbvs_controller/pbvs_config.h"
#include "hpt/psvs_grabber/camera_timing.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/puma_alter/alter_controller.h"
#include "hpt/sim_world/sim_world.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::lockstep {

/// Everything one lockstep session needs. The camera, TOB and hand-eye of the twin are copied
/// into the triangulator and the tracker (one calibration, the frame registry's rule).
struct LockstepConfig {
  std::string name = "stationary";           ///< experiment name, for captions and files
  sim_world::SimWorldConfig world;           ///< the operator and the script
  psvs_grabber::TwinConfig twin;             ///< camera, TOB, X_F_C, image formation
  blob_extractor::BlobExtractorConfig blobs;
  triangulator::TriangulatorConfig triangulator;  ///< camera and tob are overwritten from twin
  tob_tracker::TobTrackerConfig tracker;     ///< camera, tob and x_f_c are overwritten from twin
  pbvs_controller::PbvsConfig pbvs;
  puma_alter::ControllerConfig robot;        ///< initial_joints_deg is computed (see initial_offset)
  path_store::PathRecorderConfig recorder;
  path_store::PlaybackConfig playback;
  /// X_W_B: the robot base in W, mm, and its rotation vector, deg. The default puts the paper's
  /// world coordinates within the PUMA 761's reach with the camera above the TOB.
  Eigen::Vector3d base_in_world_mm{0.0, 650.0, 650.0};
  Eigen::Vector3d base_in_world_deg{0.0, 0.0, 0.0};
  /// The camera's timing (trigger, exposure with motion blur, transfer, stamp error).
  psvs_grabber::CameraTimingConfig camera_timing;
  /// STATUS arrival (the camera's trigger in CameraTrigger::kStatus) after the arm's sampling
  /// instant t_k, ms in [0, cycle_ms): the STATUS line time (16.15 ms at 38 400 bps).
  double status_arrival_ms = 16.15;
  /// With time alignment (tracker.flange_mode kInterpolate; kLatest is the zero-order hold of
  /// the newest robot state the tracker has when it takes the frame up), a frame that reaches the host at most this long before the next
  /// STATUS reaches the tracker waits for it (its flange pose is then interpolated rather than
  /// extrapolated), ms >= 0; 0: never wait.
  double status_wait_ms = 6.0;
  /// Triggered mode: one image every this many robot cycles, >= 1.
  int frame_period_cycles = 1;
  /// The screw of an image processed at cycle k drives the motion of cycle (k - 1) + this, >= 1.
  int correction_delay_cycles = 1;
  /// Round the STATUS pose and the corrections to the ALTER wire resolution.
  bool quantise_status = true;
  /// The flange starts at the converged pose composed with this offset (in F): the paper's
  /// "initial translation and rotation of PSVS to track the TOB", mm and rotation vector deg.
  Eigen::Vector3d initial_offset_mm{4.0, -3.0, 5.0};
  Eigen::Vector3d initial_offset_deg{1.0, -0.8, 0.5};
  /// Play the taught path back on the emulated arm after teaching.
  bool play_back = true;
  /// Windows [from, to) of session time, s (from the first cycle), in which the TOB's three
  /// sources are hidden from the camera; each finite with from < to.
  std::vector<Eigen::Vector2d> tob_hidden_s;

  /// Every invalid field at once (the nested configs' Validate too).
  Status Validate() const;
};

/// The preset of a named experiment: "stationary", "arc", "trapezium", or "csv" (with
/// `csv_file`, poses of G). `duration_scale` in (0, 1] shortens the stationary run and raises
/// the operator speed of the moving ones by 1/scale (the shapes stay whole). Errors:
/// kInvalidArgument for an unknown name.
Expected<LockstepConfig> ExperimentConfig(std::string_view name, double duration_scale = 1.0,
                                          const std::string& csv_file = {});

/// Another draw of everything random in `config`, from `seed` > 0: the image noise, the hand's
/// jitter and the camera's stamp error (their seeds), and where the scene sits in the rig
/// (sim_world::DrawScenePlacement: the arm's base and the desired point D), which a fixed run
/// keeps the same in every frame. Without the placement every seed of the stationary run would
/// share one draw of the flange poses' rounding and of the centroids' pixel-phase bias.
void DrawSeed(std::uint64_t seed, LockstepConfig* config);

/// The paper's published table of an experiment (Tables 1 and 2; Table 3's numbers are not in
/// the text), or nullopt.
std::optional<path_store::ErrorTable> PaperTable(std::string_view name);

/// One recorded vector with its truth.
struct TaughtSample {
  path_store::PathPoint point;  ///< as the path store recorded it
  StateVector truth;            ///< the true G (or P) at the point's time
};

/// Outcome of a lockstep session.
struct LockstepResult {
  bool completed = false;        ///< the operator's script ran to its end
  bool stopped_safely = false;   ///< the session stopped early with the arm holding
  std::string stop_reason;       ///< why it stopped early (empty when completed)
  path_store::Path path;         ///< the taught path (G or P)
  std::vector<StateVector> truth;      ///< the true path at the recorded instants
  std::vector<StateVector> played;     ///< the tool pose reached at each path point in playback
  std::vector<double> played_time_s;   ///< playback time of each played point
  std::optional<path_store::ErrorTable> taught_errors;  ///< taught vs truth
  /// taught vs truth against each vector's reported covariance
  std::optional<path_store::ErrorOverSigma> taught_error_over_sigma;
  std::optional<path_store::ErrorTable> played_errors;  ///< played back vs taught
  int cycles = 0;                ///< robot cycles of teaching
  int frames = 0;                ///< images processed
  int frames_full = 0;           ///< images with all three sources (full pose)
  int frames_position_only = 0;  ///< one or two sources
  int frames_lost = 0;           ///< none, or not identified
  int frames_dropped = 0;        ///< arrived but superseded by a newer frame before a STATUS
  int recorded_window_frames = 0;  ///< frames combined into the path's vectors
  int clamped_cycles = 0;        ///< corrections limited by ALTER
  int playback_cycles = 0;
  int playback_transit_cycles = 0;  ///< of them, transit moves between segments and the approach
  double max_tracking_error_mm = 0.0;  ///< largest |E_F| position part while moving
  /// Per frame: compute time from image to correction (blobs, triangulation, tracker, PBVS), ns
  /// of the wall clock (measurement only, never used by the logic).
  std::vector<std::int64_t> compute_ns;
  /// Per cycle (teaching): true flange pose and true G, for plots.
  std::vector<StateVector> flange_trace;
};

/// Runs one session. Errors: an invalid config (kInvalidConfig naming the field), an initial
/// pose out of the robot's reach (kOutOfRange). A session stopped by the robot is not an error:
/// see LockstepResult::stopped_safely.
Expected<LockstepResult> RunLockstep(const LockstepConfig& config);

/// Writes the session's files into `dir` (created): taught.txt (the paper's text lines),
/// taught.csv, truth.csv, played.csv, errors.txt (taught vs truth beside the paper's table, and
/// played vs taught), xy.png, zy.png and angles.png (Figures 7-9 style: taught, true and played
/// back). Errors: kIoError naming the file.
Status WriteOutputs(const LockstepConfig& config, const LockstepResult& result, const std::filesystem::path& dir);

/// The error-table text of a result: taught vs truth with the paper's table beside it (when
/// published) and the played-back deviation.
std::string FormatReport(const LockstepConfig& config, const LockstepResult& result);

}  // namespace hpt::lockstep
