#pragma once
/// @file
/// The blob extractor's DDS shell.
///
/// @system
///   input:  msg::ComplexImageVga on topics::kComplexImageVga (640x480 configs), or
///           msg::ComplexImageSxga on topics::kComplexImageSxga (1280x1024 configs)
///   output: msg::BlobSet on topics::kBlobs, one per input image, header stamp_ns, seq and
///           source_id copied from the image
///   input:  msg::ExtractorSettings on topics::kExtractorSettings (live threshold, inversion and
///           row mask requests, e.g. from hpt_console)
///   output: msg::ExtractorSettings on topics::kExtractorSettingsApplied: the settings in effect,
///           at Activate() (header seq 0) and after every request (header seq = the request's,
///           `refused` = why it was refused, nothing changed then)
///   input:  msg::TobState on topics::kTobState: the tracker's verdict on an image. When the
///           image with that header seq was the last one and was answered from the tracking
///           windows, and the verdict is position-only or lost (fewer than three sources, a
///           merged blob, a triangle off the TOB), the next image is searched in full
///           (BlobExtractor::RequestFullSearch), so that a glint holding a source's window
///           loses it at once
/// @endsystem
/// A request is validated as a whole config (BlobExtractorConfig::Validate: the threshold in
/// [0, 255], masks >= 0 and leaving rows to scan); an accepted one replaces the extractor between
/// two images (tracking starts afresh with a full search).
/// Nothing is published before the first image. An image of the wrong size or encoding gives an
/// empty BlobSet (the frame is "not seen") and is counted in bad_images(), with the error kept
/// in last_error(). Images are handled on the middleware's listener thread.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/settings.h"
#include "hpt/msg/vision.h"

namespace hpt::blob_extractor {

/// The component's config: the algorithm's plus the topic suffix.
struct BlobExtractorComponentConfig {
  BlobExtractorConfig extractor;
  /// Appended to every topic name (tests isolate themselves this way); usually empty.
  std::string topic_suffix;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("extractor", &extractor);
    a->Visit("topic_suffix", &topic_suffix);
  }
  Status Validate() const;
};

/// Subscribes to complex images, publishes their blobs.
class BlobExtractorComponent final : public framework::Component {
 public:
  /// Validates the config first; the participant must outlive the component.
  static Expected<std::unique_ptr<BlobExtractorComponent>> Create(
      const BlobExtractorComponentConfig& config, std::shared_ptr<framework::Participant> participant);
  ~BlobExtractorComponent() override;

  std::string name() const override { return "blob_extractor"; }
  /// Creates the publisher and the subscriber.
  Status Configure() override;
  /// Starts handling images (images before Activate() are dropped).
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;

  /// Images handled so far.
  std::uint64_t images() const { return images_.load(); }
  /// Images refused (size, encoding).
  std::uint64_t bad_images() const { return bad_images_.load(); }
  /// Full searches requested by a TOB state (see the @system block).
  std::uint64_t full_searches_requested() const { return full_searches_requested_.load(); }
  /// The seq of the latest image the tracker found wrong, not yet taken up by the next image (-1:
  /// none); tests wait on it.
  std::int64_t wrong_verdict_seq() const { return wrong_verdict_seq_.load(); }
  /// The last refusal's message (empty if none).
  std::string last_error() const;
  /// The extractor's config in effect (after live settings).
  BlobExtractorConfig extractor_config() const;

 private:
  BlobExtractorComponent(const BlobExtractorComponentConfig& config, std::shared_ptr<framework::Participant> p,
                         std::unique_ptr<BlobExtractor> extractor);
  template <typename Image>
  void OnImage(const Image& image);
  void OnSettings(const msg::ExtractorSettings& request);
  void OnTobState(const msg::TobState& state);
  // Publishes the settings in effect answering request `seq` (0: none); mutex_ held.
  void PublishApplied(std::uint64_t seq, const std::string& refused);

  BlobExtractorComponentConfig config_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<BlobExtractor> extractor_;
  std::unique_ptr<framework::Publisher<msg::BlobSet>> publisher_;
  std::unique_ptr<framework::Subscriber<msg::ComplexImageVga>> vga_subscriber_;
  std::unique_ptr<framework::Subscriber<msg::ComplexImageSxga>> sxga_subscriber_;
  std::unique_ptr<framework::Subscriber<msg::ExtractorSettings>> settings_subscriber_;
  std::unique_ptr<framework::Subscriber<msg::TobState>> tob_subscriber_;
  std::unique_ptr<framework::Publisher<msg::ExtractorSettings>> applied_publisher_;
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> images_{0};
  std::atomic<std::uint64_t> bad_images_{0};
  std::atomic<std::uint64_t> full_searches_requested_{0};
  std::atomic<std::int64_t> wrong_verdict_seq_{-1};  // seq of the latest image the tracker found wrong (-1: none)
  std::uint64_t last_seq_ = 0;   // header seq of the last image handled (mutex_)
  bool last_tracked_ = false;    // it was answered from the tracking windows (mutex_)
  mutable std::mutex mutex_;  // the extractor, config_, the output sample, last_error_
  BlobSet blobs_;
  msg::BlobSet out_;
  std::string last_error_;
};

}  // namespace hpt::blob_extractor
