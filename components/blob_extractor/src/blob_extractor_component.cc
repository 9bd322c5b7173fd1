#include "hpt/blob_extractor/blob_extractor_component.h"

#include <utility>

#include "hpt/core/time.h"
#include "hpt/framework/endpoint_opener.h"

namespace hpt::blob_extractor {

Status BlobExtractorComponentConfig::Validate() const {
  ConfigProblems p;
  p.Merge("extractor", extractor.Validate());
  return p.ToStatus("blob extractor component config");
}

Expected<std::unique_ptr<BlobExtractorComponent>> BlobExtractorComponent::Create(
    const BlobExtractorComponentConfig& config, std::shared_ptr<framework::Participant> participant) {
  HPT_TRY(config.Validate());
  if (!participant) return MakeError(ErrorCode::kInvalidArgument, "blob_extractor: no participant");
  HPT_ASSIGN_OR_RETURN(auto extractor, BlobExtractor::Create(config.extractor));
  return std::unique_ptr<BlobExtractorComponent>(
      new BlobExtractorComponent(config, std::move(participant), std::move(extractor)));
}

BlobExtractorComponent::BlobExtractorComponent(const BlobExtractorComponentConfig& config,
                                               std::shared_ptr<framework::Participant> p,
                                               std::unique_ptr<BlobExtractor> extractor)
    : config_(config), participant_(std::move(p)), extractor_(std::move(extractor)) {
  out_.blobs().reserve(kMaxBlobs);
}

BlobExtractorComponent::~BlobExtractorComponent() { Shutdown(); }

Status BlobExtractorComponent::Configure() {
  framework::EndpointOpener open(*participant_, config_.topic_suffix);
  HPT_TRY(open.Writer(framework::topics::kBlobs, &publisher_));
  HPT_TRY(open.Writer(framework::topics::kExtractorSettingsApplied, &applied_publisher_));
  HPT_TRY(open.Reader(framework::topics::kExtractorSettings, &settings_subscriber_, this,
                      &BlobExtractorComponent::OnSettings));
  HPT_TRY(open.Reader(framework::topics::kTobState, &tob_subscriber_, this, &BlobExtractorComponent::OnTobState));
  const bool sxga = config_.extractor.width_px == 1280 && config_.extractor.height_px == 1024;
  if (sxga) {
    return open.Reader(framework::topics::kComplexImageSxga, &sxga_subscriber_, this,
                       &BlobExtractorComponent::OnImage<msg::ComplexImageSxga>);
  }
  return open.Reader(framework::topics::kComplexImageVga, &vga_subscriber_, this,
                     &BlobExtractorComponent::OnImage<msg::ComplexImageVga>);
}

Status BlobExtractorComponent::Activate() {
  active_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  PublishApplied(0, "");
  return Ok();
}

Status BlobExtractorComponent::Deactivate() {
  active_ = false;
  return Ok();
}

void BlobExtractorComponent::Shutdown() {
  active_ = false;
  // Readers first: their destructor waits for a running handler.
  vga_subscriber_.reset();
  sxga_subscriber_.reset();
  settings_subscriber_.reset();
  tob_subscriber_.reset();
  publisher_.reset();
  applied_publisher_.reset();
}

std::string BlobExtractorComponent::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
}

BlobExtractorConfig BlobExtractorComponent::extractor_config() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return config_.extractor;
}

void BlobExtractorComponent::OnSettings(const msg::ExtractorSettings& request) {
  std::lock_guard<std::mutex> lock(mutex_);
  BlobExtractorConfig c = config_.extractor;
  c.threshold_dn = request.threshold_dn();
  c.invert = request.invert();
  c.mask_row_low_px = request.mask_row_low_px();
  c.mask_row_high_px = request.mask_row_high_px();
  auto extractor = BlobExtractor::Create(c);
  if (!extractor) {
    last_error_ = "extractor settings request " + std::to_string(request.header().seq()) +
                  " refused: " + extractor.error().message;
    PublishApplied(request.header().seq(), extractor.error().message);
    return;
  }
  extractor_ = std::move(*extractor);
  config_.extractor = c;
  PublishApplied(request.header().seq(), "");
}

