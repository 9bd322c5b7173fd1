#include "hpt/psvs_grabber/psvs_grabber_component.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <utility>

#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/psvs_grabber/frame_source.h"

namespace hpt::psvs_grabber {

std::span<const EnumName<GrabberTrigger>> EnumNames(GrabberTrigger) {
  static constexpr EnumName<GrabberTrigger> kNames[] = {{GrabberTrigger::kCall, "call"},
                                                        {GrabberTrigger::kSimTruth, "sim_truth"}};
  return kNames;
}

std::span<const EnumName<GrabberSource>> EnumNames(GrabberSource) {
  static constexpr EnumName<GrabberSource> kNames[] = {
      {GrabberSource::kTwin, "twin"}, {GrabberSource::kGige, "gige"}, {GrabberSource::kGige, "aravis"}};
  return kNames;
}

Status PsvsGrabberComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("twin", twin.Validate());
  p.Merge("timing", timing.Validate());
  const int w = twin.camera.image_width_px, h = twin.camera.image_height_px;
  p.Check((w == 640 && h == 480) || (w == 1280 && h == 1024), "twin.camera.image_width_px",
          ValueToString(w) + "x" + ValueToString(h) + " is neither 640x480 nor 1280x1024");
  if (source == GrabberSource::kGige) {
    p.Merge("gige", gige.Validate());
    p.Check(gige.width_px == w && gige.height_px == h, "gige.width_px",
            ValueToString(gige.width_px) + "x" + ValueToString(gige.height_px) +
                " differs from the camera model's image size twin.camera " + ValueToString(w) + "x" + ValueToString(h));
    p.Check(trigger == GrabberTrigger::kCall, "trigger",
            "sim_truth renders the twin; source gige takes the camera's frames (trigger: call, and gige.trigger)");
  }
  return p.ToStatus("PSVS grabber component config");
}

Expected<std::unique_ptr<PsvsGrabberComponent>> PsvsGrabberComponent::Create(
    const PsvsGrabberComponentConfig& config, std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "psvs_grabber: no participant");
  HPT_ASSIGN_OR_RETURN(auto twin, ComplexImageTwin::Create(config.twin));
  return std::unique_ptr<PsvsGrabberComponent>(new PsvsGrabberComponent(config, std::move(participant), std::move(twin)));
}

PsvsGrabberComponent::~PsvsGrabberComponent() { Shutdown(); }

Status PsvsGrabberComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  if (twin_->width() == 1280) {
    HPT_TRY(open.Writer(framework::topics::kComplexImageSxga, &sxga_));
    sxga_copy_ = std::make_unique<msg::ComplexImageSxga>();
  } else {
    HPT_TRY(open.Writer(framework::topics::kComplexImageVga, &vga_));
    vga_copy_ = std::make_unique<msg::ComplexImageVga>();
  }
  if (config_.source == GrabberSource::kGige && !camera_) {
    HPT_ASSIGN_OR_RETURN(camera_, OpenGigeVisionCamera(config_.gige));
    capture_stop_ = false;
    capture_thread_ = std::thread([this] { CaptureLoop(); });
  }
  if (config_.trigger == GrabberTrigger::kSimTruth && !render_thread_.joinable()) {
    twin_->PrepareNextFrame();
    {
      std::lock_guard<std::mutex> lock(truth_mutex_);
      stop_ = false;
    }
    render_thread_ = config_.timing_enabled ? std::thread([this] { TimedRenderLoop(); })
                                            : std::thread([this] { RenderLoop(); });
    HPT_TRY(open.Reader(framework::topics::kSimTruth, &truth_sub_, this, &PsvsGrabberComponent::OnTruth));
  }
  return Ok();
}

void PsvsGrabberComponent::OnTruth(const msg::SimTruth& t) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(truth_mutex_);
  if (config_.timing_enabled) {
    const TruthPoses p{static_cast<TimeNs>(t.header().stamp_ns()), framework::PoseFromMsg(t.w_g()),
                       framework::PoseFromMsg(t.w_f())};
    if (last_truth_ && p.stamp_ns <= last_truth_->stamp_ns) return;  // out of order
    prev_truth_ = last_truth_;
    last_truth_ = p;
    ++truths_seen_;
  } else {
    pending_truth_ = t;  // the latest wins
  }
  truth_cv_.notify_one();
}

namespace {
void SleepUntil(TimeNs t_ns) {
  const TimeNs d = t_ns - MonotonicNowNs();
  if (d > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(d));
}

// Two truths further apart than this give no velocity: the newest poses are held.
constexpr TimeNs kMaxVelocityBaseNs = 100'000'000;
}  // namespace

