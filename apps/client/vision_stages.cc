#include "vision_stages.h"

#include <opencv2/core.hpp>

#include "hpt/core/state_vector.h"
#include "hpt/core/time.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/topics.h"

namespace hpt::client {

// ---------------------------------------------------------------------------------------------
// GrabberTwinStage

Expected<std::unique_ptr<GrabberTwinStage>> GrabberTwinStage::Create(const psvs_grabber::TwinConfig& config,
                                                                     std::shared_ptr<framework::Participant> participant) {
  HPT_ASSIGN_OR_RETURN(auto twin, psvs_grabber::ComplexImageTwin::Create(config));
  return std::unique_ptr<GrabberTwinStage>(new GrabberTwinStage(std::move(twin), std::move(participant)));
}

GrabberTwinStage::~GrabberTwinStage() { Shutdown(); }

Status GrabberTwinStage::Configure() {
  framework::EndpointOpener open(*participant_);
  HPT_TRY(open.Writer(framework::topics::kComplexImageVga, &image_pub_));
  HPT_TRY(open.Reader(framework::topics::kSimTruth, &truth_sub_, this, &GrabberTwinStage::OnTruth));
  image_ = std::make_unique<msg::ComplexImageVga>();
  twin_->PrepareNextFrame();
  thread_ = std::thread([this] { Loop(); });
  return Ok();
}

Status GrabberTwinStage::Activate() {
  active_ = true;
  return Ok();
}

Status GrabberTwinStage::Deactivate() {
  active_ = false;
  return Ok();
}

void GrabberTwinStage::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    cv_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  truth_sub_.reset();
  image_pub_.reset();
}

void GrabberTwinStage::OnTruth(const msg::SimTruth& t) {
  std::lock_guard<std::mutex> lock(mutex_);
  latest_ = t;
  if (!active_) return;
  pending_ = t;
  cv_.notify_one();
}

std::optional<msg::SimTruth> GrabberTwinStage::latest_truth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

void GrabberTwinStage::Loop() {
  const int w = twin_->width(), h = twin_->height();
  while (true) {
    msg::SimTruth truth;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || pending_.has_value(); });
      if (stop_) return;
      truth = *pending_;
      pending_.reset();
    }
    // Render straight into a loaned sample when the writer offers one, else into our own.
    auto loan = image_pub_->Borrow();
    msg::ComplexImageVga* img = loan ? loan->get() : image_.get();
    cv::Mat view(h, w, CV_8UC1, img->data().data());
    twin_->RenderFromWorld(FromMsg(truth.w_g()), FromMsg(truth.w_f()), &view);
    img->header().stamp_ns(truth.header().stamp_ns());
    img->header().seq(frames_.load());
    img->header().source_id(1);
    img->header().frame_id(0);
    img->width(static_cast<std::uint32_t>(w));
    img->height(static_cast<std::uint32_t>(h));
    img->encoding(msg::kEncodingMono8);
    img->exposure_us(0);
    if (loan) (void)image_pub_->Publish(std::move(*loan));
    else (void)image_pub_->Publish(*image_);
    ++frames_;
    // The next frame's noise and background now, while the loop waits for the next exposure.
    twin_->PrepareNextFrame();
  }
}

// ---------------------------------------------------------------------------------------------
// TrackerStage

Expected<std::unique_ptr<TrackerStage>> TrackerStage::Create(const triangulator::TriangulatorConfig& tri,
                                                             const tob_tracker::TobTrackerConfig& tracker,
                                                             std::shared_ptr<framework::Participant> participant) {
  HPT_ASSIGN_OR_RETURN(auto t, triangulator::Triangulator::Create(tri));
  HPT_ASSIGN_OR_RETURN(auto k, tob_tracker::TobTracker::Create(tracker));
  return std::unique_ptr<TrackerStage>(new TrackerStage(std::move(t), std::move(k), std::move(participant)));
}

TrackerStage::~TrackerStage() { Shutdown(); }

Status TrackerStage::Configure() {
  framework::EndpointOpener open(*participant_);
  HPT_TRY(open.Writer(framework::topics::kTobState, &tob_pub_));
  HPT_TRY(open.Reader(framework::topics::kRobotState, &robot_sub_, this, &TrackerStage::OnRobot));
  HPT_TRY(open.Reader(framework::topics::kBlobs, &blob_sub_, this, &TrackerStage::OnBlobs));
  return Ok();
}

Status TrackerStage::Activate() {
  active_ = true;
  return Ok();
}

Status TrackerStage::Deactivate() {
  active_ = false;
  return Ok();
}

void TrackerStage::Shutdown() {
  active_ = false;
  blob_sub_.reset();
  robot_sub_.reset();
  tob_pub_.reset();
}

std::optional<msg::RobotState> TrackerStage::latest_robot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_robot_;
}

void TrackerStage::OnRobot(const msg::RobotState& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  latest_robot_ = s;
  tracker_.AddFlangePose(s.header().stamp_ns(), FromMsg(s.w_f()));
}

