#include "internal.h"  // first: see the note on include order there
#include "hpt/framework/participant.h"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <arpa/inet.h>

#include <cstdlib>
#include <regex>
#include <sstream>


namespace hpt::framework {

namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::rtps::IPLocator;
using internal::dds::DomainParticipantFactory;

std::span<const EnumName<TransportProfile>> EnumNames(TransportProfile) {
  static constexpr EnumName<TransportProfile> kNames[] = {
      {TransportProfile::kShm, "shm"}, {TransportProfile::kLoopback, "loopback"}, {TransportProfile::kLan, "lan"}};
  return kNames;
}

namespace {

bool IsIpv4(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

rtps::Locator_t UdpLocator(const std::string& ip, std::uint32_t port) {
  rtps::Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(l, ip);
  l.port = port;
  return l;
}

// Every profile: a participant announces itself (SPDP) every 100 ms for its first 2 s, then
// every 3 s. With Fast DDS's default five initial announcements (0.5 s) a participant that
// started before another sometimes first found it at the next periodic announcement: the demo's
// monitor met the world or the client 2.2 s late on two PCs, after the session had begun (4 of
// 7 runs; none in 6 with 2 s of announcements), and on shared memory a recorder matched the
// adapter's robot states 1.5 s late while the cell's processes started. The 2 s cover a cell's
// staggered start (the client starts 0.7 s after the others).
void AnnounceThroughTheStart(rtps::BuiltinAttributes* builtin) {
  builtin->discovery_config.initial_announcements.count = 20;
  builtin->discovery_config.initial_announcements.period = eprosima::fastrtps::Duration_t(0, 100'000'000);
}

// Fast DDS reads SKIP_DEFAULT_XML_FILE when its profile manager first loads; set it before that,
// and configure the library (intraprocess delivery) once per process.
void PrepareLibraryOnce(const ParticipantConfig& config) {
  static std::once_flag once;
  std::call_once(once, [&] {
    setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
    eprosima::fastrtps::LibrarySettingsAttributes lib;
    lib.intraprocess_delivery =
        config.intraprocess ? eprosima::fastrtps::INTRAPROCESS_FULL : eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(lib);
    internal::RegisterAllTypeObjects();
  });
}

// The secured participants of this process, for the security log consumer below.
std::mutex g_secured_mutex;
std::set<internal::ParticipantImpl*> g_secured;

// Fast DDS reports a remote participant whose permissions it refuses (after a successful
// authentication) only in its log, with no listener call and without naming the local
// participant. This consumer hands each security error that names a remote GUID to the secured
// participant of the process when there is exactly one (every app has one; with several the
// error cannot be attributed and is left to Fast DDS's own console line, which is kept); it
// ignores GUIDs that it has not discovered or that Fast DDS authorized.
class SecurityLogConsumer : public eprosima::fastdds::dds::LogConsumer {
 public:
  void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override {
    if (entry.kind != eprosima::fastdds::dds::Log::Kind::Error) return;
    // "Error validating remote permissions for <guid> (...)", "Error checking remote
    // participant <guid> (...)": a GUID prefix (12 hex bytes) '|' an entity id.
    static const std::regex kGuid("[0-9a-f]{2}(\\.[0-9a-f]{2}){11}\\|[0-9a-f]{1,2}(\\.[0-9a-f]{1,2}){3}");
    std::smatch m;
    if (entry.message.find("remote") == std::string::npos || !std::regex_search(entry.message, m, kGuid)) return;
    std::lock_guard<std::mutex> lock(g_secured_mutex);
    if (g_secured.size() == 1) (*g_secured.begin())->OnSecurityError(m.str(), entry.message);
  }
};

void RegisterSecured(internal::ParticipantImpl* p) {
  static std::once_flag once;
  std::call_once(once, [] { eprosima::fastdds::dds::Log::RegisterConsumer(std::make_unique<SecurityLogConsumer>()); });
  std::lock_guard<std::mutex> lock(g_secured_mutex);
  g_secured.insert(p);
}

void UnregisterSecured(internal::ParticipantImpl* p) {
  std::lock_guard<std::mutex> lock(g_secured_mutex);
  g_secured.erase(p);
}

}  // namespace

Status LanConfig::Validate() const {
  ConfigProblems p;
  for (std::size_t i = 0; i < interfaces.size(); ++i) {
    p.Check(IsIpv4(interfaces[i]), "interfaces[" + std::to_string(i) + "]", "'" + interfaces[i] + "' is not an IPv4 address");
  }
  for (std::size_t i = 0; i < peers.size(); ++i) {
    p.Check(IsIpv4(peers[i]), "peers[" + std::to_string(i) + "]", "'" + peers[i] + "' is not an IPv4 address");
  }
  if (!discovery_server.empty()) {
    const auto colon = discovery_server.rfind(':');
    const bool ok = colon != std::string::npos && IsIpv4(discovery_server.substr(0, colon)) &&
                    std::atoi(discovery_server.c_str() + colon + 1) > 0;
    p.Check(ok, "discovery_server", "'" + discovery_server + "' is not of the form ip:port");
  }
  return p.ToStatus("lan");
}

std::int64_t HighestRtpsPort(const ParticipantConfig& config) {
  using M = RtpsPortMapping;
  const std::int64_t domain_base = M::kPortBase + std::int64_t{M::kDomainGain} * config.domain_id;
  if (config.transport == TransportProfile::kShm) return domain_base + M::kOffsetD0;
  return domain_base + M::kOffsetD3 + std::int64_t{M::kParticipantGain} * (config.max_participants_per_host - 1);
}

namespace {

// The message for a domain whose ports do not fit: the value, the port and how it was computed,
// and the highest domain that fits.
std::string DomainPortProblem(const ParticipantConfig& c, std::int64_t port) {
  using M = RtpsPortMapping;
  const bool shm = c.transport == TransportProfile::kShm;
  const int top_id = c.max_participants_per_host - 1;
  const std::int64_t offsets = M::kPortBase + (shm ? M::kOffsetD0 : M::kOffsetD3 + M::kParticipantGain * top_id);
  const std::int64_t highest_domain = (M::kMaxPort - offsets) / M::kDomainGain;
  std::string profile = "?";
  for (const auto& e : EnumNames(TransportProfile{})) {
    if (e.value == c.transport) profile = std::string(e.name);
  }
  std::string how = std::to_string(M::kPortBase) + " + " + std::to_string(M::kDomainGain) + " x " + std::to_string(c.domain_id);
  if (shm) {
    how += " + " + std::to_string(M::kOffsetD0) + ": the discovery multicast port Fast DDS computes for every participant";
  } else {
    how += " + " + std::to_string(M::kOffsetD3) + " + " + std::to_string(M::kParticipantGain) + " x " + std::to_string(top_id) +
           ": the user unicast port of participant id " + std::to_string(top_id) + ", the highest of max_participants_per_host " +
           std::to_string(c.max_participants_per_host);
  }
  return ValueToString(c.domain_id) + " makes the '" + profile + "' profile use RTPS port " + std::to_string(port) + " (" +
         how + "), above " + std::to_string(M::kMaxPort) + "; the highest domain id here is " + std::to_string(highest_domain);
}

}  // namespace

Status ParticipantConfig::Validate() const {
  ConfigProblems p;
  p.Check(domain_id >= 0, "domain_id", ValueToString(domain_id) + " is negative");
  p.Check(!name.empty(), "name", "must not be empty");
  const bool participants_ok = max_participants_per_host >= 1 && max_participants_per_host <= 100;
  p.Check(participants_ok, "max_participants_per_host", ValueToString(max_participants_per_host) + " is outside [1, 100]");
  if (domain_id >= 0 && participants_ok) {
    const std::int64_t port = HighestRtpsPort(*this);
    p.Check(port <= RtpsPortMapping::kMaxPort, "domain_id", DomainPortProblem(*this, port));
  }
  p.Check(udp_buffer_kib >= 64 && udp_buffer_kib <= 65536, "udp_buffer_kib",
          ValueToString(udp_buffer_kib) + " is outside [64, 65536]");
  p.Check(shm_segment_mib >= 1 && shm_segment_mib <= 1024, "shm_segment_mib",
          ValueToString(shm_segment_mib) + " is outside [1, 1024]");
  if (transport == TransportProfile::kLan) {
    p.Check(!lan.interfaces.empty(), "lan.interfaces", "the lan profile needs at least one interface address");
    p.Check(!lan.peers.empty() || !lan.discovery_server.empty(), "lan.peers",
            "the lan profile needs unicast peers or a discovery_server (multicast is never used)");
    p.Merge("lan", lan.Validate());
  }
  p.Merge("security", security.Validate());
  return p.ToStatus("participant config");
}

Expected<ParticipantConfig> LoadParticipantConfig(const std::string& path) { return LoadConfig<ParticipantConfig>(path); }

namespace internal {

std::string LocatorToString(const rtps::Locator_t& l) {
  std::ostringstream os;
  switch (l.kind) {
    case LOCATOR_KIND_UDPv4: os << "UDPv4:[" << IPLocator::ip_to_string(l) << "]:" << l.port; break;
    case LOCATOR_KIND_UDPv6: os << "UDPv6:[" << IPLocator::ip_to_string(l) << "]:" << l.port; break;
    case LOCATOR_KIND_SHM: os << "SHM:[" << IPLocator::ip_to_string(l) << "]:" << l.port; break;
    case LOCATOR_KIND_TCPv4: os << "TCPv4:[" << IPLocator::ip_to_string(l) << "]:" << l.port; break;
    default: os << "kind" << l.kind << ":" << l.port; break;
  }
  return os.str();
}

ParticipantImpl::~ParticipantImpl() {
  UnregisterSecured(this);
  if (participant_ == nullptr) return;
  // Fast DDS's order: endpoints (already gone with their handles), topics, publisher and
  // subscriber, then the participant itself.
  participant_->set_listener(nullptr);
  {
    std::lock_guard<std::mutex> lock(topics_mutex_);
    for (auto& [name, slot] : topics_) participant_->delete_topic(slot.topic);
    topics_.clear();
  }
  if (publisher_ != nullptr) participant_->delete_publisher(publisher_);
  if (subscriber_ != nullptr) participant_->delete_subscriber(subscriber_);
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Status ParticipantImpl::Init(const ParticipantConfig& config) {
  dds::DomainParticipantQos qos;
  qos.name(config.name);
  auto& transport = qos.transport();
  transport.use_builtin_transports = false;
  auto& builtin = qos.wire_protocol().builtin;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.avoid_builtin_multicast = true;
  AnnounceThroughTheStart(&builtin);
  const char* profile = "shm";

  switch (config.transport) {
    case TransportProfile::kShm: {
      auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
      shm->segment_size(static_cast<std::uint32_t>(config.shm_segment_mib) * 1024u * 1024u);
      transport.user_transports.push_back(shm);
      break;
    }
    case TransportProfile::kLoopback: {
      profile = "loopback";
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList.push_back("127.0.0.1");
      udp->maxInitialPeersRange = static_cast<std::uint32_t>(config.max_participants_per_host);
      udp->sendBufferSize = udp->receiveBufferSize = static_cast<std::uint32_t>(config.udp_buffer_kib) * 1024u;
      transport.user_transports.push_back(udp);
      // Unicast everything to 127.0.0.1: metatraffic, initial peers (the well-known ports of
      // participant ids 0..N are probed when no port is given), and the default locator.
      builtin.metatrafficUnicastLocatorList.push_back(UdpLocator("127.0.0.1", 0));
      builtin.initialPeersList.push_back(UdpLocator("127.0.0.1", 0));
      qos.wire_protocol().default_unicast_locator_list.push_back(UdpLocator("127.0.0.1", 0));
      break;
    }
    case TransportProfile::kLan: {
      profile = "lan";
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      for (const auto& ip : config.lan.interfaces) udp->interfaceWhiteList.push_back(ip);
      udp->maxInitialPeersRange = static_cast<std::uint32_t>(config.max_participants_per_host);
      udp->sendBufferSize = udp->receiveBufferSize = static_cast<std::uint32_t>(config.udp_buffer_kib) * 1024u;
      transport.user_transports.push_back(udp);
      // Shared memory beside UDP: the processes of one host exchange their data through it (Fast
      // DDS keeps only the SHM locators of a peer on this host), UDP carries it between hosts.
      // The default (data) locators are left to the transports: SHM's, and UDP's on the listed
      // interfaces (the whitelist). Peer-to-peer discovery stays UDP unicast on the listed
      // interfaces; a client of a discovery server keeps the transports' metatraffic locators
      // too (with explicit ones of port 0 a Fast DDS 2.9 client never reaches its server).
      auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
      shm->segment_size(static_cast<std::uint32_t>(config.shm_segment_mib) * 1024u * 1024u);
      transport.user_transports.push_back(shm);
      if (config.lan.discovery_server.empty()) {
        for (const auto& ip : config.lan.interfaces) builtin.metatrafficUnicastLocatorList.push_back(UdpLocator(ip, 0));
      }
      for (const auto& ip : config.lan.peers) builtin.initialPeersList.push_back(UdpLocator(ip, 0));
      if (!config.lan.discovery_server.empty()) {
        const auto colon = config.lan.discovery_server.rfind(':');
        eprosima::fastdds::rtps::RemoteServerAttributes server;
        server.ReadguidPrefix(eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX);
        server.metatrafficUnicastLocatorList.push_back(
            UdpLocator(config.lan.discovery_server.substr(0, colon),
                       static_cast<std::uint32_t>(std::atoi(config.lan.discovery_server.c_str() + colon + 1))));
        builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
        builtin.discovery_config.m_DiscoveryServers.push_back(server);
      }
      break;
    }
  }

  if (config.security.enabled) {
    HPT_ASSIGN_OR_RETURN(const SecurityFiles files, config.security.ResolveFiles());
    for (auto& [name, value] : SecurityProperties(files)) qos.properties().properties().emplace_back(name, value);
    HPT_ASSIGN_OR_RETURN(identity_ca_subject_, CaSubjectOneLine(files.identity_ca));
    HPT_ASSIGN_OR_RETURN(permissions_ca_subject_, CaSubjectOneLine(files.permissions_ca));
    secured_ = true;
    RegisterSecured(this);
  }

  participant_ = DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(config.domain_id), qos, this, dds::StatusMask::none());
  if (participant_ == nullptr) {
    return MakeError(ErrorCode::kUnavailable,
                     std::string("Fast DDS refused a participant with the '") + profile + "' profile on domain " +
                         std::to_string(config.domain_id) +
                         (config.security.enabled ? " with security on (`tools/hpt_keys check " + config.security.keystore + " " +
                                                       config.security.enclave + "` tells which file is wrong)"
                                                 : std::string()));
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    return MakeError(ErrorCode::kInternal, "Fast DDS refused the publisher or subscriber of participant " + config.name);
  }
  return Ok();
}

Expected<dds::Topic*> ParticipantImpl::AcquireTopic(const std::string& topic_name, dds::TypeSupport type, bool raw) {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  const std::string type_name = type.get_type_name();
  if (auto reg = registered_types_.find(type_name); reg != registered_types_.end() && reg->second != raw) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "type " + type_name + " is already used by " + (reg->second ? "raw" : "typed") +
                         " endpoints of this participant; a " + (raw ? "raw" : "typed") + " endpoint on topic " +
                         topic_name + " needs a participant of its own");
  }
  auto it = topics_.find(topic_name);
  if (it != topics_.end()) {
    if (it->second.type_name != type_name) {
      return MakeError(ErrorCode::kInvalidArgument, "topic " + topic_name + " is already used with type " +
                                                        it->second.type_name + ", not " + type_name);
    }
    ++it->second.users;
    return it->second.topic;
  }
  if (!registered_types_.count(type_name)) {
    // A client of a discovery server (`lan.discovery_server`) announces its endpoints without
    // type objects: Fast DDS 2.9.1's discovery server (fast-discovery-server, the `fastdds
    // discovery` tool) dereferences a null type identifier when it builds the type of a sequence
    // it does not know from a type object, and crashes.
    if (participant_->get_qos().wire_protocol().builtin.discovery_config.discoveryProtocol == rtps::DiscoveryProtocol_t::CLIENT) {
      type->auto_fill_type_object(false);
      type->auto_fill_type_information(false);
    }
    if (type.register_type(participant_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      return MakeError(ErrorCode::kInvalidArgument, "type " + type_name + " cannot be registered (another type has this name)");
    }
    registered_types_[type_name] = raw;
  }
  dds::Topic* topic = participant_->create_topic(topic_name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    return MakeError(ErrorCode::kInvalidArgument, "Fast DDS refused topic " + topic_name + " of type " + type_name);
  }
  topics_[topic_name] = TopicSlot{topic, type_name, 1};
  return topic;
}

void ParticipantImpl::ReleaseTopic(const std::string& topic_name) {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  auto it = topics_.find(topic_name);
  if (it == topics_.end()) return;
  if (--it->second.users == 0) {
    participant_->delete_topic(it->second.topic);
    topics_.erase(it);
  }
}

void ParticipantImpl::Note(const DiscoveredEndpoint& e) {
  std::function<void(const DiscoveredEndpoint&)> observer;
  {
    std::lock_guard<std::mutex> lock(discovery_mutex_);
    endpoints_.push_back(e);
    observer = observer_;
  }
  if (observer) observer(e);
}

void ParticipantImpl::Refuse(const std::string& guid, const std::string& reason) {
  std::function<void(const RefusedParticipant&)> observer;
  RefusedParticipant r;
  {
    std::lock_guard<std::mutex> lock(refusal_mutex_);
    if (!refused_.insert(guid).second) return;  // the first reason only
    observer = refusal_observer_;
    const auto it = remote_names_.find(guid);
    r = RefusedParticipant{guid, it == remote_names_.end() ? std::string() : it->second, reason};
    refusals_.push_back(r);
  }
  if (observer) observer(r);
}

void ParticipantImpl::SetRefusalObserver(std::function<void(const RefusedParticipant&)> observer) {
  std::vector<RefusedParticipant> known;
  {
    std::lock_guard<std::mutex> lock(refusal_mutex_);
    refusal_observer_ = observer;
    known = refusals_;
  }
  if (observer) {
    for (const auto& r : known) observer(r);
  }
}

void ParticipantImpl::OnSecurityError(const std::string& guid, const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(refusal_mutex_);
    if (!remote_names_.count(guid) || authorized_.count(guid)) return;  // not discovered here, or accepted
  }
  Refuse(guid, "its permissions were refused (" + message + ")");
}

void ParticipantImpl::onParticipantAuthentication(dds::DomainParticipant*, rtps::ParticipantAuthenticationInfo&& info) {
  std::ostringstream guid;
  guid << info.guid;
  if (info.status == rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
    std::lock_guard<std::mutex> lock(refusal_mutex_);
    authorized_.insert(guid.str());
    return;
  }
  Refuse(guid.str(),
         "its authentication failed (its certificate is not signed by this participant's identity CA, or is not valid)");
}

void ParticipantImpl::on_participant_discovery(dds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) {
  std::ostringstream guid;
  guid << info.info.m_guid;
  if (secured_ && info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
    {
      std::lock_guard<std::mutex> lock(refusal_mutex_);
      remote_names_[guid.str()] = info.info.m_participantName.to_string();
    }
    // Its announcement (SPDP) is in clear, but without an identity token no handshake starts:
    // Fast DDS drops it silently.
    if (info.info.identity_token_.class_id().empty()) {
      Refuse(guid.str(), "it has no DDS Security identity (a plain participant, unauthenticated)");
    }
    // The CAs it announces (identity token "dds.ca.sn", permissions token "dds.perm_ca.sn"):
    // another identity CA fails the handshake; another permissions CA, which Fast DDS compares
    // after the handshake and reports only in its log, refuses its permissions.
    auto announced = [](const auto& token, const char* name) {
      for (const auto& property : token.properties()) {
        if (property.name() == name) return property.value();
      }
      return std::string();
    };
    const std::string identity_ca = announced(info.info.identity_token_, "dds.ca.sn");
    const std::string permissions_ca = announced(info.info.permissions_token_, "dds.perm_ca.sn");
    if (!identity_ca.empty() && identity_ca != identity_ca_subject_) {
      Refuse(guid.str(), "its authentication failed: its certificate comes from another identity CA ('" + identity_ca +
                             "', not '" + identity_ca_subject_ + "')");
    } else if (!permissions_ca.empty() && permissions_ca != permissions_ca_subject_) {
      Refuse(guid.str(), "its permissions were refused: they come from another permissions CA ('" + permissions_ca +
                             "', not '" + permissions_ca_subject_ + "')");
    }
  }
  std::lock_guard<std::mutex> lock(discovery_mutex_);
  if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
    remote_participants_.insert(guid.str());
    for (const auto& l : info.info.metatraffic_locators.unicast) discovered_locators_.insert("metatraffic unicast " + LocatorToString(l));
    for (const auto& l : info.info.metatraffic_locators.multicast) discovered_locators_.insert("metatraffic multicast " + LocatorToString(l));
    for (const auto& l : info.info.default_locators.unicast) discovered_locators_.insert("default unicast " + LocatorToString(l));
    for (const auto& l : info.info.default_locators.multicast) discovered_locators_.insert("default multicast " + LocatorToString(l));
  } else if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT ||
             info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
    remote_participants_.erase(guid.str());
  }
  discovery_cv_.notify_all();
}

