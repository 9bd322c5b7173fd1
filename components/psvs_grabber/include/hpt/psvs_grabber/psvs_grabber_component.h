#pragma once
/// @file
/// The grabber's DDS shell: publishes complex images from the twin, from a frame source, or
/// from a GigE Vision camera (source: gige).
///
/// @system
///   input:  trigger call: none on DDS; the owner calls PublishSynthetic / PublishFrame once
///           per capture (the app's executor or a lockstep stepper decides the rate).
///           source gige: the camera's frames, read on the component's own thread and
///           published while active (stamp = the camera's timestamp mapped onto this host's
///           CLOCK_MONOTONIC, exposure_us = the camera's); the camera's trigger mode is the
///           `gige` config's, TriggerCamera() fires a software trigger.
///           trigger sim_truth: msg::SimTruth on topics::kSimTruth, one exposure of the twin per
///           sample (the simulated world triggers the camera at each robot cycle), rendered
///           from X_W_G = w_g and X_W_F = w_f at that instant, stamp = the truth's stamp
///   output: msg::ComplexImageVga on topics::kComplexImageVga (640x480 configs) or
///           msg::ComplexImageSxga on topics::kComplexImageSxga (1280x1024 configs), written
///           into a loaned sample when the writer offers loans (zero-copy with data sharing),
///           else copied; header stamp_ns = capture time, seq from 0, source_id from the config
/// @endsystem
/// With trigger sim_truth rendering runs on the component's own thread (latest truth wins, none
/// queued) so that a slow frame never blocks the middleware's threads; after each frame the
/// thread prepares the next one's noise and background (ComplexImageTwin::PrepareNextFrame), so
/// an exposure renders only the windows around the discs. Truths arriving while not active are
/// dropped.
/// Camera timing (`timing`, docs/architecture.md section 3) with trigger sim_truth: each truth
/// sample is a STATUS arrival. Triggered (`timing.trigger` status), the exposure starts
/// trigger_delay_ms after the truth's stamp; free-running, every 1 / frame_rate_hz on the
/// thread's own clock. The poses over the exposure continue the motion of the two newest truth
/// samples at constant velocity (X_W_G and X_W_F each, by their stamps); the image is rendered
/// with motion blur (ComplexImageTwin::RenderExposure) once the exposure has ended and published
/// when the transfer time has passed, stamped with its mid-exposure time plus the stamp error.
/// `timing_enabled` false keeps the instantaneous exposure at the truth's stamp.
/// Nothing is published before the first call. Images of another size or encoding are refused
/// with an error naming the origin and the wrong property.

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/vision.h"
#include "hpt/psvs_grabber/camera_timing.h"
#include "hpt/psvs_grabber/complex_image_twin.h"
#include "hpt/psvs_grabber/gige_vision_source.h"

namespace hpt::psvs_grabber {

/// What triggers an exposure.
enum class GrabberTrigger {
  kCall,      ///< the owner's PublishSynthetic / PublishFrame calls
  kSimTruth,  ///< each msg::SimTruth sample: the twin rendered at the truth's poses
};
std::span<const EnumName<GrabberTrigger>> EnumNames(GrabberTrigger);

/// Where the images come from.
enum class GrabberSource {
  kTwin,  ///< the complex-image twin (PublishSynthetic, trigger sim_truth) or PublishFrame calls
  kGige,  ///< a GigE Vision camera through Aravis (`gige`); config names: gige, aravis
};
std::span<const EnumName<GrabberSource>> EnumNames(GrabberSource);

/// The component's config.
struct PsvsGrabberComponentConfig {
  TwinConfig twin;            ///< the synthetic camera (its image size picks the topic)
  GrabberTrigger trigger = GrabberTrigger::kCall;  ///< call | sim_truth
  GrabberSource source = GrabberSource::kTwin;     ///< twin | gige (or aravis)
  /// The camera of source gige; its width_px x height_px must be twin.camera's image size.
  GigeVisionConfig gige;
  std::uint32_t source_id = 0;  ///< camera id written into every header
  std::string topic_suffix;   ///< appended to every topic name (test isolation); usually empty
  bool timing_enabled = false;  ///< apply `timing` to trigger sim_truth exposures
  CameraTimingConfig timing;    ///< the camera's timing (trigger sim_truth only)

