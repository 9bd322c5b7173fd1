#pragma once
/// @file
/// Recorded and live image sources for the grabber: a folder of images, a video file and a
/// V4L2 camera (a GigE Vision camera: gige_vision_source.h), plus the validity check every
/// complex image passes before it is published.
/// OpenCV exceptions are caught here and become errors that name the file or device.

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt::psvs_grabber {

/// One captured complex image.
struct Frame {
  cv::Mat image;             ///< mono8 (CV_8UC1)
  TimeNs stamp_ns = 0;       ///< capture time: source-relative for files (index / rate, or the
                             ///< video's position), CLOCK_MONOTONIC for a camera
  std::int64_t index = 0;    ///< 0-based frame number in this source
  std::string origin;        ///< file name or device path, for messages
  // Set by a camera that stamps its own frames (GigeVisionSource); 0 elsewhere.
  TimeNs device_stamp_ns = 0;        ///< the device's own timestamp, ns of the device clock
  TimeNs received_ns = 0;            ///< CLOCK_MONOTONIC when the frame's first packet arrived
  std::uint64_t device_frame_id = 0; ///< the device's frame (block) id
  double exposure_us = 0.0;          ///< exposure time the camera reports, us
};

/// A sequence of frames.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// The next frame; nullopt at the end of a file source; an error when a frame cannot be read
  /// or decoded (naming the file / device and the frame).
  virtual Expected<std::optional<Frame>> Next() = 0;
  /// "image folder /data/run1 (240 files)", for logs.
  virtual std::string Describe() const = 0;
};

/// The complex image check: non-empty, 8-bit single channel, `width` x `height` px.
/// kInvalidArgument naming `what` (a file or device) and the wrong property and value.
Status CheckComplexImage(const cv::Mat& image, int width, int height, std::string_view what);

/// The same check on raw message fields: `encoding` must be `mono8_code` and `data_bytes` must
/// equal width * height.
Status CheckImageFields(std::uint32_t width, std::uint32_t height, std::uint32_t encoding, std::size_t data_bytes,
                        int expected_width, int expected_height, std::uint32_t mono8_code, std::string_view what);

/// The PNG / JPEG / BMP / TIFF / PGM files of `folder`, sorted by file name; frames are read as
/// they are (8-bit grey; an 8-bit colour file is converted to grey; anything else is an error).
/// Stamps are index / `frame_rate_hz`. Errors: kNotFound (no folder), kInvalidArgument (not a
/// folder, or no image files in it).
Expected<std::unique_ptr<FrameSource>> OpenImageFolder(const std::filesystem::path& folder, double frame_rate_hz);

/// A video file through cv::VideoCapture (FFmpeg back end); colour frames are converted to
/// grey; stamps from the video position (CAP_PROP_POS_MSEC). Errors: kNotFound, kIoError
/// (cannot be opened as video).
Expected<std::unique_ptr<FrameSource>> OpenVideoFile(const std::filesystem::path& path);

/// A V4L2 camera by device path ("/dev/video0"), asking for `width` x `height` grey frames.
/// Before OpenCV is involved the device is checked with the V4L2 API: kNotFound (no such
/// path), kInvalidArgument (not a character device, or not a V4L2 video capture device:
/// VIDIOC_QUERYCAP fails or lacks V4L2_CAP_VIDEO_CAPTURE), kPermissionDenied, kIoError (OpenCV
/// cannot open or configure it). Every message names the path.
Expected<std::unique_ptr<FrameSource>> OpenV4l2Camera(const std::string& device_path, int width, int height);

}  // namespace hpt::psvs_grabber
