#pragma once
/// @file
/// A GenICam / GigE Vision camera as a frame source, through Aravis (libaravis 0.8), the camera
/// an integrator buys for the PSVS (docs/architecture.md section 10, "A camera's own clock").
///
/// The camera is opened at a unicast address (`address`, no discovery broadcast) or found by
/// GVCP discovery (on every interface) by `device_id`, or the first one found. It is set to
/// Mono8 at `width_px` x `height_px`, exposure `exposure_us`, and free-running at
/// `frame_rate_hz`, software-triggered (SoftwareTrigger) or triggered by a line. Frames are
/// received with the plain socket method (the packet-socket method receives nothing on
/// 127.0.0.1) and an automatic socket buffer (the payload size), with packet resend requests.
///
/// Stamps: each frame's device timestamp is mapped onto this host's CLOCK_MONOTONIC by a
/// DeviceClockMapper fed with (device stamp, reception time of the frame's leader packet);
/// Frame::stamp_ns = that mapping + `stamp_offset_us`. The reception time is Aravis's system
/// timestamp (CLOCK_REALTIME when the leader packet was processed) moved onto CLOCK_MONOTONIC with
/// the two clocks' offset read when the frame is taken.
///
/// A camera that vanishes (no frame within `frame_timeout_ms` and its control register no longer
/// answers, or another host took control of it) makes Next() return kUnavailable naming the
/// camera and the reason; later calls try to open it again every `reconnect_interval_ms`
/// (kUnavailable naming the attempt while it stays away) and deliver frames once it is back. A
/// GVCP exchange with a vanished camera takes Aravis's retries (about 3 s) before it fails.
///
/// Built without Aravis (libaravis-dev absent at configure time) OpenGigeVisionCamera returns
/// kUnavailable saying so; the config and its validation are always built.

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/psvs_grabber/device_clock.h"
#include "hpt/psvs_grabber/frame_source.h"

namespace hpt::psvs_grabber {

/// What starts an exposure.
enum class GigeTrigger {
  kFreeRunning,  ///< the camera's own frame rate (TriggerMode Off)
  kSoftware,     ///< one frame per SoftwareTrigger() call (TriggerSource Software)
  kLine,         ///< one frame per edge on `trigger_line` (TriggerSource Line0, Line1, ...)
};
std::span<const EnumName<GigeTrigger>> EnumNames(GigeTrigger);

/// The camera's settings.
struct GigeVisionConfig {
  /// The camera's IPv4 address (dotted quad): opened directly, nothing broadcast. Empty: found by
  /// GVCP discovery (broadcast on every interface) by `device_id`, or the first camera found.
  std::string address = "127.0.0.1";
  /// The host interface address facing the camera. Empty: the one the routing table uses for
  /// `address` (a connected UDP socket's local address; nothing is sent).
  std::string interface_address;
  /// Which camera: its serial number, its DeviceID, or Aravis's "<vendor>-<model>-<serial>".
  /// With `address` set it is checked against the camera found there; empty: any.
  std::string device_id;
  int width_px = 640;    ///< region of interest, px, [1, 16384]
  int height_px = 480;   ///< px, [1, 16384]
  int offset_x_px = 0;   ///< px, [0, 16384]
  int offset_y_px = 0;   ///< px, [0, 16384]
  GigeTrigger trigger = GigeTrigger::kSoftware;  ///< free_running | software | line
  std::string trigger_line = "Line0";  ///< the TriggerSource of trigger: line (non-empty)
  /// Exposure time, us, (0, 1e7]; checked against the camera's range when opened.
  double exposure_us = 2000.0;
  /// Frame rate, Hz, (0, 1000]: the rate when free-running; the camera's limit otherwise.
  /// Checked against the camera's range when opened.
  double frame_rate_hz = 35.7;
  /// Added to every mapped stamp, us, [-1e6, 1e6]: the rig's calibrated latency between the
  /// device's stamp and the instant the image stands for (e.g. + exposure / 2 for mid-exposure
  /// on a camera that stamps the start of exposure).
  double stamp_offset_us = 0.0;
  bool packet_resend = true;   ///< ask the camera to resend missing packets
  int n_buffers = 8;           ///< frame buffers queued for the receive thread, [2, 256]
  int frame_timeout_ms = 1000; ///< Next() waits this long for a frame, ms, [10, 60000]
  int reconnect_interval_ms = 500;  ///< between attempts to open a vanished camera, ms, [10, 60000]
  DeviceClockConfig clock;     ///< the device-to-host clock mapping

