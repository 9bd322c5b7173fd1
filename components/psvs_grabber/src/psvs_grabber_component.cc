#include "hpt/psvs_grabber/psvs_grabber_component.h"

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
    render_thread_ = std::thread([this] { RenderLoop(); });
    HPT_TRY(open.Reader(framework::topics::kSimTruth, &truth_sub_, this, &PsvsGrabberComponent::OnTruth));
  }
  return Ok();
}

void PsvsGrabberComponent::OnTruth(const msg::SimTruth& t) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(truth_mutex_);
  pending_truth_ = t;  // the latest wins
  truth_cv_.notify_one();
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