void BlobExtractorComponent::OnTobState(const msg::TobState& state) {
  if (!active_) return;
  const bool wrong = state.status() == msg::kTobPositionOnly || state.status() == msg::kTobLost ||
                     (state.status() == msg::kTobNoWorldPose && state.sources_seen() < 3);
  if (!wrong) return;
  // No lock: in one process the verdict comes back inside this component's own publish (the
  // tracker answers on the thread that delivers the blob set), with mutex_ held. The next image
  // takes it up.
  wrong_verdict_seq_.store(static_cast<std::int64_t>(state.header().seq()));
}

void BlobExtractorComponent::PublishApplied(std::uint64_t seq, const std::string& refused) {
  if (!applied_publisher_) return;
  msg::ExtractorSettings m;
  m.header().stamp_ns(MonotonicNowNs());
  m.header().seq(seq);
  m.threshold_dn(config_.extractor.threshold_dn);
  m.invert(config_.extractor.invert);
  m.mask_row_low_px(config_.extractor.mask_row_low_px);
  m.mask_row_high_px(config_.extractor.mask_row_high_px);
  m.refused(refused.substr(0, 255));
  (void)applied_publisher_->Publish(m);
}

template <typename Image>
void BlobExtractorComponent::OnImage(const Image& image) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  ++images_;
  out_.header().stamp_ns(image.header().stamp_ns());
  out_.header().seq(image.header().seq());
  out_.header().source_id(image.header().source_id());
  out_.header().frame_id(0);
  out_.width(image.width());
  out_.height(image.height());
  out_.overflow(false);
  out_.blobs().clear();
  Status st = Ok();
  if (image.encoding() != msg::kEncodingMono8) {
    st = MakeError(ErrorCode::kInvalidArgument,
                   "blob_extractor: image seq " + std::to_string(image.header().seq()) + " has encoding " +
                       std::to_string(image.encoding()) + ", only mono8 (" + std::to_string(msg::kEncodingMono8) +
                       ") is handled");
  } else if (static_cast<std::size_t>(image.width()) * image.height() > image.data().size()) {
    st = MakeError(ErrorCode::kInvalidArgument, "blob_extractor: image seq " + std::to_string(image.header().seq()) +
                                                    " claims " + std::to_string(image.width()) + "x" +
                                                    std::to_string(image.height()) + ", more than its buffer");
  } else {
    const ImageView view{image.data().data(), static_cast<int>(image.width()), static_cast<int>(image.height()),
                         static_cast<int>(image.width())};
    // The tracker found the blobs tracked in the last image wrong: search this one in full.
    if (wrong_verdict_seq_.exchange(-1) == static_cast<std::int64_t>(last_seq_) && last_tracked_) {
      extractor_->RequestFullSearch();
      ++full_searches_requested_;
    }
    st = extractor_->Extract(view, &blobs_);
  }
  last_seq_ = image.header().seq();
  last_tracked_ = st.has_value() && blobs_.tracking;
  if (!st) {
    ++bad_images_;
    last_error_ = st.error().message;
  } else {
    out_.overflow(blobs_.overflow);
    for (int i = 0; i < blobs_.count; ++i) {
      const Blob& b = blobs_.blobs[static_cast<std::size_t>(i)];
      msg::Blob m;
      m.u_px(b.u_px);
      m.v_px(b.v_px);
      m.u_grey_px(b.u_grey_px);
      m.v_grey_px(b.v_grey_px);
      m.area_px(static_cast<std::uint32_t>(b.area_px));
      m.peak_dn(static_cast<std::uint32_t>(b.peak_dn));
      m.tracked(b.tracked ? 1u : 0u);
      m.flags((b.touches_border ? msg::kBlobTouchesBorder : 0u) | (b.not_disc ? msg::kBlobNotDisc : 0u));
      m.mu20_px2(b.mu20_px2);
      m.mu11_px2(b.mu11_px2);
      m.mu02_px2(b.mu02_px2);
      out_.blobs().push_back(m);
    }
  }
  if (publisher_) (void)publisher_->Publish(out_);
}

}  // namespace hpt::blob_extractor
