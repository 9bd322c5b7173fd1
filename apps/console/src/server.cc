#include "hpt/console/server.h"

#include <civetweb.h>
#include <dlfcn.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <cstring>

#include <algorithm>
#include <cctype>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>
#include <utility>

#include "hpt/core/config.h"
#include "hpt/core/time.h"

namespace hpt::console {

using nlohmann::json;

namespace {
// civetweb's feature bits (mg_check_feature): WebSocket and TLS.
constexpr unsigned kFeatureWebSocket = 16;
constexpr unsigned kFeatureTls = 2;
// After this many queued messages in a row the sender sends a waiting image (and vice versa).
constexpr int kQueueBurst = 8;
// A paced subscription's most messages in flight, however many hpt.ready a client sends.
constexpr int kMaxReadyCredits = 4;
// WebSocket close code for a refused token (RFC 6455: policy violation).
constexpr int kClosePolicyViolation = 1008;

bool TokenCharsOk(const std::string& t) {
  return std::all_of(t.begin(), t.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '.' || ch == '_' || ch == '~' || ch == '-';
  });
}

std::string Lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// Constant-time comparison (the time taken does not tell how much of a guess was right).
bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || b.empty()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned>(static_cast<unsigned char>(a[i] ^ b[i]));
  return diff == 0;
}

bool IsWebSocketUpgrade(const mg_connection* conn) {
  const char* upgrade = mg_get_header(conn, "Upgrade");
  return upgrade != nullptr && Lower(upgrade) == "websocket";
}

const char* kControlId = "hpt.control";
}  // namespace

Status ServerOptions::Validate() const {
  ConfigProblems p;
  p.Check(token.size() >= 8 && token.size() <= 128 && TokenCharsOk(token), "token",
          "'" + token + "' is not 8 to 128 characters of [A-Za-z0-9._~-]");
  p.Check(port >= 0 && port <= 65535, "port", std::to_string(port) + " is outside [0, 65535]");
  p.Check(threads >= 2, "threads", std::to_string(threads) + " is below 2");
  for (std::size_t i = 0; i < allowed_origins.size(); ++i) {
    const std::string& o = allowed_origins[i];
    p.Check((o.rfind("http://", 0) == 0 || o.rfind("https://", 0) == 0) && o.find('/', o.find("//") + 2) == std::string::npos,
            "allowed_origins[" + std::to_string(i) + "]", "'" + o + "' is not an origin (http[s]://host[:port])");
  }
  return p.ToStatus("console server options");
}

Expected<std::string> RandomToken() {
  std::ifstream in("/dev/urandom", std::ios::binary);
  unsigned char bytes[16];
  if (!in.read(reinterpret_cast<char*>(bytes), sizeof bytes)) {
    return MakeError(ErrorCode::kIoError, "cannot read 16 bytes from /dev/urandom for the session token");
  }
  static const char* kHex = "0123456789abcdef";
  std::string t;
  for (unsigned char b : bytes) {
    t += kHex[b >> 4];
    t += kHex[b & 15];
  }
  return t;
}

namespace {

// OpenSSL's reasons for the last failure (its error queue, emptied), "; "-separated.
std::string OpenSslErrors() {
  std::string out;
  char text[256];
  while (const unsigned long e = ERR_get_error()) {
    ERR_error_string_n(e, text, sizeof text);
    out += (out.empty() ? "" : "; ") + std::string(text);
  }
  return out.empty() ? "no reason given" : out;
}

}  // namespace