  template <typename A>
  void Serialize(A* a) {
    a->Visit("twin", &twin);
    a->Visit("timing_enabled", &timing_enabled);
    a->Visit("timing", &timing);
    a->Visit("trigger", &trigger);
    a->Visit("source", &source);
    a->Visit("gige", &gige);
    a->Visit("source_id", &source_id);
    a->Visit("topic_suffix", &topic_suffix);
  }
  /// Also requires 640x480 or 1280x1024 (the wire types' sizes); with source gige, a valid
  /// `gige` of that size and trigger call.
  Status Validate() const;
};

/// Publishes complex images.
class PsvsGrabberComponent final : public framework::Component {
 public:
  static Expected<std::unique_ptr<PsvsGrabberComponent>> Create(const PsvsGrabberComponentConfig& config,
                                                                std::shared_ptr<framework::Participant> participant);
  ~PsvsGrabberComponent() override;
  std::string name() const override { return "psvs_grabber"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

  /// Renders the TOB at X_W_G seen from the flange pose X_W_F (both at `stamp_ns`) and
  /// publishes it. `truth` (optional) receives the renderer's ground truth. kUnavailable when
  /// not active.
  Status PublishSynthetic(const Pose& X_W_G, const Pose& X_W_F, TimeNs stamp_ns, TwinTruth* truth = nullptr);
  /// As PublishSynthetic with the TOB pose in the camera frame.
  Status PublishSyntheticInCamera(const Pose& X_C_G, TimeNs stamp_ns, TwinTruth* truth = nullptr);
  /// Publishes a captured frame (from a FrameSource), after the complex image check.
  /// `exposure_us` goes into the message (0: unknown).
  Status PublishFrame(const cv::Mat& mono8, TimeNs stamp_ns, const std::string& origin, std::uint32_t exposure_us = 0);
  /// source gige: one software trigger of the camera (GigeVisionSource::SoftwareTrigger);
  /// kUnavailable before Configure or with source twin.
  Status TriggerCamera();
  /// source gige: the camera's counters; nullopt before Configure or with source twin.
  std::optional<GigeVisionStats> camera_stats() const;
  /// source gige: the last error the camera's reader met (a vanish, a reconnect attempt, a
  /// timeout), empty if none; counted in `camera_errors()`.
  std::string last_camera_error() const;
  std::uint64_t camera_errors() const { return camera_errors_.load(); }
  /// Images published so far; those sent through a loan. Failed sim_truth exposures (not active,
  /// no writer) are counted in `failed()`.
  std::uint64_t published() const { return published_.load(); }
  std::uint64_t loaned() const { return loaned_.load(); }
  std::uint64_t failed() const { return failed_.load(); }
  ComplexImageTwin& twin() { return *twin_; }

 private:
  PsvsGrabberComponent(const PsvsGrabberComponentConfig& config, std::shared_ptr<framework::Participant> p,
                       std::unique_ptr<ComplexImageTwin> twin)
      : config_(config), participant_(std::move(p)), twin_(std::move(twin)) {}
  template <typename Msg, typename Fill>
  Status PublishWith(framework::Publisher<Msg>* pub, TimeNs stamp_ns, std::uint32_t exposure_us, Fill&& fill);
  template <typename Fill>
  Status Publish(TimeNs stamp_ns, std::uint32_t exposure_us, Fill&& fill);
  void OnTruth(const msg::SimTruth& t);
  void RenderLoop();
  void TimedRenderLoop();
  // The timed exposure with its mid-exposure at `mid_ns` from the two newest truths.
  void ExposeTimed(TimeNs mid_ns);
  void StopRenderThread();
  void CaptureLoop();
  void StopCaptureThread();

  PsvsGrabberComponentConfig config_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<ComplexImageTwin> twin_;
  std::unique_ptr<framework::Publisher<msg::ComplexImageVga>> vga_;
  std::unique_ptr<framework::Publisher<msg::ComplexImageSxga>> sxga_;
  std::unique_ptr<framework::Subscriber<msg::SimTruth>> truth_sub_;
  std::unique_ptr<msg::ComplexImageVga> vga_copy_;    // used when no loan is offered
  std::unique_ptr<msg::ComplexImageSxga> sxga_copy_;
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> loaned_{0};
  std::atomic<std::uint64_t> failed_{0};
  std::mutex mutex_;
  std::uint64_t seq_ = 0;
  // trigger sim_truth: the render thread and its one-slot mailbox.
  std::mutex truth_mutex_;
  std::condition_variable truth_cv_;
  std::optional<msg::SimTruth> pending_truth_;
  bool stop_ = false;
  std::thread render_thread_;
  // source gige: the camera and its reader thread.
  std::unique_ptr<GigeVisionSource> camera_;
  std::thread capture_thread_;
  std::atomic<bool> capture_stop_{false};
  std::atomic<std::uint64_t> camera_errors_{0};
  mutable std::mutex camera_error_mutex_;
  std::string last_camera_error_;
  // Timed exposures: the two newest truths (guarded by truth_mutex_), sub-exposure scratch.
  struct TruthPoses {
    TimeNs stamp_ns = 0;
    Pose X_W_G = Pose::Identity();
    Pose X_W_F = Pose::Identity();
  };
  std::optional<TruthPoses> prev_truth_, last_truth_;
  std::uint64_t truths_seen_ = 0;  // guarded by truth_mutex_
  std::vector<Pose> sub_poses_;
  std::vector<TimeNs> sub_offsets_;
  std::mt19937_64 stamp_rng_{7};
};

}  // namespace hpt::psvs_grabber
