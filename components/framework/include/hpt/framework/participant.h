#pragma once
/// @file
/// The DDS participant of a process and its transport profiles (docs/architecture.md section 6).
///
/// One participant per process: apps create it from a ParticipantConfig and hand it to every
/// component they compose. Profiles:
///  - `shm`: shared memory only. Sends nothing on any network interface. Tests and one-host runs.
///  - `loopback`: UDPv4 bound to 127.0.0.1 only, unicast discovery to 127.0.0.1 (no multicast).
///  - `lan`: UDPv4 on the named interface addresses with unicast peers, or as a client of a Fast
///    DDS discovery server (fastdds-tools), and shared memory: the processes of one host
///    exchange their data over shared memory, UDP carries it between hosts (discovery is UDP
///    unicast throughout, so each host's own address belongs in `lan.peers` beside the others').
///    A client of a discovery server announces its endpoints without type objects (Fast DDS
///    2.9.1's server crashes on them). The only profile that leaves the host, and only to the
///    configured addresses.
/// Builtin transports are always off, so no profile sends multicast discovery. The environment
/// variable SKIP_DEFAULT_XML_FILE is set to 1 before Fast DDS is first used, so a stray
/// DEFAULT_FASTRTPS_PROFILES.xml in the working directory is never loaded.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <typeindex>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/time.h"
#include "hpt/framework/security.h"
#include "hpt/framework/topics.h"

namespace hpt::framework {

/// Transport profile names as in config files: "shm", "loopback", "lan".
enum class TransportProfile { kShm, kLoopback, kLan };
std::span<const EnumName<TransportProfile>> EnumNames(TransportProfile);

/// Settings of the `lan` profile.
struct LanConfig {
  /// IPv4 addresses of this host's interfaces to use (whitelist); at least one.
  std::vector<std::string> interfaces;
  /// Unicast discovery peers, IPv4 addresses (ports are the RTPS well-known ones).
  std::vector<std::string> peers;
  /// "ip:port" of a Fast DDS discovery server to join as a client; empty = peer-to-peer.
  std::string discovery_server;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("interfaces", &interfaces);
    a->Visit("peers", &peers);
    a->Visit("discovery_server", &discovery_server);
  }
  Status Validate() const;
};

/// How a participant is made.
struct ParticipantConfig {
  /// DDS domain id, >= 0, bounded by the port numbers it maps to (RtpsPortMapping): the highest
  /// port the participant would use (HighestRtpsPort) must be at most 65535. On `shm` that is
  /// [0, 232] (the bound Fast DDS itself enforces); on `loopback` and `lan` [0, 232] for up to
  /// 63 participants per host and [0, 231] for 64..100 (max_participants_per_host).
  int domain_id = 0;
  /// Participant name, shown by discovery tools.
  std::string name = "hpt";
  /// Transport profile.
  TransportProfile transport = TransportProfile::kShm;
  /// Shared-memory segment size, MiB, [1, 1024] (`shm`, `lan`): must hold several of the largest
  /// samples.
  int shm_segment_mib = 32;
  /// Unicast discovery probes the well-known ports of participant ids 0..N-1 on each peer
  /// address (`loopback`, `lan`), [1, 100]: at least the number of participants on one host
  /// and domain (each process has one; a test or benchmark process may have several).
  int max_participants_per_host = 32;
  /// UDP socket send and receive buffer, KiB, [64, 65536] (`loopback`, `lan`); the kernel caps
  /// it at net.core.rmem_max / wmem_max. Large enough for a burst of image fragments.
  int udp_buffer_kib = 4096;
  /// Deliver between endpoints of this process without a transport (Fast DDS intraprocess).
  /// Library-wide: the first participant of a process decides. Tests turn it off so that
  /// samples really cross shared memory.
  bool intraprocess = true;
  /// `lan` settings (ignored by other profiles).
  LanConfig lan;
  /// DDS Security (security.h): authentication, access control and encryption. Off by default.
  /// Works on every profile. A secured participant discovers and talks only to participants
  /// authenticated by the same identity CA, on the topics its permissions allow.
  SecurityConfig security;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("domain_id", &domain_id);
    a->Visit("name", &name);
    a->Visit("transport", &transport);
    a->Visit("shm_segment_mib", &shm_segment_mib);
    a->Visit("max_participants_per_host", &max_participants_per_host);
    a->Visit("udp_buffer_kib", &udp_buffer_kib);
    a->Visit("intraprocess", &intraprocess);
    a->Visit("lan", &lan);
    a->Visit("security", &security);
  }
  Status Validate() const;
};

