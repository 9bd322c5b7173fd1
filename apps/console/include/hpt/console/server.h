#pragma once
/// @file
/// hpt_console's web server (civetweb): static files (the console's page) and the Foxglove
/// WebSocket protocol (foxglove.h) on one port.
///
/// Threads. civetweb's worker threads serve HTTP requests and read each WebSocket; every
/// WebSocket connection has its own sender thread and queue, so that a slow browser only ever
/// slows its own sender. Publish() (called on DDS listener threads) never blocks on a socket: it
/// appends to each subscribed connection's queue under that connection's mutex and returns.
/// Latest-only channels (images, the whole-path scene) keep one undelivered message per
/// connection: a newer one replaces it and the replaced one is counted (dropped images,
/// superseded others). Other message data queues up to
/// `queue_bytes` per connection; beyond that the oldest is dropped and counted. JSON messages
/// (status, parameter values, advertisements) and service responses go ahead of all data and are
/// never dropped.
///
/// Pacing. A latest-only message that leaves the sender sits in the kernel's socket buffers and
/// the browser's before the page sees it: megabytes, tens of images, through which every later
/// status and parameter answer waits when the page falls behind. A client that sends `hpt.ready`
/// (foxglove.h ReadyOp) for a latest-only subscription is from then on sent that subscription's
/// messages only against its hpt.ready credits (one per id named, at most 4 outstanding): the
/// console's page grants one when it subscribes and one per image it has drawn, so a page that
/// draws slowly (a loaded machine, a hidden tab) is sent images at the rate it draws them and
/// its answers wait behind at most one. An hpt.ready for an unknown subscription or one of
/// another channel is refused with a status (level 2) naming it.
///
/// Errors: a malformed client message gets a status message (level 2) naming what is wrong and
/// changes nothing; the connection stays open. A subscription to an unknown channel or with an
/// id already in use is refused the same way.
///
/// Access. Every WebSocket and GET /api/stats must carry the session token (`?token=...`, see
/// ServerOptions::token): a WebSocket without it or with another one is answered with one status
/// message (level 2, "session token ...") and closed (code 1008, policy violation) before any
/// advertisement; /api/stats answers 403. A WebSocket upgrade or /api/stats whose `Origin`
/// header is neither the console's own page (`http://` or `https://` + the request's Host) nor one of
/// ServerOptions::allowed_origins is refused with HTTP 403 naming the Origin; a client that sends
/// no Origin (not a browser: the Foxglove desktop app, scripts) is not checked.
///
/// Control. One connection at a time controls: the first one admitted, or the one that calls
/// the service `console/take_control`; when it closes, the oldest remaining connection takes
/// over. Each connection is told by a status message with id `hpt.control` (level 0 "control:
/// ...", level 1 "read-only: ..."). A read-only connection may subscribe and read parameters;
/// its setParameters is refused with a status (level 2, "... read-only ...") and its service
/// calls (except console/take_control) with a serviceCallFailure.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hpt/console/foxglove.h"
#include "hpt/core/expected.h"

struct mg_context;
struct mg_connection;

namespace hpt::console {

/// What the server asks of the DDS side (bridge.h). Called on civetweb's worker threads.
class ConsoleHandler {
 public:
  virtual ~ConsoleHandler() = default;
  /// The reported values of `names` (empty: all); unknown names are left out.
  virtual std::vector<Parameter> GetParameters(const std::vector<std::string>& names) = 0;
  /// Requests the values and returns what the components report back (read back, not echoed).
  /// Errors: an unknown name or a value out of range (nothing is requested then), no component
  /// answering, a component refusing.
  virtual Expected<std::vector<Parameter>> SetParameters(const std::vector<Parameter>& parameters) = 0;
  /// Runs service `service_id` with a JSON request; returns the JSON response.
  virtual Expected<std::string> CallService(std::uint32_t service_id, const std::string& request) = 0;
  /// The JSON body of GET /api/stats beyond the connections (the bridge's counts).
  virtual nlohmann::json StatsJson() = 0;
};

struct ServerOptions {
  /// Address to listen on: 127.0.0.1 by default (this host only).
  std::string address = "127.0.0.1";
  /// TCP port; 0 picks a free one (see ConsoleServer::port()).
  int port = 8765;
  /// Folder of the page (index.html, console.js, ...).
  std::string web_root;
  /// Per connection: bytes of queued message data (not images) before the oldest is dropped.
  std::size_t queue_bytes = 4u << 20;
  /// Largest client message accepted, bytes; a longer one is refused with a status message.
  std::size_t max_client_message_bytes = 1u << 20;
  /// civetweb worker threads (each open WebSocket holds one).
  int threads = 16;
  /// The session token every WebSocket and /api/stats must present as `?token=`; 8 to 128
  /// characters of [A-Za-z0-9._~-] (hpt_console draws 32 hex digits from /dev/urandom).
  std::string token;
  /// Browser origins allowed besides the console's own page, e.g. "https://app.foxglove.dev".
  std::vector<std::string> allowed_origins;
  /// TLS: a PEM file with the server's certificate (chain) and then its unencrypted private key
  /// (CheckTlsPem); the port then serves https and wss only, TLS 1.2 and later. Empty: http, ws.
  std::string tls_pem;
  /// With tls_pem: the path of the module hpt_openssl3_compat (apps/console/src/
  /// openssl3_compat.cc), loaded before civetweb starts TLS: civetweb 1.15 needs it with OpenSSL
  /// 3. hpt_console passes the one it was built with.
  std::string openssl_compat_module;
  /// Every invalid field (kInvalidConfig), each named with its value.
  Status Validate() const;
};

/// The service every connection may call to take control (server.h "Control").
inline constexpr const char* kTakeControlService = "console/take_control";
/// Its id (the bridge's services use small ids).
inline constexpr std::uint32_t kTakeControlServiceId = 1000;

/// 32 hex digits from /dev/urandom. Errors: kIoError when it cannot be read.
Expected<std::string> RandomToken();

/// Checks a TLS PEM file (ServerOptions::tls_pem) with OpenSSL as the server would use it: a
/// certificate chain, a private key that is the certificate's, and the certificate valid now.
/// Errors name the file and the problem: kNotFound (no such file), kIoError (unreadable),
/// kInvalidConfig (no certificate, no key or an encrypted one, a key of another certificate,
/// expired or not yet valid; with OpenSSL's reason where it gives one).
Status CheckTlsPem(const std::string& pem_path);

/// One connection's counts (GET /api/stats, and the console's own status channel).
struct ConnectionStats {
  std::uint64_t id = 0;
  std::string remote;
  std::uint64_t sent_messages = 0;
  std::uint64_t sent_bytes = 0;
  std::uint64_t dropped_images = 0;   ///< images replaced before they were sent (latest-only)
  std::uint64_t superseded = 0;       ///< other latest-only messages replaced before they were sent
  std::uint64_t dropped_queued = 0;   ///< other messages dropped at the queue limit
  std::uint64_t refused_requests = 0; ///< client messages answered with an error status
  int subscriptions = 0;
  bool controls = false;              ///< this connection may set parameters and call services
};

class ConsoleServer {
 public:
  /// Starts listening. Errors: invalid options (kInvalidConfig), civetweb without WebSocket
  /// support (or TLS, with tls_pem), the port in use or the address not local (kIoError naming
  /// address and port), a missing web root (kNotFound); with tls_pem, CheckTlsPem's errors and an
  /// openssl_compat_module that does not load (kNotFound, with the loader's reason).
  static Expected<std::unique_ptr<ConsoleServer>> Start(const ServerOptions& options, ConsoleHandler* handler);
  ~ConsoleServer();
  ConsoleServer(const ConsoleServer&) = delete;
  ConsoleServer& operator=(const ConsoleServer&) = delete;