Status CheckTlsPem(const std::string& pem_path) {
  const std::string what = "tls_pem '" + pem_path + "'";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(pem_path, ec)) return MakeError(ErrorCode::kNotFound, what + ": no such file");
  if (std::ifstream in(pem_path); !in) return MakeError(ErrorCode::kIoError, what + ": cannot be read");
  ERR_clear_error();
  std::unique_ptr<SSL_CTX, decltype(&SSL_CTX_free)> ctx(SSL_CTX_new(TLS_server_method()), &SSL_CTX_free);
  if (!ctx) return MakeError(ErrorCode::kIoError, "OpenSSL cannot make a TLS context: " + OpenSslErrors());
  if (SSL_CTX_use_certificate_chain_file(ctx.get(), pem_path.c_str()) != 1) {
    return MakeError(ErrorCode::kInvalidConfig, what + ": no PEM certificate (" + OpenSslErrors() + ")");
  }
  // The key: read on its own (no passphrase callback: an encrypted key fails here), then paired.
  std::unique_ptr<BIO, decltype(&BIO_free)> bio(BIO_new_file(pem_path.c_str(), "r"), &BIO_free);
  std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)> key(
      bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, [](char*, int, int, void*) { return 0; }, nullptr) : nullptr,
      &EVP_PKEY_free);
  if (!key) {
    return MakeError(ErrorCode::kInvalidConfig,
                     what + ": no unencrypted PEM private key after the certificate (" + OpenSslErrors() + ")");
  }
  if (SSL_CTX_use_PrivateKey(ctx.get(), key.get()) != 1 || SSL_CTX_check_private_key(ctx.get()) != 1) {
    return MakeError(ErrorCode::kInvalidConfig, what + ": the private key is not the certificate's (" + OpenSslErrors() + ")");
  }
  const X509* cert = SSL_CTX_get0_certificate(ctx.get());
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) < 0) {
    return MakeError(ErrorCode::kInvalidConfig, what + ": the certificate has expired");
  }
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) > 0) {
    return MakeError(ErrorCode::kInvalidConfig, what + ": the certificate is not valid yet");
  }
  return Ok();
}

struct ConsoleServer::Connection {
  struct Item {
    std::string text;  // a JSON message, or empty for binary
    std::vector<std::uint8_t> binary;  // a ready binary frame (service responses)
    std::uint32_t channel = 0;
    std::uint32_t subscription = 0;
    std::uint64_t time_ns = 0;
    std::shared_ptr<const std::vector<std::uint8_t>> payload;  // message data
    std::size_t Bytes() const { return text.size() + binary.size() + (payload ? payload->size() : 0); }
  };

  mg_connection* conn = nullptr;
  std::uint64_t id = 0;
  std::string remote;
  std::mutex m;  // everything below
  std::condition_variable cv;
  bool closed = false;
  std::deque<Item> control;  // JSON messages and service responses: sent before any data
  std::deque<Item> queue;    // message data of the other channels
  std::size_t queued_bytes = 0;
  std::map<std::uint32_t, Item> latest;  // by channel
  std::uint32_t last_latest_channel = 0;
  // Paced latest-only channels (hpt.ready): channel -> messages the client still takes.
  std::map<std::uint32_t, int> credits;
  std::map<std::uint32_t, std::uint32_t> subs;        // subscription id -> channel
  std::map<std::uint32_t, std::uint32_t> by_channel;  // channel -> subscription id
  bool all_parameters = false;
  std::set<std::string> parameters;
  ConnectionStats stats;
  std::string fragments;  // an unfinished fragmented message
  int fragment_opcode = 0;
  std::thread sender;

  // m held.
  void Enqueue(Item item, std::size_t limit) {
    queued_bytes += item.Bytes();
    queue.push_back(std::move(item));
    while (queued_bytes > limit && queue.size() > 1) {
      queued_bytes -= queue.front().Bytes();
      queue.pop_front();
      ++stats.dropped_queued;
    }
    cv.notify_one();
  }
  // Control messages are few and small; they are never dropped.
  void EnqueueControl(Item item) {
    control.push_back(std::move(item));
    cv.notify_one();
  }
  void EnqueueText(std::string text, std::size_t) {
    Item i;
    i.text = std::move(text);
    EnqueueControl(std::move(i));
  }

  // m held. The next latest-only channel (round robin) whose message may go now: unpaced, or
  // paced with a credit left; latest.end() if none.
  std::map<std::uint32_t, Item>::iterator NextLatest() {
    auto sendable = [&](std::uint32_t channel) {
      auto c = credits.find(channel);
      return c == credits.end() || c->second > 0;
    };
    for (auto it = latest.upper_bound(last_latest_channel); it != latest.end(); ++it) {
      if (sendable(it->first)) return it;
    }
    for (auto it = latest.begin(); it != latest.end() && it->first <= last_latest_channel; ++it) {
      if (sendable(it->first)) return it;
    }
    return latest.end();
  }