void PsvsGrabberComponent::TimedRenderLoop() {
  const CameraTimingConfig& tc = config_.timing;
  sub_offsets_ = SubExposureOffsetsNs(tc);
  sub_poses_.resize(sub_offsets_.size());
  stamp_rng_.seed(tc.seed);
  const bool free_run = tc.trigger == CameraTrigger::kFreeRun;
  const TimeNs half_exposure_ns = SecondsToNs(0.5 * tc.exposure_ms * 1e-3);
  const TimeNs period_ns = tc.FramePeriodNs();
  std::uint64_t handled = 0;
  std::optional<TimeNs> next_mid_ns;
  while (true) {
    TimeNs mid_ns = 0;
    {
      std::unique_lock<std::mutex> lock(truth_mutex_);
      if (free_run) {
        truth_cv_.wait(lock, [this] { return stop_ || last_truth_.has_value(); });
        if (stop_) return;
        const TimeNs now = MonotonicNowNs();
        // The first exposure after the first truth; after a stall, the next one from now.
        if (!next_mid_ns) next_mid_ns = last_truth_->stamp_ns + SecondsToNs(tc.free_run_phase_ms * 1e-3) + half_exposure_ns;
        if (*next_mid_ns + period_ns < now) *next_mid_ns += ((now - *next_mid_ns) / period_ns) * period_ns;
        mid_ns = *next_mid_ns;
        *next_mid_ns += period_ns;
      } else {
        truth_cv_.wait(lock, [&] { return stop_ || truths_seen_ != handled; });
        if (stop_) return;
        handled = truths_seen_;
        mid_ns = last_truth_->stamp_ns + tc.MidAfterTriggerNs();
      }
    }
    SleepUntil(mid_ns + half_exposure_ns);  // the exposure has ended
    {
      std::lock_guard<std::mutex> lock(truth_mutex_);
      if (stop_) return;
    }
    if (active_) ExposeTimed(mid_ns);
    std::lock_guard<std::mutex> lock(mutex_);
    twin_->PrepareNextFrame();
  }
}

