#pragma once
/// @file
/// The triangulator's DDS shell.
///
/// @system
///   input:  msg::BlobSet on topics::kBlobs
///   output: msg::StereoPoints on topics::kStereoPoints, one per BlobSet, header stamp_ns, seq
///           and source_id copied, frame_id 3 (C); points with their covariance (mm^2, row-major)
///           and the rectified pixel pair they came from
/// @endsystem
/// Nothing is published before the first BlobSet. A BlobSet with more blobs than the config
/// allows (or flagged overflow) gives StereoPoints without points and every blob unpaired.
/// BlobSets are handled on the middleware's listener thread.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/vision.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::triangulator {

/// The blob centroids of a BlobSet message, in message order (the triangulator's input).
std::vector<BlobCentroid> CentroidsFromMsg(const msg::BlobSet& blobs);

/// The component's config: the algorithm's plus the topic suffix.
struct TriangulatorComponentConfig {
  TriangulatorConfig triangulator;
  std::string topic_suffix;  ///< appended to every topic name (test isolation); usually empty

  template <typename A>
  void Serialize(A* a) {
    a->Visit("triangulator", &triangulator);
    a->Visit("topic_suffix", &topic_suffix);
  }
  Status Validate() const;
};

/// Subscribes to blob sets, publishes stereo points.
class TriangulatorComponent final : public framework::Component {
 public:
  /// Validates first; the participant must outlive the component.
  static Expected<std::unique_ptr<TriangulatorComponent>> Create(const TriangulatorComponentConfig& config,
                                                                 std::shared_ptr<framework::Participant> participant);
  ~TriangulatorComponent() override;
  std::string name() const override { return "triangulator"; }
  Status Configure() override;
  Status Activate() override;
  Status Deactivate() override;
  void Shutdown() override;
  /// Blob sets handled so far.
  std::uint64_t blob_sets() const { return blob_sets_.load(); }

 private:
  TriangulatorComponent(const TriangulatorComponentConfig& config, std::shared_ptr<framework::Participant> p,
                        Triangulator tri)
      : config_(config), participant_(std::move(p)), tri_(std::move(tri)) {}
  void OnBlobs(const msg::BlobSet& blobs);

  TriangulatorComponentConfig config_;
  std::shared_ptr<framework::Participant> participant_;
  Triangulator tri_;
  std::unique_ptr<framework::Publisher<msg::StereoPoints>> publisher_;
  std::unique_ptr<framework::Subscriber<msg::BlobSet>> subscriber_;
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> blob_sets_{0};
  std::mutex mutex_;
  msg::StereoPoints out_;
};

}  // namespace hpt::triangulator