  void SendLoop() {
    int burst = 0;
    for (;;) {
      Item item;
      {
        std::unique_lock<std::mutex> lock(m);
        cv.wait(lock, [&] { return closed || !control.empty() || !queue.empty() || NextLatest() != latest.end(); });
        if (closed) return;
        const auto next_latest = NextLatest();
        const bool take_latest = next_latest != latest.end() && (queue.empty() || burst >= kQueueBurst);
        if (!control.empty()) {
          item = std::move(control.front());
          control.pop_front();
        } else if (take_latest) {
          last_latest_channel = next_latest->first;
          item = std::move(next_latest->second);
          latest.erase(next_latest);
          if (auto c = credits.find(item.channel); c != credits.end()) --c->second;
          burst = 0;
        } else {
          item = std::move(queue.front());
          queue.pop_front();
          queued_bytes -= item.Bytes();
          ++burst;
        }
        if (item.payload) {
          auto s = subs.find(item.subscription);
          if (s == subs.end() || s->second != item.channel) continue;  // unsubscribed meanwhile
        }
      }
      int written = 0;
      std::size_t bytes = 0;
      if (!item.text.empty()) {
        bytes = item.text.size();
        written = mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, item.text.data(), item.text.size());
      } else {
        std::vector<std::uint8_t> frame = item.payload
                                              ? MessageDataFrame(item.subscription, item.time_ns, *item.payload)
                                              : std::move(item.binary);
        bytes = frame.size();
        written = mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_BINARY, reinterpret_cast<const char*>(frame.data()),
                                     frame.size());
      }
      std::lock_guard<std::mutex> lock(m);
      if (written <= 0) {
        closed = true;  // the peer went away; the close handler ends the connection
        return;
      }
      ++stats.sent_messages;
      stats.sent_bytes += bytes;
    }
  }
};

ConsoleServer::ConsoleServer(const ServerOptions& options, ConsoleHandler* handler)
    : options_(options), handler_(handler), session_id_(std::to_string(MonotonicNowNs())) {}

Expected<std::unique_ptr<ConsoleServer>> ConsoleServer::Start(const ServerOptions& options, ConsoleHandler* handler) {
  HPT_DEMAND(handler != nullptr, "ConsoleServer needs a handler");
  HPT_TRY(options.Validate());
  if (!std::filesystem::is_regular_file(std::filesystem::path(options.web_root) / "index.html")) {
    return MakeError(ErrorCode::kNotFound, "web root '" + options.web_root + "' has no index.html");
  }
  const bool tls = !options.tls_pem.empty();
  if (tls) {
    HPT_TRY(CheckTlsPem(options.tls_pem));
    // Before civetweb loads OpenSSL (openssl3_compat.cc); loading it twice is harmless.
    if (!options.openssl_compat_module.empty() &&
        dlopen(options.openssl_compat_module.c_str(), RTLD_NOW | RTLD_GLOBAL) == nullptr) {
      return MakeError(ErrorCode::kNotFound, "openssl_compat_module '" + options.openssl_compat_module +
                                                 "' (for TLS with OpenSSL 3) does not load: " + dlerror());
    }
  }
  mg_init_library(kFeatureWebSocket | (tls ? kFeatureTls : 0u));
  if (mg_check_feature(kFeatureWebSocket) == 0) {
    return MakeError(ErrorCode::kUnavailable, "this civetweb library was built without WebSocket support");
  }
  if (tls && mg_check_feature(kFeatureTls) == 0) {
    return MakeError(ErrorCode::kUnavailable, "this civetweb library was built without TLS support");
  }
  std::unique_ptr<ConsoleServer> s(new ConsoleServer(options, handler));
  // A port ending in "s" is civetweb's TLS port.
  const std::string ports = options.address + ":" + std::to_string(options.port) + (tls ? "s" : "");
  const std::string threads = std::to_string(options.threads);
  std::vector<const char*> opts = {"listening_ports", ports.c_str(),
                                   "document_root", options.web_root.c_str(),
                                   "enable_directory_listing", "no",
                                   "num_threads", threads.c_str(),
                                   "enable_websocket_ping_pong", "yes",
                                   "websocket_timeout_ms", "10000"};
  if (tls) {
    // TLS 1.2 and later (civetweb's ssl_protocol_version 4).
    opts.insert(opts.end(), {"ssl_certificate", options.tls_pem.c_str(), "ssl_protocol_version", "4"});
  }
  opts.push_back(nullptr);
  mg_callbacks callbacks{};
  callbacks.log_message = [](const mg_connection*, const char*) { return 1; };  // errors come back as a null context
  callbacks.begin_request = &ConsoleServer::OnBeginRequest;
  s->ctx_ = mg_start(&callbacks, s.get(), opts.data());
  if (s->ctx_ == nullptr) {
    return MakeError(ErrorCode::kIoError, "cannot listen on " + ports + " (address not local, or the port in use)");
  }
  mg_server_port sp[4];
  const int n = mg_get_server_ports(s->ctx_, 4, sp);
  s->port_ = n > 0 ? sp[0].port : options.port;
  static const char* kProtocols[] = {"foxglove.websocket.v1"};
  static mg_websocket_subprotocols subprotocols{1, kProtocols};
  mg_set_websocket_handler_with_subprotocols(s->ctx_, "/", &subprotocols, &ConsoleServer::OnWsConnect,
                                             &ConsoleServer::OnWsReady, &ConsoleServer::OnWsData,
                                             &ConsoleServer::OnWsClose, s.get());
  mg_set_request_handler(s->ctx_, "/api/stats", &ConsoleServer::OnStats, s.get());
  return s;
}

