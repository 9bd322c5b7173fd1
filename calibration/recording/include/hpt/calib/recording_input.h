#pragma once
/// @file
/// Calibration input from a recorded session (an MCAP file written by apps/record's
/// SessionRecorder): the board images of the grabber's topic and, for each image, the robot's
/// flange pose X_W_F at the image's instant, interpolated between the bracketing robot states.
///
/// Topics and types: images on `image_topic` as hpt::msg::ComplexImageVga or ComplexImageSxga
/// (mono8, row-major; the type is taken from the channel), robot states on `robot_topic` as
/// hpt::msg::RobotState (w_f: X_W_F as a state vector, mm and degrees, R = Rz Ry Rx).
///
/// Time alignment: by the samples' header stamps (ns; the image's exposure mid-point and the
/// robot state's STATUS reception, one host's monotonic clock in the project's setups) or, with
/// `use_log_time`, by the recorder's reception times. An image gets a pose only when robot states
/// lie on both sides of it, each within `max_robot_gap_ns`; translation is interpolated linearly
/// and rotation by slerp. Images without such states are passed with no pose (and counted).
///
/// Errors: the reader's (kNotFound / kIoError naming the file, kProtocolError with the offset),
/// kProtocolError naming the topic and log time for a payload that does not decode,
/// kInvalidArgument for an image whose width/height fields disagree with its type or whose
/// encoding is not mono8 (naming topic, seq and the values), kNotFound when the file has no
/// image on `image_topic` (naming the topics it has), kInvalidConfig for bad options.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::calib {

/// What to read from a recording.
struct RecordingInputOptions {
  std::string image_topic = "hpt/vision/complex_image_vga";  ///< The grabber's image topic.
  std::string robot_topic = "hpt/robot/state";               ///< msg::RobotState topic.
  int64_t max_robot_gap_ns = 20'000'000;  ///< Largest distance of a bracketing robot state, ns (> 0).
  bool use_log_time = false;  ///< Align by the recorder's reception times instead of header stamps.
  int stride = 1;             ///< Use every stride-th image (>= 1).
  int max_images = 0;         ///< Stop after this many images; 0: all.
  /// Checks the fields. Errors: kInvalidConfig naming the field and value.
  Status Validate() const;
};

/// One image of the recording.
struct RecordedImage {
  std::string name;             ///< "<topic>#<seq>" (the image header's sequence number).
  int64_t stamp_ns = 0;         ///< The time used for the alignment, ns.
  cv::Mat image;                ///< CV_8UC1, owns its pixels.
  std::optional<Pose> X_W_F;    ///< Flange pose at stamp_ns (mm), when robot states bracket it.
};

/// Counts of a pass over a recording.
struct RecordingScan {
  int images_seen = 0;        ///< Image messages on the topic (before the stride).
  int images_delivered = 0;   ///< Passed to the callback.
  int images_without_pose = 0;  ///< Delivered without a bracketing robot state.
  int robot_states = 0;       ///< Robot states read.
};

/// Calls `callback` for every stride-th image in log-time order; a callback error stops the pass
/// and is returned. `scan` (optional) receives the counts.
Status ForEachRecordedImage(const std::filesystem::path& recording, const RecordingInputOptions& options,
                            const std::function<Status(const RecordedImage&)>& callback,
                            RecordingScan* scan = nullptr);

/// Writes a session in the recorder's format through the recorder's own SessionRecorder (the
/// writer of apps/record): ComplexImageVga images and RobotState samples, CDR-encoded with their
/// embedded IDL schemas. For synthetic calibration sessions and tests. Not thread-safe.
class RecordingWriter {
 public:
  /// Creates `path` (zstd chunks). Errors: the recorder's (kInvalidConfig, the file's creation).
  static Expected<std::unique_ptr<RecordingWriter>> Create(const std::filesystem::path& path,
                                                           const RecordingInputOptions& topics);
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Queues a 640x480 CV_8UC1 image with header stamp `stamp_ns` and sequence `seq`, logged at
  /// `log_ns`. Errors: kInvalidArgument (size or type, with the values), kUnavailable (dropped).
  Status AddImage(int64_t stamp_ns, uint64_t seq, const cv::Mat& image, uint64_t log_ns);
  /// Queues a robot state with w_f = X_W_F (mm). Errors: kUnavailable (dropped).
  Status AddRobotState(int64_t stamp_ns, uint32_t cycle, const Pose& X_W_F, uint64_t log_ns);
  /// Writes everything and closes the file. Errors: the first write error.
  Status Close();

 private:
  struct Impl;
  explicit RecordingWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hpt::calib
