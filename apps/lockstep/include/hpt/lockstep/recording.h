#pragma once
/// @file
/// The lockstep harness on a recording: the vision chain (blob extractor, triangulator, TOB
/// tracker) and the path store's recorder run over the complex images and robot states of an
/// MCAP recording (hpt_record's files), in the order the recorder received them, as the live
/// client would have; the taught path is compared with the recorded truth (hpt/sim/truth) when
/// the recording has it, and with the path the live session taught (hpt/teach/path_point).
///
/// Inputs (topics of topics.h, found by their DDS type): ComplexImageVga (stamp = exposure
/// mid-point), RobotState (stamp = STATUS reception, w_f = X_W_F: the tracker's flange history),
/// ControllerSettings (record on/off, record_of and recording_delay_cycles, as the path store
/// obeys them live: switched off and on again is an operator_stop break), RobotState's limit flag
/// (a reach_limit break, as live), SimTruth (the true X_W_G and X_W_P at the image instants),
/// PathPoint and PathBreak (the live path, its segments and breaks). Frames: W world, F flange, C camera, G TOB, P driver tip; mm and deg.
///
/// Truth of a taught vector: the mean (path_store::PathFilter::kMean) of the last
/// recording_delay_cycles truth samples up to the stamp of the vector's last image, the rule of
/// the demo's report.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hpt/blob_extractor/blob_extractor_config.h"
#include "hpt/core/expected.h"
#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_errors.h"
#include "hpt/path_store/path_recorder.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::lockstep {

/// What the chain needs: the rig's calibration (twin.camera, twin.tob, twin.x_f_c_*, copied into
/// the triangulator and the tracker as in the live client) and the stages' settings.
struct RecordingRunConfig {
  psvs_grabber::TwinConfig twin;
  blob_extractor::BlobExtractorConfig blobs;
  triangulator::TriangulatorConfig triangulator;
  tob_tracker::TobTrackerConfig tracker;
  path_store::PathRecorderConfig recorder;  ///< overridden by recorded ControllerSettings
  /// Record every image from the first on, ignoring the recorded ControllerSettings.
  bool record_all = false;
};

/// Outcome of a run over a recording.
struct RecordingResult {
  path_store::Path path;                     ///< taught offline
  std::vector<TimeNs> point_stamps_ns;       ///< stamp of each vector's last image
  std::vector<StateVector> truth;            ///< truth of each vector (empty without SimTruth)
  std::optional<path_store::ErrorTable> taught_errors;  ///< taught vs truth
  path_store::Path live_path;                ///< the recorded hpt/teach/path_point vectors and path_break breaks
  std::optional<path_store::ErrorTable> live_errors;    ///< offline vs live, vector by index
  int images = 0;           ///< complex images processed
  int robot_states = 0;     ///< robot states fed to the tracker
  int truth_samples = 0;
  int frames_full = 0;      ///< images with the three sources
  int frames_position_only = 0;
  int frames_lost = 0;      ///< none usable, or no flange pose for the capture time
  int recorded_frames = 0;  ///< images offered to the path recorder
};

/// Runs the chain over `mcap_path`. Errors: the file's (open, damaged: the reader's message
/// names the byte offset), a payload that does not decode (names topic and log time), an invalid
/// config (kInvalidConfig naming the field), a recording without ComplexImageVga or RobotState
/// (kInvalidArgument naming the file).
Expected<RecordingResult> RunOnRecording(const std::string& mcap_path, const RecordingRunConfig& config);

/// The report of a run: counts, the error table against the truth and against the live path.
std::string FormatRecordingReport(const RecordingResult& result);

/// Writes taught.txt, taught.csv, truth.csv (when there is truth) and errors.txt into `dir`
/// (created), atomically. Errors: kIoError naming the file.
Status WriteRecordingOutputs(const RecordingResult& result, const std::string& dir);

}  // namespace hpt::lockstep