ConsoleServer::~ConsoleServer() {
  if (ctx_ != nullptr) mg_stop(ctx_);  // closes every connection (their close handlers join the senders)
}

int ConsoleServer::OnWsConnect(const mg_connection* conn, void*) {
  const mg_request_info* ri = mg_get_request_info(conn);
  if (ri->acceptedWebSocketSubprotocol == nullptr ||
      std::string_view(ri->acceptedWebSocketSubprotocol) != kSubprotocol) {
    return 1;  // refused: the client does not speak foxglove.websocket.v1
  }
  return 0;
}

std::string ConsoleServer::OriginRefusal(const mg_connection* conn) const {
  const char* origin = mg_get_header(conn, "Origin");
  if (origin == nullptr) return "";  // not a browser
  const std::string o = Lower(origin);
  const char* host = mg_get_header(conn, "Host");
  if (host != nullptr && (o == "http://" + Lower(host) || o == "https://" + Lower(host))) return "";
  for (const auto& a : options_.allowed_origins) {
    if (o == Lower(a)) return "";
  }
  return "Origin '" + std::string(origin) + "' is not allowed: only the console's own page (http://" +
         (host != nullptr ? std::string(host) : std::string("<host>")) + ") and --allow-origin values may connect";
}

std::string ConsoleServer::TokenRefusal(const mg_connection* conn) const {
  const mg_request_info* ri = mg_get_request_info(conn);
  char given[256];
  const int n = ri->query_string == nullptr
                    ? -1
                    : mg_get_var(ri->query_string, std::strlen(ri->query_string), "token", given, sizeof given);
  if (n < 0) return "session token missing: open the address hpt_console printed at start (with ?token=...)";
  if (!SameToken(std::string(given, static_cast<std::size_t>(n)), options_.token)) {
    return "session token wrong: open the address hpt_console printed at start (with ?token=...)";
  }
  return "";
}

int ConsoleServer::OnBeginRequest(mg_connection* conn) {
  auto* self = static_cast<ConsoleServer*>(mg_get_user_data(mg_get_context(conn)));
  const mg_request_info* ri = mg_get_request_info(conn);
  const bool stats = ri->local_uri != nullptr && std::string_view(ri->local_uri) == "/api/stats";
  if (!stats && !IsWebSocketUpgrade(conn)) return 0;  // the page's static files
  std::string why = self->OriginRefusal(conn);
  // A WebSocket with a wrong token is admitted and told (OnWsReady); /api/stats is refused here.
  if (why.empty() && stats) why = self->TokenRefusal(conn);
  if (why.empty()) return 0;
  ++self->refused_connections_;
  const std::string body = json{{"error", why}}.dump();
  mg_printf(conn,
            "HTTP/1.1 403 Forbidden\r\nContent-Type: application/json\r\nContent-Length: %zu\r\n"
            "Connection: close\r\n\r\n",
            body.size());
  mg_write(conn, body.data(), body.size());
  return 403;
}