  template <typename A>
  void Serialize(A* a) {
    a->Visit("address", &address);
    a->Visit("interface_address", &interface_address);
    a->Visit("device_id", &device_id);
    a->Visit("width_px", &width_px);
    a->Visit("height_px", &height_px);
    a->Visit("offset_x_px", &offset_x_px);
    a->Visit("offset_y_px", &offset_y_px);
    a->Visit("trigger", &trigger);
    a->Visit("trigger_line", &trigger_line);
    a->Visit("exposure_us", &exposure_us);
    a->Visit("frame_rate_hz", &frame_rate_hz);
    a->Visit("stamp_offset_us", &stamp_offset_us);
    a->Visit("packet_resend", &packet_resend);
    a->Visit("n_buffers", &n_buffers);
    a->Visit("frame_timeout_ms", &frame_timeout_ms);
    a->Visit("reconnect_interval_ms", &reconnect_interval_ms);
    a->Visit("clock", &clock);
  }
  /// kInvalidConfig listing every bad field with its value (addresses must be dotted IPv4).
  Status Validate() const;
};

/// Counters since the source was opened, summed over reconnections. The Aravis stream's own
/// statistics (n_completed_buffers, n_failures, ...) are named after them.
struct GigeVisionStats {
  std::uint64_t frames = 0;            ///< frames delivered by Next()
  std::uint64_t completed_buffers = 0; ///< n_completed_buffers
  std::uint64_t failures = 0;          ///< n_failures: buffers that ended incomplete
  std::uint64_t underruns = 0;         ///< n_underruns: a frame arrived with no buffer queued
  std::uint64_t aravis_timeouts = 0;   ///< n_timeouts: frames given up waiting for packets
  std::uint64_t missing_frames = 0;    ///< n_missing_frames: frame ids skipped by the camera
  std::uint64_t received_packets = 0;  ///< n_received_packets
  std::uint64_t missing_packets = 0;   ///< n_missing_packets
  std::uint64_t resend_requests = 0;   ///< n_resend_requests
  std::uint64_t resent_packets = 0;    ///< n_resent_packets
  std::uint64_t incomplete_frames = 0; ///< buffers Next() received with a status other than success
  std::uint64_t frame_id_gaps = 0;     ///< frames missing between consecutive delivered frame ids
  std::uint64_t lost_frames = 0;       ///< incomplete_frames + frame_id_gaps: frames not delivered
  std::uint64_t wait_timeouts = 0;     ///< Next() calls that ended with kTimeout (camera alive)
  /// trigger: software: frames taken and dropped when the camera is opened (Aravis sizes the
  /// socket buffer at a frame's first packet, so the first frame meets the system's default
  /// buffer; it is in `failures` when it was incomplete).
  std::uint64_t warmup_frames = 0;
  std::uint64_t vanished = 0;          ///< times the camera was found gone
  std::uint64_t reconnects = 0;        ///< times it was opened again
  std::uint64_t clock_steps = 0;       ///< DeviceClockMapper::steps()
};

/// A GigE Vision camera. Next() is for one thread; SoftwareTrigger() and stats() may be called
/// from others.
class GigeVisionSource : public FrameSource {
 public:
  /// Next frame: the image (mono8, copied out of Aravis's buffer), stamp_ns (mapped, see the
  /// file comment), device_stamp_ns, received_ns, device_frame_id, exposure_us. Errors:
  /// kTimeout (no frame within frame_timeout_ms, the camera still answering: in software or
  /// line trigger mode, nothing triggered it), kUnavailable (the camera vanished, or is still
  /// away: a reconnect was tried), kInvalidArgument (a frame that is not Mono8 of the
  /// configured size). Never nullopt: a camera has no end.
  Expected<std::optional<Frame>> Next() override = 0;
  /// Triggers one exposure (trigger: software): one GVCP write, a round trip to the camera (to
  /// a camera that stopped answering, Aravis's retries: about 3 s before kIoError; while a
  /// reconnect is being tried, kUnavailable at once). kInvalidArgument in another trigger mode,
  /// kUnavailable while the camera is away, kIoError when the camera refuses.
  virtual Status SoftwareTrigger() = 0;
  virtual GigeVisionStats stats() const = 0;
  /// Whether the camera is open (false between a vanish and the reconnect).
  virtual bool connected() const = 0;
};

/// Whether this build has Aravis.
bool GigeVisionSupported();

/// Opens the camera and starts acquisition. `config` is validated first (kInvalidConfig). Errors
/// name the camera (address or id) and, for a setting the camera refuses or cannot take, the
/// config field, the value and the camera's range: kNotFound (nothing answers at the address, no
/// camera of that id), kInvalidArgument (a setting out of the camera's range, no Mono8, an
/// unknown trigger line), kIoError (the camera refused a setting or the stream),
/// kUnavailable (built without Aravis).
Expected<std::unique_ptr<GigeVisionSource>> OpenGigeVisionCamera(const GigeVisionConfig& config);

}  // namespace hpt::psvs_grabber