/// The RTPS well-known port mapping (RTPS 2.2, sec. 9.6.1.1, the default values Fast DDS
/// uses): for domain d and participant id p,
///   discovery multicast  PB + DG d + d0        discovery unicast  PB + DG d + d1 + PG p
///   user multicast       PB + DG d + d2        user unicast       PB + DG d + d3 + PG p.
/// A port above 65535 makes Fast DDS 2.9 end the whole process (exit 1, "Calculated port number
/// is too high"), so ParticipantConfig::Validate refuses such a domain before Fast DDS sees it.
struct RtpsPortMapping {
  static constexpr int kPortBase = 7400;        ///< PB
  static constexpr int kDomainGain = 250;       ///< DG
  static constexpr int kParticipantGain = 2;    ///< PG
  static constexpr int kOffsetD0 = 0;           ///< discovery multicast
  static constexpr int kOffsetD1 = 10;          ///< discovery unicast
  static constexpr int kOffsetD2 = 1;           ///< user multicast
  static constexpr int kOffsetD3 = 11;          ///< user unicast
  static constexpr int kMaxPort = 65535;        ///< the highest UDP port number
};

/// The highest RTPS port number a participant made from `config` would use (RtpsPortMapping).
/// `shm`: PB + DG d + d0, the discovery multicast port that Fast DDS computes (and checks) for
/// every participant whatever its transport. `loopback`, `lan`: PB + DG d + d3 + PG (N - 1), the
/// user unicast port of the highest participant id N - 1 that unicast discovery probes, N =
/// max_participants_per_host (above the discovery unicast ports of the same ids, d1 < d3).
/// A plain computation: it does not validate the config and can exceed 65535.
std::int64_t HighestRtpsPort(const ParticipantConfig& config);

/// A DataWriter's identity: its RTPS GUID, the 12-byte GUID prefix of its participant then the
/// 4-byte entity id. All zero: unknown (not from DDS).
using WriterGuid = std::array<std::uint8_t, 16>;

/// What a subscriber learns about a sample besides its data.
struct SampleMeta {
  TimeNs source_timestamp_ns = 0;     ///< writer's wall-clock write time (Unix ns)
  TimeNs reception_timestamp_ns = 0;  ///< reader's wall-clock reception time (Unix ns)
  std::uint64_t writer_seq = 0;       ///< the writer's RTPS sequence number
  WriterGuid writer_guid{};           ///< the writer that sent the sample
};

/// Data sharing (zero-copy between processes of one host) for an endpoint.
enum class DataSharing {
  kProfileDefault,  ///< on (automatic) for plain types of 64 KiB or more (images) on `shm`;
                    ///< off for smaller types and for `loopback` and `lan`
  kAuto,            ///< Fast DDS decides: on for plain types on one host
  kOff,             ///< always through the transport
};

/// Options of a writer or reader beyond its topic's QoS kind.
struct EndpointOptions {
  DataSharing data_sharing = DataSharing::kProfileDefault;
  /// History depth override (0 = the QoS kind's default).
  int depth = 0;
  /// Durability override: TRANSIENT_LOCAL (true) or VOLATILE (false) instead of the kind's. A
  /// writer that keeps its history for late readers, a reader that asks for it (a volatile reader
  /// of that writer still gets only what is published after it matched). Empty: the kind's.
  std::optional<bool> transient_local;
  /// Readers only: called on a Fast DDS thread with the GUID of each writer that stops matching
  /// the reader (it was deleted, or its participant left or its lease expired). Empty: no call.
  std::function<void(const WriterGuid&)> on_writer_lost;
};

/// Options of an endpoint that keeps (writer) or asks for (reader) the last `depth` samples for
/// readers that match late: TRANSIENT_LOCAL with that history.
inline EndpointOptions LateReaderHistory(int depth) {
  EndpointOptions o;
  o.transient_local = true;
  o.depth = depth;
  return o;
}

/// A remote endpoint seen by discovery (for tools: recorder, doctor).
struct DiscoveredEndpoint {
  std::string topic_name;
  std::string type_name;
  bool is_writer = true;
  bool reliable = false;
  bool transient_local = false;
  std::string participant_name;
};