void ConsoleServer::OnWsReady(mg_connection* conn, void* self_ptr) {
  auto* self = static_cast<ConsoleServer*>(self_ptr);
  if (const std::string why = self->TokenRefusal(conn); !why.empty()) {
    // Told, then closed: no advertisement, no data. (No user data: OnWsData ends the connection.)
    ++self->refused_connections_;
    const std::string status = StatusJson(2, "refused: " + why);
    mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, status.data(), status.size());
    std::string close;
    close += static_cast<char>(kClosePolicyViolation >> 8);
    close += static_cast<char>(kClosePolicyViolation & 0xff);
    close += why.substr(0, 120);  // a close frame's payload is at most 125 bytes
    mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE, close.data(), close.size());
    return;
  }
  auto c = std::make_shared<Connection>();
  c->conn = conn;
  const mg_request_info* ri = mg_get_request_info(conn);
  c->remote = std::string(ri->remote_addr) + ":" + std::to_string(ri->remote_port);
  {
    std::lock_guard<std::mutex> lock(self->mutex_);
    c->id = self->next_connection_id_++;
    c->stats.id = c->id;
    c->stats.remote = c->remote;
    std::lock_guard<std::mutex> cl(c->m);
    c->EnqueueText(ServerInfoJson("hpt_console", {"parameters", "parametersSubscribe", "services"}, self->session_id_),
                   self->options_.queue_bytes);
    c->EnqueueText(AdvertiseJson(self->channels_), self->options_.queue_bytes);
    if (!self->services_.empty()) c->EnqueueText(AdvertiseServicesJson(self->services_), self->options_.queue_bytes);
    self->connections_.push_back(c);
  }
  {
    std::lock_guard<std::mutex> lock(self->mutex_);
    if (self->controller_ == 0) self->controller_ = c->id;
    self->TellControl(*c);
  }
  mg_set_user_connection_data(conn, c.get());
  c->sender = std::thread([c] { c->SendLoop(); });
}