void TrackerStage::OnBlobs(const msg::BlobSet& s) {
  if (!active_) return;
  std::array<triangulator::BlobCentroid, 16> blobs{};
  const std::size_t n = std::min<std::size_t>(s.blobs().size(), blobs.size());
  for (std::size_t i = 0; i < n; ++i) {
    const msg::Blob& b = s.blobs()[i];
    blobs[i] = {b.u_px(), b.v_px(), static_cast<double>(b.area_px()), b.u_grey_px(), b.v_grey_px()};
  }
  const triangulator::TriangulationResult r = tri_.Process(std::span<const triangulator::BlobCentroid>(blobs.data(), n));
  std::array<tob_tracker::PointObservation, 8> obs{};
  const std::size_t m = std::min(r.points.size(), obs.size());
  for (std::size_t i = 0; i < m; ++i) {
    obs[i].p_C_mm = r.points[i].p_C_mm;
    obs[i].cov_mm2 = r.points[i].cov_mm2;
    obs[i].rectified = r.points[i].rectified;
  }
  tob_tracker::TobEstimate e;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    e = tracker_.Process(s.header().stamp_ns(), std::span<const tob_tracker::PointObservation>(obs.data(), m));
  }
  msg::TobState out;
  out.header().stamp_ns(s.header().stamp_ns());
  out.header().seq(s.header().seq());
  out.header().source_id(s.header().source_id());
  out.header().frame_id(1);
  std::uint32_t status = msg::kTobLost;
  if (e.status == tob_tracker::TobStatus::kFull) status = msg::kTobFull;
  if (e.status == tob_tracker::TobStatus::kPositionOnly) status = msg::kTobPositionOnly;
  // Without a flange pose at the capture time the world poses are unknown: lost for the loop.
  if (!e.world_valid) status = msg::kTobLost;
  out.status(status);
  out.sources_seen(static_cast<std::uint32_t>(e.sources_seen));
  out.source_mask(e.source_mask);
  out.c_g(ToMsg(e.X_C_G));
  out.w_g(ToMsg(e.X_W_G));
  out.w_p(ToMsg(e.X_W_P));
  out.w_f(ToMsg(e.X_W_F));
  out.position_sigma_mm({e.position_sigma_mm.x(), e.position_sigma_mm.y(), e.position_sigma_mm.z()});
  (void)tob_pub_->Publish(out);
  latest_status_ = status;
  latest_sources_ = static_cast<std::uint32_t>(e.sources_seen);
  ++states_;
  if (status == msg::kTobFull) ++full_;
}

// ---------------------------------------------------------------------------------------------
// ImageLoopStage

Expected<std::unique_ptr<ImageLoopStage>> ImageLoopStage::Create(const pbvs_controller::PbvsConfig& config, const Pose& X_F_C,
                                                                 std::shared_ptr<framework::Participant> participant) {
  HPT_ASSIGN_OR_RETURN(auto c, pbvs_controller::PbvsController::Create(config));
  return std::unique_ptr<ImageLoopStage>(new ImageLoopStage(std::move(c), X_F_C, std::move(participant)));
}

ImageLoopStage::~ImageLoopStage() { Shutdown(); }

Status ImageLoopStage::Configure() {
  framework::EndpointOpener open(*participant_);
  HPT_TRY(open.Writer(framework::topics::kFlangeScrew, &screw_pub_));
  HPT_TRY(open.Writer(framework::topics::kControllerStatus, &status_pub_));
  HPT_TRY(open.Reader(framework::topics::kTobState, &tob_sub_, this, &ImageLoopStage::OnTob));
  return Ok();
}

Status ImageLoopStage::Activate() {
  active_ = true;
  return Ok();
}

Status ImageLoopStage::Deactivate() {
  active_ = false;
  return Ok();
}

void ImageLoopStage::Shutdown() {
  active_ = false;
  tob_sub_.reset();
  status_pub_.reset();
  screw_pub_.reset();
}

void ImageLoopStage::OnTob(const msg::TobState& s) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  pbvs_controller::ControllerInput in;
  in.now_ns = s.header().stamp_ns();
  in.X_W_F = FromMsg(s.w_f());  // the flange at the capture instant, the STATUS that triggered it
  in.X_F_C = X_F_C_;
  in.target = pbvs_controller::MeasurementFromTob(s);
  in.target_lost = !in.target.has_value();
  const pbvs_controller::ControllerOutput out = controller_->Step(in);
  const msg::FlangeScrew screw = pbvs_controller::FlangeScrewMsg(out, s.header().stamp_ns(), seq_);
  const msg::ControllerStatus status = pbvs_controller::ControllerStatusMsg(out, in.now_ns, seq_);
  ++seq_;
  (void)screw_pub_->Publish(screw);
  (void)status_pub_->Publish(status);
}

}  // namespace hpt::client
