#pragma once
/// @file
/// The endpoints of a component, opened in its Configure() on one participant with one topic
/// suffix:
///
///   framework::EndpointOpener open(*participant_, config_.topic_suffix);
///   HPT_TRY(open.Writer(framework::topics::kFlangeScrew, &screw_pub_));
///   HPT_TRY(open.Reader(framework::topics::kTobState, &tob_sub_, this, &PbvsComponent::OnTob));
///
/// Each call creates one typed writer or reader on `topic` with the suffix appended to its name
/// (Topic::WithSuffix), and stores it in `*out` only on success. Errors are those of
/// Participant::CreatePublisher / CreateSubscriber (they name the topic); `*out` is then left as
/// it was. Handlers run on a Fast DDS listener thread, as with CreateSubscriber.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/topics.h"

namespace hpt::framework {

/// Opens writers and readers on one participant, every topic name with the same suffix.
class EndpointOpener {
 public:
  /// `participant` must outlive the opener (the endpoints keep it alive themselves).
  explicit EndpointOpener(Participant& participant, std::string_view topic_suffix = {})
      : participant_(participant), suffix_(topic_suffix) {}

  /// The topic as this opener names it (the suffix appended).
  Topic Name(const Topic& topic) const { return topic.WithSuffix(suffix_); }

  /// A writer of T on `topic` into `*out`.
  template <typename T>
  Status Writer(const Topic& topic, std::unique_ptr<framework::Publisher<T>>* out,
                   const EndpointOptions& options = {}) {
    auto w = participant_.CreatePublisher<T>(Name(topic), options);
    if (!w) return Unexpected(w.error());
    *out = std::move(*w);
    return Ok();
  }

  /// A reader of T on `topic` into `*out`; `handler(sample, meta)` runs for every valid sample.
  template <typename T>
  Status Reader(const Topic& topic, std::unique_ptr<framework::Subscriber<T>>* out,
                    std::type_identity_t<std::function<void(const T&, const SampleMeta&)>> handler,
                    const EndpointOptions& options = {}) {
    auto r = participant_.CreateSubscriber<T>(Name(topic), std::move(handler), options);
    if (!r) return Unexpected(r.error());
    *out = std::move(*r);
    return Ok();
  }

  /// A reader of T on `topic` into `*out` that calls `(owner->*on)(sample)` for every valid
  /// sample (the usual shape of a component's handlers). `owner` must outlive the reader.
  template <typename T, typename Owner>
  Status Reader(const Topic& topic, std::unique_ptr<framework::Subscriber<T>>* out, Owner* owner,
                    void (Owner::*on)(const T&), const EndpointOptions& options = {}) {
    return Reader<T>(
        topic, out, [owner, on](const T& sample, const SampleMeta&) { (owner->*on)(sample); }, options);
  }

 private:
  Participant& participant_;
  std::string suffix_;
};

}  // namespace hpt::framework