int ConsoleServer::OnWsData(mg_connection* conn, int bits, char* data, std::size_t len, void* self_ptr) {
  auto* self = static_cast<ConsoleServer*>(self_ptr);
  auto* c = static_cast<Connection*>(mg_get_user_connection_data(conn));
  if (c == nullptr) return 0;
  const int opcode = bits & 0x0f;
  const bool fin = (bits & 0x80) != 0;
  if (opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
  if (opcode == MG_WEBSOCKET_OPCODE_PING || opcode == MG_WEBSOCKET_OPCODE_PONG) return 1;
  int kind = opcode;
  if (opcode == MG_WEBSOCKET_OPCODE_CONTINUATION) {
    kind = c->fragment_opcode;
  } else {
    c->fragments.clear();
    c->fragment_opcode = opcode;
  }
  if (c->fragments.size() + len > self->options_.max_client_message_bytes) {
    c->fragments.clear();
    c->fragment_opcode = 0;
    self->Refuse(*c, "a client message of more than " + std::to_string(self->options_.max_client_message_bytes) +
                         " bytes is refused");
    return 1;
  }
  c->fragments.append(data, len);
  if (!fin) return 1;
  std::string message;
  message.swap(c->fragments);
  if (kind == MG_WEBSOCKET_OPCODE_TEXT) {
    self->HandleText(*c, message);
  } else if (kind == MG_WEBSOCKET_OPCODE_BINARY) {
    self->HandleBinary(*c, std::vector<std::uint8_t>(message.begin(), message.end()));
  }
  return 1;
}

void ConsoleServer::OnWsClose(const mg_connection* conn, void* self_ptr) {
  auto* self = static_cast<ConsoleServer*>(self_ptr);
  auto* c = static_cast<Connection*>(mg_get_user_connection_data(conn));
  if (c == nullptr) return;
  std::shared_ptr<Connection> keep;
  {
    std::lock_guard<std::mutex> lock(self->mutex_);
    for (auto it = self->connections_.begin(); it != self->connections_.end(); ++it) {
      if (it->get() == c) {
        keep = *it;
        self->connections_.erase(it);
        break;
      }
    }
    if (keep && self->controller_ == keep->id) {
      // The oldest remaining connection takes over, and everyone is told.
      self->controller_ = self->connections_.empty() ? 0 : self->connections_.front()->id;
      for (auto& other : self->connections_) self->TellControl(*other);
    }
  }
  if (!keep) return;
  {
    std::lock_guard<std::mutex> lock(keep->m);
    keep->closed = true;
    keep->cv.notify_all();
  }
  if (keep->sender.joinable()) keep->sender.join();
  std::lock_guard<std::mutex> lock(keep->m);
  self->closed_dropped_images_ += keep->stats.dropped_images;
}

int ConsoleServer::OnStats(mg_connection* conn, void* self_ptr) {
  auto* self = static_cast<ConsoleServer*>(self_ptr);
  json list = json::array();
  for (const ConnectionStats& s : self->Connections()) {
    list.push_back({{"id", s.id}, {"remote", s.remote}, {"sent_messages", s.sent_messages},
                    {"sent_bytes", s.sent_bytes}, {"dropped_images", s.dropped_images},
                    {"superseded", s.superseded}, {"dropped_queued", s.dropped_queued}, {"refused_requests", s.refused_requests},
                    {"subscriptions", s.subscriptions}, {"controls", s.controls}});
  }
  if (const std::string why = self->TokenRefusal(conn); !why.empty()) {  // as OnBeginRequest; not reached
    mg_send_http_error(conn, 403, "%s", why.c_str());
    return 403;
  }
  const json body = {{"connections", list},
                     {"refused_connections", self->refused_connections()},
                     {"total_dropped_images", self->total_dropped_images()},
                     {"bridge", self->handler_->StatsJson()}};
  const std::string text = body.dump();
  mg_send_http_ok(conn, "application/json", static_cast<long long>(text.size()));
  mg_write(conn, text.data(), text.size());
  return 200;
}

void ConsoleServer::Refuse(Connection& c, const std::string& message) {
  std::lock_guard<std::mutex> lock(c.m);
  ++c.stats.refused_requests;
  c.EnqueueText(StatusJson(2, message), options_.queue_bytes);
}

void ConsoleServer::HandleText(Connection& c, const std::string& text) {
  auto op = ParseClientOp(text);
  if (!op) {
    Refuse(c, op.error().message);
    return;
  }
  if (auto* sub = std::get_if<SubscribeOp>(&*op)) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& s : sub->subscriptions) {
      const bool known = FindChannel(s.channel_id) != nullptr;
      std::string refusal;
      {
        std::lock_guard<std::mutex> cl(c.m);
        if (!known) {
          refusal = "subscribe: channel " + std::to_string(s.channel_id) + " is not advertised";
        } else if (c.subs.count(s.id) != 0) {
          refusal = "subscribe: subscription id " + std::to_string(s.id) + " is already in use";
        } else if (c.by_channel.count(s.channel_id) != 0) {
          refusal = "subscribe: channel " + std::to_string(s.channel_id) + " is already subscribed (subscription " +
                    std::to_string(c.by_channel[s.channel_id]) + ")";
        } else {
          c.subs[s.id] = s.channel_id;
          c.by_channel[s.channel_id] = s.id;
        }
        if (!refusal.empty()) {
          ++c.stats.refused_requests;
          c.EnqueueText(StatusJson(2, refusal), options_.queue_bytes);
        }
      }
    }
    return;
  }
  if (auto* unsub = std::get_if<UnsubscribeOp>(&*op)) {
    std::lock_guard<std::mutex> cl(c.m);
    for (std::uint32_t id : unsub->subscription_ids) {
      auto it = c.subs.find(id);
      if (it == c.subs.end()) {
        ++c.stats.refused_requests;
        c.EnqueueText(StatusJson(2, "unsubscribe: no subscription " + std::to_string(id)), options_.queue_bytes);
        continue;
      }
      c.by_channel.erase(it->second);
      c.latest.erase(it->second);
      c.credits.erase(it->second);
      c.subs.erase(it);
    }
    return;
  }
  if (auto* ready = std::get_if<ReadyOp>(&*op)) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::lock_guard<std::mutex> cl(c.m);
    for (std::uint32_t id : ready->subscription_ids) {
      auto it = c.subs.find(id);
      const Channel* ch = it == c.subs.end() ? nullptr : FindChannel(it->second);
      const bool latest_only = ch != nullptr && ch->latest_only;
      if (!latest_only) {
        const std::string why = it == c.subs.end() ? "no subscription " + std::to_string(id)
                                                   : "subscription " + std::to_string(id) + " is not of a latest-only channel";
        ++c.stats.refused_requests;
        c.EnqueueText(StatusJson(2, "hpt.ready: " + why), options_.queue_bytes);
        continue;
      }
      int& credit = c.credits[it->second];
      credit = std::min(credit + 1, kMaxReadyCredits);
    }
    c.cv.notify_one();
    return;
  }
  if (auto* get = std::get_if<GetParametersOp>(&*op)) {
    const auto values = handler_->GetParameters(get->names);
    std::lock_guard<std::mutex> cl(c.m);
    c.EnqueueText(ParameterValuesJson(values, get->id), options_.queue_bytes);
    return;
  }
  if (auto* set = std::get_if<SetParametersOp>(&*op)) {
    std::string read_only;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (controller_ != c.id) read_only = ReadOnlyReason();
    }
    Expected<std::vector<Parameter>> values =
        read_only.empty() ? handler_->SetParameters(set->parameters)
                          : Expected<std::vector<Parameter>>(Unexpected(Error{ErrorCode::kUnavailable, read_only}));
    if (!values) {
      Refuse(c, "setParameters: " + values.error().message);
      // The values in effect, so that a client shows what stayed.
      std::vector<std::string> names;
      for (const auto& p : set->parameters) names.push_back(p.name);
      const auto current = handler_->GetParameters(names);
      std::lock_guard<std::mutex> cl(c.m);
      if (!set->id.empty()) c.EnqueueText(ParameterValuesJson(current, set->id), options_.queue_bytes);
      return;
    }
    std::lock_guard<std::mutex> cl(c.m);
    if (!set->id.empty()) c.EnqueueText(ParameterValuesJson(*values, set->id), options_.queue_bytes);
    return;
  }
  if (auto* ps = std::get_if<SubscribeParameterUpdatesOp>(&*op)) {
    std::lock_guard<std::mutex> cl(c.m);
    if (ps->names.empty()) c.all_parameters = true;
    for (const auto& n : ps->names) c.parameters.insert(n);
    return;
  }
  if (auto* pu = std::get_if<UnsubscribeParameterUpdatesOp>(&*op)) {
    std::lock_guard<std::mutex> cl(c.m);
    if (pu->names.empty()) {
      c.all_parameters = false;
      c.parameters.clear();
    }
    for (const auto& n : pu->names) c.parameters.erase(n);
  }
}