void ParticipantImpl::on_publisher_discovery(dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) {
  if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
  {
    std::lock_guard<std::mutex> lock(discovery_mutex_);
    for (const auto& l : info.info.remote_locators().unicast) discovered_locators_.insert("writer unicast " + LocatorToString(l));
    for (const auto& l : info.info.remote_locators().multicast) discovered_locators_.insert("writer multicast " + LocatorToString(l));
  }
  DiscoveredEndpoint e;
  e.topic_name = info.info.topicName().to_string();
  e.type_name = info.info.typeName().to_string();
  e.is_writer = true;
  e.reliable = info.info.m_qos.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS;
  e.transient_local = info.info.m_qos.m_durability.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  Note(e);
}

void ParticipantImpl::on_subscriber_discovery(dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) {
  if (info.status != rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
  {
    std::lock_guard<std::mutex> lock(discovery_mutex_);
    for (const auto& l : info.info.remote_locators().unicast) discovered_locators_.insert("reader unicast " + LocatorToString(l));
    for (const auto& l : info.info.remote_locators().multicast) discovered_locators_.insert("reader multicast " + LocatorToString(l));
  }
  DiscoveredEndpoint e;
  e.topic_name = info.info.topicName().to_string();
  e.type_name = info.info.typeName().to_string();
  e.is_writer = false;
  e.reliable = info.info.m_qos.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS;
  e.transient_local = info.info.m_qos.m_durability.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  Note(e);
}

std::vector<std::string> ParticipantImpl::DiscoveredLocators() const {
  std::lock_guard<std::mutex> lock(discovery_mutex_);
  return {discovered_locators_.begin(), discovered_locators_.end()};
}

std::vector<DiscoveredEndpoint> ParticipantImpl::DiscoveredEndpoints() const {
  std::lock_guard<std::mutex> lock(discovery_mutex_);
  return endpoints_;
}

void ParticipantImpl::SetEndpointObserver(std::function<void(const DiscoveredEndpoint&)> observer) {
  std::vector<DiscoveredEndpoint> known;
  {
    std::lock_guard<std::mutex> lock(discovery_mutex_);
    observer_ = observer;
    known = endpoints_;
  }
  if (observer) {
    for (const auto& e : known) observer(e);
  }
}

bool ParticipantImpl::WaitForParticipants(int count, TimeNs timeout_ns) const {
  std::unique_lock<std::mutex> lock(discovery_mutex_);
  return discovery_cv_.wait_for(lock, std::chrono::nanoseconds(timeout_ns),
                                [&] { return static_cast<int>(remote_participants_.size()) >= count; });
}

}  // namespace internal

