#include "hpt/console/console.h"

namespace hpt::console {

Expected<std::unique_ptr<Console>> Console::Start(ConsoleOptions options) {
  std::unique_ptr<Console> c(new Console(std::move(options)));
  c->options_.participant.intraprocess = false;
  auto participant = framework::Participant::Create(c->options_.participant);
  if (!participant) return participant.error();
  c->participant_ = *participant;
  auto bridge = ConsoleBridge::Create(c->participant_, c->options_.bridge);
  if (!bridge) return bridge.error();
  c->bridge_ = std::move(*bridge);
  auto server = ConsoleServer::Start(c->options_.server, c->bridge_.get());
  if (!server) return server.error();
  c->server_ = std::move(*server);
  c->bridge_->Attach(c->server_.get());
  return c;
}

Console::~Console() {
  if (bridge_) bridge_->Detach();  // no DDS handler runs past here
  server_.reset();
  bridge_.reset();
}

std::string Console::PageUrl() const {
  const bool tls = !options_.server.tls_pem.empty();
  return std::string(tls ? "https" : "http") + "://" + options_.server.address + ":" + std::to_string(port()) +
         "/?token=" + options_.server.token;
}

std::string Console::WebSocketUrl() const {
  const bool tls = !options_.server.tls_pem.empty();
  return std::string(tls ? "wss" : "ws") + "://" + options_.server.address + ":" + std::to_string(port()) +
         "/?token=" + options_.server.token;
}

}  // namespace hpt::console
