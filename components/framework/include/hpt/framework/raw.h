#pragma once
/// @file
/// Serialized (type-agnostic) endpoints for tools that move samples without decoding them: the
/// recorder and the player. A raw endpoint matches typed endpoints by topic and type name and
/// hands over the CDR payload exactly as Fast DDS serialized it, 4-byte encapsulation header
/// included. Within one participant a type name is used either by typed or by raw endpoints:
/// creating the other kind fails with an error that says so (use a second participant).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"

namespace hpt::framework {

/// A HumanPT topic with its wire type's DDS name ("hpt::msg::TobState").
struct TopicInfo {
  Topic topic;
  std::string type_name;
};

/// Every topic of topics.h with its type.
const std::vector<TopicInfo>& AllTopics();

/// The type names of every registered wire type.
std::vector<std::string> RegisteredTypeNames();


/// Publishes CDR payloads on a topic under a type name.
class RawPublisher {
 public:
  /// Errors: the participant refuses the topic (e.g. the name is already registered in this
  /// participant with another type: the message names both types).
  static Expected<std::unique_ptr<RawPublisher>> Create(std::shared_ptr<Participant> participant,
                                                        const std::string& topic_name, const std::string& type_name,
                                                        const RawQos& qos, std::size_t max_payload_bytes = 4u << 20);
  ~RawPublisher();
  /// Sends one payload (with its encapsulation header). Errors: empty or oversize payload.
  Status Publish(std::span<const std::uint8_t> cdr);
  int matched() const;
  bool WaitForMatch(int count, TimeNs timeout_ns) const;

 private:
  explicit RawPublisher(std::unique_ptr<internal::WriterHandle> h) : handle_(std::move(h)) {}
  std::unique_ptr<internal::WriterHandle> handle_;
};

/// Receives CDR payloads of a topic; the handler runs on a Fast DDS thread.
class RawSubscriber {
 public:
  using Handler = std::function<void(std::span<const std::uint8_t> cdr, const SampleMeta& meta)>;
  static Expected<std::unique_ptr<RawSubscriber>> Create(std::shared_ptr<Participant> participant,
                                                         const std::string& topic_name, const std::string& type_name,
                                                         const RawQos& qos, Handler handler,
                                                         std::size_t max_payload_bytes = 4u << 20);
  ~RawSubscriber();
  int matched() const;
  bool WaitForMatch(int count, TimeNs timeout_ns) const;
  std::uint64_t received() const;

 private:
  explicit RawSubscriber(std::unique_ptr<internal::ReaderHandle> h) : handle_(std::move(h)) {}
  std::unique_ptr<internal::ReaderHandle> handle_;
};

}  // namespace hpt::framework
