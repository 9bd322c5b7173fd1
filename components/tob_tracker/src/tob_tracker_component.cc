#include "hpt/tob_tracker/tob_tracker_component.h"

#include <utility>
#include <vector>

#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/triangulator/triangulator_component.h"

namespace hpt::tob_tracker {

using framework::PoseFromMsg;
using framework::ToMsg;

Status TobTrackerComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("tracker", tracker.Validate());
  if (triangulate) p.Merge("triangulator", triangulator.Validate());
  return p.ToStatus("TOB tracker component config");
}

std::uint32_t TobStatusCode(const TobEstimate& e) {
  if (e.status == TobStatus::kLost) return msg::kTobLost;
  if (!e.world_valid) return msg::kTobNoWorldPose;
  return e.status == TobStatus::kFull ? msg::kTobFull : msg::kTobPositionOnly;
}

Expected<std::unique_ptr<TobTrackerComponent>> TobTrackerComponent::Create(
    const TobTrackerComponentConfig& config, std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "tob_tracker: no participant");
  HPT_ASSIGN_OR_RETURN(TobTracker tracker, TobTracker::Create(config.tracker));
  std::optional<triangulator::Triangulator> tri;
  if (config.triangulate) {
    HPT_ASSIGN_OR_RETURN(triangulator::Triangulator t, triangulator::Triangulator::Create(config.triangulator));
    tri = std::move(t);
  }
  return std::unique_ptr<TobTrackerComponent>(
      new TobTrackerComponent(config, std::move(participant), std::move(tracker), std::move(tri)));
}

TobTrackerComponent::~TobTrackerComponent() { Shutdown(); }

Status TobTrackerComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  HPT_TRY(open.Writer(framework::topics::kTobState, &publisher_));
  HPT_TRY(open.Reader(framework::topics::kRobotState, &robot_subscriber_, this, &TobTrackerComponent::OnRobot));
  if (tri_) return open.Reader(framework::topics::kBlobs, &blobs_subscriber_, this, &TobTrackerComponent::OnBlobs);
  return open.Reader(framework::topics::kStereoPoints, &points_subscriber_, this, &TobTrackerComponent::OnPoints);
}

Status TobTrackerComponent::Activate() {
  active_ = true;
  return Ok();
}

Status TobTrackerComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void TobTrackerComponent::Shutdown() {
  active_ = false;
  points_subscriber_.reset();
  blobs_subscriber_.reset();
  robot_subscriber_.reset();
  publisher_.reset();
}

void TobTrackerComponent::OnRobot(const msg::RobotState& s) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++robot_states_;
  // On this host's clock, the one the images' capture times are on.
  const TimeNs stamp_ns = mapping_ ? mapping_->RemoteToLocal(s.header().stamp_ns()) : s.header().stamp_ns();
  tracker_.AddFlangePose(stamp_ns, PoseFromMsg(s.w_f()));
}

void TobTrackerComponent::OnPoints(const msg::StereoPoints& pts) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++point_sets_;
  obs_.clear();
  for (const msg::StereoPoint& p : pts.points()) {
    PointObservation o;
    o.p_C_mm = {p.x_mm(), p.y_mm(), p.z_mm()};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) o.cov_mm2(i, j) = p.cov_mm2()[static_cast<std::size_t>(3 * i + j)];
    o.rectified = models::StereoPixels{{p.u_right_px(), p.v_right_px()}, {p.u_left_px(), p.v_left_px()}};
    o.sigma_scale = p.sigma_scale() >= 1.0 ? p.sigma_scale() : 1.0;
    obs_.push_back(o);
  }
  TrackAndPublish(pts.header(), obs_);
}

void TobTrackerComponent::OnBlobs(const msg::BlobSet& blobs) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++point_sets_;
  obs_.clear();
  if (!blobs.overflow()) {  // an overflowing set triangulates to nothing, as in TriangulatorComponent
    const triangulator::TriangulationResult r = tri_->Process(triangulator::CentroidsFromMsg(blobs));
    for (const triangulator::StereoPoint& p : r.points) {
      if (obs_.size() >= 8) break;  // the StereoPoints bound
      PointObservation o;
      o.p_C_mm = p.p_C_mm;
      o.cov_mm2 = p.cov_mm2;
      o.rectified = p.rectified;
      o.sigma_scale = p.sigma_scale;
      obs_.push_back(o);
    }
  }
  TrackAndPublish(blobs.header(), obs_);
}

void TobTrackerComponent::TrackAndPublish(const msg::Header& header, std::span<const PointObservation> obs) {
  const TobEstimate e = tracker_.Process(header.stamp_ns(), obs);
  out_.header().stamp_ns(header.stamp_ns());
  out_.header().seq(header.seq());
  out_.header().source_id(header.source_id());
  out_.header().frame_id(e.world_valid ? 1u : 3u);
  out_.status(TobStatusCode(e));
  out_.sources_seen(static_cast<std::uint32_t>(e.sources_seen));
  out_.source_mask(e.source_mask);
  out_.c_g(ToMsg(e.c_g));
  out_.w_g(e.world_valid ? ToMsg(e.w_g) : msg::StateVector{});
  out_.w_p(e.world_valid ? ToMsg(e.w_p) : msg::StateVector{});
  out_.w_f(e.world_valid ? ToMsg(e.w_f) : msg::StateVector{});
  for (int k = 0; k < 3; ++k) out_.position_sigma_mm()[static_cast<std::size_t>(k)] = e.position_sigma_mm(k);
  out_.cov_g_w(framework::CovarianceToMsg(PoseCovarianceInW(e, tracker_.X_F_C())));
  if (publisher_) (void)publisher_->Publish(out_);
}

}  // namespace hpt::tob_tracker