void ConsoleServer::HandleBinary(Connection& c, const std::vector<std::uint8_t>& frame) {
  auto call = ParseClientBinary(frame);
  if (!call) {
    Refuse(c, call.error().message);
    return;
  }
  bool known = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Service& s : services_) known = known || s.id == call->service_id;
  }
  auto fail = [&](const std::string& message) {
    std::lock_guard<std::mutex> cl(c.m);
    ++c.stats.refused_requests;
    c.EnqueueText(ServiceCallFailureJson(call->service_id, call->call_id, message), options_.queue_bytes);
  };
  if (!known) return fail("service " + std::to_string(call->service_id) + " is not advertised");
  if (call->encoding != "json") return fail("encoding '" + call->encoding + "' is not supported (only json)");
  if (call->service_id == kTakeControlServiceId) {
    TakeControl(c);
    Connection::Item item;
    item.binary = ServiceCallResponseFrame(
        call->service_id, call->call_id, "json",
        json{{"ok", true}, {"message", "this connection (" + std::to_string(c.id) + ") controls the console"}}.dump());
    std::lock_guard<std::mutex> cl(c.m);
    c.EnqueueControl(std::move(item));
    return;
  }
  {
    std::string read_only;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (controller_ != c.id) read_only = ReadOnlyReason();
    }
    if (!read_only.empty()) return fail(read_only);
  }
  auto response = handler_->CallService(call->service_id, call->payload);
  if (!response) return fail(response.error().message);
  Connection::Item item;
  item.binary = ServiceCallResponseFrame(call->service_id, call->call_id, "json", *response);
  std::lock_guard<std::mutex> cl(c.m);
  c.EnqueueControl(std::move(item));
}

std::uint32_t ConsoleServer::AddChannel(Channel channel) {
  std::vector<std::shared_ptr<Connection>> conns;
  std::string advert;
  std::uint32_t id = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    id = next_channel_id_++;
    channel.id = id;
    channels_.push_back(channel);
    conns = connections_;
    advert = AdvertiseJson({channel});
  }
  for (auto& c : conns) {
    std::lock_guard<std::mutex> cl(c->m);
    c->EnqueueText(advert, options_.queue_bytes);
  }
  return id;
}

