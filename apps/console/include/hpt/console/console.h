#pragma once
/// @file
/// hpt_console in one object, for hpt_console itself and for the apps that serve the console
/// beside their own work (hpt_demo --console): its own DDS participant, the bridge (bridge.h)
/// and the web server (server.h), attached.
///
/// The participant is made from `participant` with intraprocess delivery off: the console reads
/// its own settings requests back like any other sample, across the transport, so that the
/// components' reports are what it shows. Poll() (from one thread, every 100 ms: it subscribes
/// to new topics and publishes the summary and the path) is the only call that must be made;
/// destruction stops the DDS readers first (no handler runs after), then the server.

#include <memory>
#include <string>

#include "hpt/console/bridge.h"
#include "hpt/console/server.h"
#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"

namespace hpt::console {

struct ConsoleOptions {
  framework::ParticipantConfig participant;
  BridgeConfig bridge;
  ServerOptions server;  ///< its token must be set (RandomToken)
};

class Console {
 public:
  /// Errors: the participant's (Participant::Create), the bridge's (an invalid config:
  /// kInvalidConfig) and the server's (ConsoleServer::Start: kInvalidConfig and kNotFound for
  /// bad options or files, kIoError for the port).
  static Expected<std::unique_ptr<Console>> Start(ConsoleOptions options);
  ~Console();
  Console(const Console&) = delete;
  Console& operator=(const Console&) = delete;

  void Poll() { bridge_->Poll(); }
  int port() const { return server_->port(); }
  /// The page's address with the session token: http(s)://address:port/?token=...
  std::string PageUrl() const;
  /// The Foxglove WebSocket's: ws(s)://address:port/?token=...
  std::string WebSocketUrl() const;
  ConsoleBridge& bridge() { return *bridge_; }
  ConsoleServer& server() { return *server_; }
  const framework::ParticipantConfig& participant_config() const { return options_.participant; }

 private:
  explicit Console(ConsoleOptions options) : options_(std::move(options)) {}
  ConsoleOptions options_;
  std::shared_ptr<framework::Participant> participant_;
  std::unique_ptr<ConsoleBridge> bridge_;
  std::unique_ptr<ConsoleServer> server_;
};

}  // namespace hpt::console