Participant::Participant(ParticipantConfig config, std::unique_ptr<internal::ParticipantImpl> impl)
    : config_(std::move(config)), impl_(std::move(impl)) {}

Participant::~Participant() = default;

Expected<std::shared_ptr<Participant>> Participant::Create(const ParticipantConfig& config) {
  HPT_TRY(config.Validate());
  PrepareLibraryOnce(config);
  auto impl = std::make_unique<internal::ParticipantImpl>();
  HPT_TRY(impl->Init(config));
  return std::shared_ptr<Participant>(new Participant(config, std::move(impl)));
}

std::vector<std::string> Participant::DiscoveredLocators() const { return impl_->DiscoveredLocators(); }
std::vector<DiscoveredEndpoint> Participant::DiscoveredEndpoints() const { return impl_->DiscoveredEndpoints(); }
void Participant::SetEndpointObserver(std::function<void(const DiscoveredEndpoint&)> observer) {
  impl_->SetEndpointObserver(std::move(observer));
}
bool Participant::WaitForParticipants(int count, TimeNs timeout_ns) const {
  return impl_->WaitForParticipants(count, timeout_ns);
}
void Participant::SetRefusalObserver(std::function<void(const RefusedParticipant&)> observer) {
  impl_->SetRefusalObserver(std::move(observer));
}

}  // namespace hpt::framework