void ConsoleServer::SetServices(std::vector<Service> services) {
  std::vector<std::shared_ptr<Connection>> conns;
  services.push_back({kTakeControlServiceId, kTakeControlService, "hpt_console/Trigger",
                      R"({"type":"object","properties":{}})",
                      R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"}}})"});
  std::string advert;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    services_ = std::move(services);
    conns = connections_;
    advert = AdvertiseServicesJson(services_);
  }
  for (auto& c : conns) {
    std::lock_guard<std::mutex> cl(c->m);
    c->EnqueueText(advert, options_.queue_bytes);
  }
}

const Channel* ConsoleServer::FindChannel(std::uint32_t id) const {
  for (const Channel& ch : channels_) {
    if (ch.id == id) return &ch;
  }
  return nullptr;
}

void ConsoleServer::Publish(std::uint32_t channel_id, std::uint64_t receive_time_ns,
                            std::shared_ptr<const std::vector<std::uint8_t>> payload) {
  std::vector<std::shared_ptr<Connection>> conns;
  bool latest_only = false, image = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    conns = connections_;
    if (const Channel* ch = FindChannel(channel_id)) latest_only = ch->latest_only, image = ch->image;
  }
  for (auto& c : conns) {
    std::lock_guard<std::mutex> cl(c->m);
    auto it = c->by_channel.find(channel_id);
    if (it == c->by_channel.end() || c->closed) continue;
    Connection::Item item;
    item.channel = channel_id;
    item.subscription = it->second;
    item.time_ns = receive_time_ns;
    item.payload = payload;
    if (latest_only) {
      auto [slot, inserted] = c->latest.insert_or_assign(channel_id, std::move(item));
      if (!inserted) ++(image ? c->stats.dropped_images : c->stats.superseded);
      c->cv.notify_one();
    } else {
      c->Enqueue(std::move(item), options_.queue_bytes);
    }
  }
}

bool ConsoleServer::HasSubscribers(std::uint32_t channel_id) const {
  std::vector<std::shared_ptr<Connection>> conns;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    conns = connections_;
  }
  for (auto& c : conns) {
    std::lock_guard<std::mutex> cl(c->m);
    if (c->by_channel.count(channel_id) != 0) return true;
  }
  return false;
}

void ConsoleServer::NotifyParameters(const std::vector<Parameter>& parameters) {
  std::vector<std::shared_ptr<Connection>> conns;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    conns = connections_;
  }
  for (auto& c : conns) {
    std::lock_guard<std::mutex> cl(c->m);
    std::vector<Parameter> wanted;
    for (const auto& p : parameters) {
      if (c->all_parameters || c->parameters.count(p.name) != 0) wanted.push_back(p);
    }
    if (!wanted.empty()) c->EnqueueText(ParameterValuesJson(wanted, ""), options_.queue_bytes);
  }
}

std::vector<ConnectionStats> ConsoleServer::Connections() const {
  std::vector<std::shared_ptr<Connection>> conns;
  std::uint64_t controller = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    conns = connections_;
    controller = controller_;
  }
  std::vector<ConnectionStats> out;
  for (auto& c : conns) {
    std::lock_guard<std::mutex> cl(c->m);
    ConnectionStats s = c->stats;
    s.subscriptions = static_cast<int>(c->subs.size());
    s.controls = c->id == controller;
    out.push_back(s);
  }
  return out;
}

std::string ConsoleServer::ReadOnlyReason() const {
  std::string who = "no connection";
  for (const auto& o : connections_) {
    if (o->id == controller_) who = "connection " + std::to_string(o->id) + " (" + o->remote + ")";
  }
  return "this connection is read-only: " + who + " controls the console; call " + kTakeControlService +
         " to take over";
}

void ConsoleServer::TellControl(Connection& c) {
  const bool controls = controller_ == c.id;
  json j = json::parse(StatusJson(controls ? 0 : 1, controls ? "control: this connection (" + std::to_string(c.id) +
                                                                    ") controls the console (settings and services)"
                                                              : ReadOnlyReason()));
  j["id"] = kControlId;
  std::lock_guard<std::mutex> cl(c.m);
  c.EnqueueText(j.dump(), options_.queue_bytes);
}

void ConsoleServer::TakeControl(Connection& c) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (controller_ == c.id) return;
  controller_ = c.id;
  for (auto& o : connections_) TellControl(*o);
}

std::uint64_t ConsoleServer::total_dropped_images() const {
  std::uint64_t n = closed_dropped_images_.load();
  for (const auto& s : Connections()) n += s.dropped_images;
  return n;
}

}  // namespace hpt::console