void PsvsGrabberComponent::ExposeTimed(TimeNs mid_ns) {
  TruthPoses a, b;
  bool moving = false;
  {
    std::lock_guard<std::mutex> lock(truth_mutex_);
    b = *last_truth_;
    if (prev_truth_) {
      a = *prev_truth_;
      moving = b.stamp_ns - a.stamp_ns <= kMaxVelocityBaseNs;
    }
  }
  const Pose& X_F_C = twin_->X_F_C();
  const auto relative = [&](TimeNs t) {
    if (!moving) return Pose((b.X_W_F * X_F_C).inverse() * b.X_W_G);
    const double s = static_cast<double>(t - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
    return Pose((ConstantVelocityPose(a.X_W_F, b.X_W_F, s) * X_F_C).inverse() * ConstantVelocityPose(a.X_W_G, b.X_W_G, s));
  };
  for (std::size_t i = 0; i < sub_offsets_.size(); ++i) sub_poses_[i] = relative(mid_ns + sub_offsets_[i]);
  const Pose X_C_G_mid = relative(mid_ns);
  const CameraTimingConfig& tc = config_.timing;
  TimeNs stamp_ns = mid_ns;
  if (tc.stamp_jitter_ms > 0.0) {
    std::normal_distribution<double> noise(0.0, tc.stamp_jitter_ms * 1e-3);
    stamp_ns += SecondsToNs(noise(stamp_rng_));
  }
  const TimeNs arrival_ns = mid_ns + tc.ArrivalAfterMidNs();
  const auto exposure_us = static_cast<std::uint32_t>(std::lround(tc.exposure_ms * 1000.0));
  const Status st = Publish(stamp_ns, exposure_us, [&](cv::Mat* view) {
    twin_->RenderExposure(sub_poses_, X_C_G_mid, view);
    SleepUntil(arrival_ns);  // the frame reaches the host a transfer time after the exposure
    return Ok();
  });
  if (!st) ++failed_;
}

void PsvsGrabberComponent::RenderLoop() {
  while (true) {
    msg::SimTruth truth;
    {
      std::unique_lock<std::mutex> lock(truth_mutex_);
      truth_cv_.wait(lock, [this] { return stop_ || pending_truth_.has_value(); });
      if (stop_) return;
      truth = *pending_truth_;
      pending_truth_.reset();
    }
    const Status st = PublishSynthetic(framework::PoseFromMsg(truth.w_g()), framework::PoseFromMsg(truth.w_f()),
                                       truth.header().stamp_ns());
    if (!st) ++failed_;
    // The next frame's noise and background now, while the thread waits for the next exposure.
    std::lock_guard<std::mutex> lock(mutex_);
    twin_->PrepareNextFrame();
  }
}

void PsvsGrabberComponent::StopRenderThread() {
  {
    std::lock_guard<std::mutex> lock(truth_mutex_);
    stop_ = true;
    truth_cv_.notify_all();
  }
  if (render_thread_.joinable()) render_thread_.join();
}

void PsvsGrabberComponent::CaptureLoop() {
  while (!capture_stop_) {
    auto frame = camera_->Next();
    if (!frame) {
      // A timeout (a triggered camera not triggered), a vanish, a reconnect attempt: the source
      // paces its retries, so the loop goes on.
      ++camera_errors_;
      std::lock_guard<std::mutex> lock(camera_error_mutex_);
      last_camera_error_ = frame.error().message;
      continue;
    }
    if (!*frame || !active_) continue;
    const Frame& f = **frame;
    const Status st = PublishFrame(f.image, f.stamp_ns, f.origin, static_cast<std::uint32_t>(std::lround(f.exposure_us)));
    if (!st) ++failed_;
  }
}

void PsvsGrabberComponent::StopCaptureThread() {
  capture_stop_ = true;
  if (capture_thread_.joinable()) capture_thread_.join();
  camera_.reset();
}

Status PsvsGrabberComponent::TriggerCamera() {
  if (!camera_) return MakeError(ErrorCode::kUnavailable, "psvs_grabber: no camera (source gige, after Configure)");
  return camera_->SoftwareTrigger();
}

std::optional<GigeVisionStats> PsvsGrabberComponent::camera_stats() const {
  if (!camera_) return std::nullopt;
  return camera_->stats();
}

std::string PsvsGrabberComponent::last_camera_error() const {
  std::lock_guard<std::mutex> lock(camera_error_mutex_);
  return last_camera_error_;
}

Status PsvsGrabberComponent::Activate() {
  active_ = true;
  return Ok();
}

Status PsvsGrabberComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void PsvsGrabberComponent::Shutdown() {
  active_ = false;
  truth_sub_.reset();
  StopRenderThread();
  StopCaptureThread();
  vga_.reset();
  sxga_.reset();
}

template <typename Msg, typename Fill>
Status PsvsGrabberComponent::PublishWith(framework::Publisher<Msg>* pub, TimeNs stamp_ns, std::uint32_t exposure_us,
                                         Fill&& fill) {
  const auto write = [&](Msg* m) {
    m->header().stamp_ns(stamp_ns);
    m->header().seq(seq_);
    m->header().source_id(config_.source_id);
    m->header().frame_id(0);
    m->width(static_cast<std::uint32_t>(twin_->width()));
    m->height(static_cast<std::uint32_t>(twin_->height()));
    m->encoding(msg::kEncodingMono8);
    m->exposure_us(exposure_us);
    cv::Mat view(twin_->height(), twin_->width(), CV_8UC1, m->data().data());
    return fill(&view);
  };
  Status st = Ok();
  if (pub->zero_copy_capable()) {
    if (auto loan = pub->Borrow()) {
      new (loan->get()) Msg();  // a loaned sample is raw storage
      st = write(loan->get());
      if (!st) return st;
      HPT_TRY(pub->Publish(std::move(*loan)));
      ++loaned_;
      ++published_;
      ++seq_;
      return Ok();
    }
  }
  Msg* m = nullptr;
  if constexpr (std::is_same_v<Msg, msg::ComplexImageVga>) m = vga_copy_.get();
  else m = sxga_copy_.get();
  st = write(m);
  if (!st) return st;
  HPT_TRY(pub->Publish(*m));
  ++published_;
  ++seq_;
  return Ok();
}

template <typename Fill>
Status PsvsGrabberComponent::Publish(TimeNs stamp_ns, std::uint32_t exposure_us, Fill&& fill) {
  if (!active_) return MakeError(ErrorCode::kUnavailable, "psvs_grabber: not active");
  std::lock_guard<std::mutex> lock(mutex_);
  if (vga_) return PublishWith(vga_.get(), stamp_ns, exposure_us, fill);
  if (sxga_) return PublishWith(sxga_.get(), stamp_ns, exposure_us, fill);
  return MakeError(ErrorCode::kUnavailable, "psvs_grabber: not configured");
}

Status PsvsGrabberComponent::PublishSynthetic(const Pose& X_W_G, const Pose& X_W_F, TimeNs stamp_ns, TwinTruth* truth) {
  return Publish(stamp_ns, 0, [&](cv::Mat* view) {
    const TwinTruth t = twin_->RenderFromWorld(X_W_G, X_W_F, view);
    if (truth) *truth = t;
    return Ok();
  });
}

Status PsvsGrabberComponent::PublishSyntheticInCamera(const Pose& X_C_G, TimeNs stamp_ns, TwinTruth* truth) {
  return Publish(stamp_ns, 0, [&](cv::Mat* view) {
    const TwinTruth t = twin_->Render(X_C_G, view);
    if (truth) *truth = t;
    return Ok();
  });
}

Status PsvsGrabberComponent::PublishFrame(const cv::Mat& mono8, TimeNs stamp_ns, const std::string& origin,
                                          std::uint32_t exposure_us) {
  HPT_TRY(CheckComplexImage(mono8, twin_->width(), twin_->height(), origin));
  return Publish(stamp_ns, exposure_us, [&](cv::Mat* view) {
    mono8.copyTo(*view);
    return Ok();
  });
}

}  // namespace hpt::psvs_grabber
