#include "hpt/triangulator/triangulator_component.h"

#include <utility>
#include <vector>

#include "hpt/framework/endpoint_opener.h"

namespace hpt::triangulator {

std::vector<BlobCentroid> CentroidsFromMsg(const msg::BlobSet& blobs) {
  std::vector<BlobCentroid> c;
  c.reserve(blobs.blobs().size());
  for (const msg::Blob& b : blobs.blobs()) {
    BlobCentroid x;
    x.u_px = b.u_px();
    x.v_px = b.v_px();
    x.area_px = static_cast<double>(b.area_px());
    x.u_grey_px = b.u_grey_px();
    x.v_grey_px = b.v_grey_px();
    x.mu20_px2 = b.mu20_px2();
    x.mu11_px2 = b.mu11_px2();
    x.mu02_px2 = b.mu02_px2();
    x.touches_border = (b.flags() & msg::kBlobTouchesBorder) != 0;
    x.not_disc = (b.flags() & msg::kBlobNotDisc) != 0;
    c.push_back(x);
  }
  return c;
}

Status TriangulatorComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("triangulator", triangulator.Validate());
  return p.ToStatus("triangulator component config");
}

Expected<std::unique_ptr<TriangulatorComponent>> TriangulatorComponent::Create(
    const TriangulatorComponentConfig& config, std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "triangulator: no participant");
  HPT_ASSIGN_OR_RETURN(Triangulator tri, Triangulator::Create(config.triangulator));
  return std::unique_ptr<TriangulatorComponent>(new TriangulatorComponent(config, std::move(participant), std::move(tri)));
}

TriangulatorComponent::~TriangulatorComponent() { Shutdown(); }

Status TriangulatorComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  HPT_TRY(open.Writer(framework::topics::kStereoPoints, &publisher_));
  return open.Reader(framework::topics::kBlobs, &subscriber_, this, &TriangulatorComponent::OnBlobs);
}

Status TriangulatorComponent::Activate() {
  active_ = true;
  return Ok();
}

Status TriangulatorComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void TriangulatorComponent::Shutdown() {
  active_ = false;
  subscriber_.reset();
  publisher_.reset();
}

void TriangulatorComponent::OnBlobs(const msg::BlobSet& blobs) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++blob_sets_;
  out_.header().stamp_ns(blobs.header().stamp_ns());
  out_.header().seq(blobs.header().seq());
  out_.header().source_id(blobs.header().source_id());
  out_.header().frame_id(3);  // C
  out_.points().clear();
  if (blobs.overflow()) {
    out_.unpaired_blobs(static_cast<std::uint32_t>(blobs.blobs().size()));
  } else {
    const TriangulationResult r = tri_.Process(CentroidsFromMsg(blobs));
    out_.unpaired_blobs(static_cast<std::uint32_t>(r.unpaired_blobs));
    for (const StereoPoint& p : r.points) {
      if (out_.points().size() >= 8) break;
      msg::StereoPoint m;
      m.x_mm(p.p_C_mm.x());
      m.y_mm(p.p_C_mm.y());
      m.z_mm(p.p_C_mm.z());
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m.cov_mm2()[static_cast<std::size_t>(3 * i + j)] = p.cov_mm2(i, j);
      m.u_right_px(p.rectified.right_px.x());
      m.v_right_px(p.rectified.right_px.y());
      m.u_left_px(p.rectified.left_px.x());
      m.v_left_px(p.rectified.left_px.y());
      m.sigma_scale(p.sigma_scale);
      out_.points().push_back(m);
    }
  }
  if (publisher_) (void)publisher_->Publish(out_);
}

}  // namespace hpt::triangulator