/// A remote participant that a secured participant refused to talk to (it sends and takes
/// nothing of it). Reported once per remote participant, with the first reason found.
struct RefusedParticipant {
  std::string guid;    ///< its RTPS GUID as Fast DDS prints it ("01.0f.3c.8a...|0.0.1.c1")
  std::string name;    ///< its announced participant name (empty if it never announced one)
  std::string reason;  ///< why, e.g. "it has no DDS Security identity (a plain participant, unauthenticated)"
};

namespace internal {
class ParticipantImpl;
class WriterImpl;
class ReaderImpl;
struct TypeEntry;
/// The registry entry of a wire type (aborts for a type that is not registered: a bug).
const TypeEntry& LookupType(std::type_index type);
}  // namespace internal

template <typename T>
class Publisher;
template <typename T>
class Subscriber;

/// A DDS domain participant. Thread-safe. Owns the DDS publisher, subscriber and topics;
/// endpoints keep it alive. Teardown follows Fast DDS's order: endpoints, then topics, the
/// publisher and subscriber, then the participant.
class Participant : public std::enable_shared_from_this<Participant> {
 public:
  /// Creates the participant. Errors: invalid config (names the field; for `security`, the file
  /// and what is wrong with it), Fast DDS refusing the participant (names the profile and
  /// domain).
  static Expected<std::shared_ptr<Participant>> Create(const ParticipantConfig& config);

  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// A typed writer on `topic`. T is a wire type from idl/ (hpt::msg::...).
  template <typename T>
  Expected<std::unique_ptr<Publisher<T>>> CreatePublisher(const Topic& topic, const EndpointOptions& options = {});

  /// A typed reader on `topic`; `handler` runs on a Fast DDS listener thread for every valid
  /// sample, with a reference valid only during the call (zero-copy for plain types).
  template <typename T>
  Expected<std::unique_ptr<Subscriber<T>>> CreateSubscriber(
      const Topic& topic, std::function<void(const T&, const SampleMeta&)> handler,
      const EndpointOptions& options = {});

  const ParticipantConfig& config() const { return config_; }

  /// Every locator announced by the remote participants and endpoints discovered so far
  /// (metatraffic and default, unicast and multicast), each as "<role> UDPv4:[127.0.0.1]:7412"
  /// or "<role> SHM:[...]:port". Two participants of one profile see each other's.
  std::vector<std::string> DiscoveredLocators() const;

  /// Remote endpoints discovered so far.
  std::vector<DiscoveredEndpoint> DiscoveredEndpoints() const;

  /// Calls `observer` (from a Fast DDS thread) for each remote endpoint discovered from now on,
  /// after replaying those already known. One observer; a new one replaces the old.
  void SetEndpointObserver(std::function<void(const DiscoveredEndpoint&)> observer);

  /// Waits until `count` remote participants are discovered or `timeout_ns` passes.
  bool WaitForParticipants(int count, TimeNs timeout_ns) const;

  /// With `security` on: calls `observer` (from a Fast DDS thread) for each remote participant
  /// refused from now on, once, with the first reason found:
  ///  - "it has no DDS Security identity ...": a plain participant (its announcement, which is
  ///    in clear, carries no identity token; Fast DDS drops it without a listener call);
  ///  - "its authentication failed ...": it announces another identity CA than this
  ///    participant's, or the handshake fails (a certificate of another CA, self-signed,
  ///    expired);
  ///  - "its permissions were refused ...": it announces another permissions CA (Fast DDS then
  ///    refuses its permissions after the handshake, saying so only in its log), or, in a process
  ///    with this one secured participant, Fast DDS logs an error about its permissions (signature,
  ///    no grant, domain not allowed).
  /// One observer; a new one replaces the old and is first called for the participants refused
  /// before. A participant without security never calls it.
  void SetRefusalObserver(std::function<void(const RefusedParticipant&)> observer);

  internal::ParticipantImpl& impl() { return *impl_; }

 private:
  Participant(ParticipantConfig config, std::unique_ptr<internal::ParticipantImpl> impl);
  ParticipantConfig config_;
  std::unique_ptr<internal::ParticipantImpl> impl_;
};

/// Reads a ParticipantConfig from a YAML file (see config/ for examples).
Expected<ParticipantConfig> LoadParticipantConfig(const std::string& path);

}  // namespace hpt::framework

#include "hpt/framework/endpoints.h"  // IWYU pragma: export
