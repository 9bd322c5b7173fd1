#pragma once
// Private to the framework: the only place (with the .cc files here) that names Fast DDS.
// The project's headers (and Eigen) come first: fastrtps/types declares a catch-all
// operator== that must not be visible where Eigen's templates are defined (C++20 reversed
// comparison candidates make them ambiguous otherwise).
#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace hpt::framework::internal {

namespace dds = eprosima::fastdds::dds;

/// A registered wire type.
struct TypeEntry {
  std::string name;                            // DDS type name, "hpt::msg::TobState"
  std::function<dds::TopicDataType*()> make;   // a new PubSubType
  bool plain = false;                          // bounded and plain: loans and data sharing
  bool raw = false;                            // serialized bytes (raw.h), not the typed sample
};

/// Looks a registered type up by its DDS name.
const TypeEntry* FindTypeByName(const std::string& name);

/// Registers every type object (for discovery tools); idempotent.
void RegisterAllTypeObjects();

/// QoS of a kind, as writer and reader QoS.
dds::DataWriterQos WriterQos(const RawQos& q, bool data_sharing, int depth_override);
dds::DataReaderQos ReaderQos(const RawQos& q, bool data_sharing, int depth_override);

/// Samples at least this large use data sharing by default on the `shm` profile.
constexpr std::uint32_t kDataSharingMinBytes = 64 * 1024;

/// Whether an endpoint of a plain type of `type_size_bytes` uses data sharing.
bool UseDataSharing(const ParticipantConfig& config, DataSharing requested, std::uint32_t type_size_bytes);

class ParticipantImpl : public dds::DomainParticipantListener {
 public:
  ParticipantImpl() = default;
  ~ParticipantImpl() override;

  Status Init(const ParticipantConfig& config);

  /// A topic by name (created on first use with `type`, which is registered on first use).
  /// Errors: the name is taken by another type; or the type name is registered in this
  /// participant in the other form (typed vs raw): one participant holds one TopicDataType per
  /// type name, and a raw endpoint must not be handed typed samples (nor the reverse).
  Expected<dds::Topic*> AcquireTopic(const std::string& topic_name, dds::TypeSupport type, bool raw);
  void ReleaseTopic(const std::string& topic_name);

  dds::DomainParticipant* participant() { return participant_; }
  dds::Publisher* publisher() { return publisher_; }
  dds::Subscriber* subscriber() { return subscriber_; }

  std::vector<std::string> DiscoveredLocators() const;
  std::vector<DiscoveredEndpoint> DiscoveredEndpoints() const;
  void SetEndpointObserver(std::function<void(const DiscoveredEndpoint&)> observer);
  bool WaitForParticipants(int count, TimeNs timeout_ns) const;
  void SetRefusalObserver(std::function<void(const RefusedParticipant&)> observer);
  /// A Fast DDS security error about the remote participant `guid` (the log consumer's report).
  void OnSecurityError(const std::string& guid, const std::string& message);

  // DomainParticipantListener
  void on_participant_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_publisher_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void onParticipantAuthentication(dds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override;

 private:
  void Note(const DiscoveredEndpoint& e);
  // Reports `guid` refused for `reason` once (a secured participant only).
  void Refuse(const std::string& guid, const std::string& reason);

  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;

  struct TopicSlot {
    dds::Topic* topic = nullptr;
    std::string type_name;
    int users = 0;
  };
  std::mutex topics_mutex_;
  std::map<std::string, TopicSlot> topics_;
  std::map<std::string, bool> registered_types_;  // type name -> registered as raw

  mutable std::mutex discovery_mutex_;
  mutable std::condition_variable discovery_cv_;
  std::set<std::string> remote_participants_;
  std::set<std::string> discovered_locators_;
  std::vector<DiscoveredEndpoint> endpoints_;
  std::function<void(const DiscoveredEndpoint&)> observer_;

  bool secured_ = false;
  std::string identity_ca_subject_;     // this participant's identity CA, one-line form
  std::string permissions_ca_subject_;  // and its permissions CA
  std::mutex refusal_mutex_;
  std::map<std::string, std::string> remote_names_;  // GUID -> announced name, every one seen
  std::set<std::string> refused_;                    // GUIDs already reported
  std::set<std::string> authorized_;                 // GUIDs Fast DDS authorized
  std::vector<RefusedParticipant> refusals_;         // every one, replayed to a new observer
  std::function<void(const RefusedParticipant&)> refusal_observer_;
};

/// Formats a locator as "UDPv4:[127.0.0.1]:7410".
std::string LocatorToString(const eprosima::fastrtps::rtps::Locator_t& locator);

}  // namespace hpt::framework::internal