  /// The port actually listened on.
  int port() const { return port_; }

  /// Adds a channel (its id is assigned here and returned) and advertises it to every client.
  std::uint32_t AddChannel(Channel channel);
  /// Replaces the advertised services (sent to every client, and to each new one).
  void SetServices(std::vector<Service> services);
  /// Sends `payload` to every client subscribed to `channel_id`; never blocks on a socket.
  void Publish(std::uint32_t channel_id, std::uint64_t receive_time_ns,
               std::shared_ptr<const std::vector<std::uint8_t>> payload);
  /// True when at least one client subscribes to the channel (derived topics are built only then).
  bool HasSubscribers(std::uint32_t channel_id) const;
  /// Sends changed parameter values to the clients that subscribed to them.
  void NotifyParameters(const std::vector<Parameter>& parameters);
  /// Every open connection's counts.
  std::vector<ConnectionStats> Connections() const;
  /// Sum of dropped images over every connection, closed ones included.
  std::uint64_t total_dropped_images() const;
  /// Connections refused for a missing or wrong token, or a foreign Origin, so far.
  std::uint64_t refused_connections() const { return refused_connections_.load(); }

  struct Connection;  // defined in server.cc

 private:
  ConsoleServer(const ServerOptions& options, ConsoleHandler* handler);
  static int OnWsConnect(const mg_connection* conn, void* self);
  static void OnWsReady(mg_connection* conn, void* self);
  static int OnWsData(mg_connection* conn, int bits, char* data, std::size_t len, void* self);
  static void OnWsClose(const mg_connection* conn, void* self);
  static int OnStats(mg_connection* conn, void* self);
  static int OnBeginRequest(mg_connection* conn);
  // Why `conn`'s request may not proceed ("" when it may): the Origin, then the token.
  std::string OriginRefusal(const mg_connection* conn) const;
  std::string TokenRefusal(const mg_connection* conn) const;
  // The advertised channel `id`, or null (mutex_ held).
  const Channel* FindChannel(std::uint32_t id) const;
  // Sends the control status to `c` (mutex_ held).
  void TellControl(Connection& c);
  void TakeControl(Connection& c);
  std::string ReadOnlyReason() const;  // mutex_ held
  void HandleText(Connection& c, const std::string& text);
  void HandleBinary(Connection& c, const std::vector<std::uint8_t>& frame);
  void Refuse(Connection& c, const std::string& message);

  const ServerOptions options_;
  ConsoleHandler* const handler_;
  mg_context* ctx_ = nullptr;
  int port_ = 0;
  const std::string session_id_;
  mutable std::mutex mutex_;  // connections_, channels_, services_
  std::vector<std::shared_ptr<Connection>> connections_;
  std::vector<Channel> channels_;
  std::vector<Service> services_;
  std::uint32_t next_channel_id_ = 1;
  std::uint64_t next_connection_id_ = 1;
  std::uint64_t controller_ = 0;  // id of the controlling connection, 0 none
  std::atomic<std::uint64_t> closed_dropped_images_{0};
  std::atomic<std::uint64_t> refused_connections_{0};
};

}  // namespace hpt::console
