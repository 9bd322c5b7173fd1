// hpt_console: the operator's console (the GUI of the paper's Figure 5) in a browser, and a live
// Foxglove WebSocket connection (foxglove.websocket.v1), on one port.
//   hpt_console                                  shared memory, domain 0, http://127.0.0.1:8765/
//   hpt_console --domain 181 --port 8080 --participant config/participant_loopback.yaml
//   hpt_console --address 10.77.0.1 --tls console.pem   https and wss (certificate, then key)
// The start line prints the page's address with the session token (?token=...): the page, every
// WebSocket and /api/stats must present it (--token fixes it, else 32 random hex digits).
// One DDS participant of its own, outside the real-time chain: it only reads, and writes
// settings requests, recorder commands and nothing else. Signals: SIGINT/SIGTERM stop.
// Exit codes: 0 stopped, 1 runtime error (the port in use), 2 bad command line or input file.
#include "hpt/cli/command_line.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>

#include "hpt/console/console.h"
#include "hpt/core/config.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/participant_options.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"The operator's console in a browser and a Foxglove WebSocket server"};
  std::string participant_path;
  std::string transport;
  int domain = -1;
  hpt::console::ServerOptions server;
  server.web_root = HPT_CONSOLE_WEB_ROOT;
  hpt::console::BridgeConfig bridge;
  double duration_s = 0.0;
  std::string calibration_path;
  std::string tob_path;
  app.add_option("--participant", participant_path, "ParticipantConfig YAML");
  app.add_option("--domain", domain, "DDS domain id (overrides the participant config)")->check(hpt::cli::Range(0, 232));
  app.add_option("--transport", transport, "shm, loopback or lan (overrides the participant config)");
  app.add_option("--address", server.address, "address to listen on (127.0.0.1: this host only)");
  app.add_option("--port", server.port, "TCP port (0: any free one)")->check(hpt::cli::Range(0, 65535));
  app.add_option("--web-root", server.web_root, "folder of the console's page");
  app.add_option("--save-dir", bridge.save_directory, "folder the path/save service writes to by default");
  app.add_option("--set-timeout-s", bridge.set_timeout_s, "wait for the components' report of a setting, s")
      ->check(hpt::cli::Positive());
  app.add_option("--topic-suffix", bridge.topic_suffix, "appended to every topic name (tests)");
  app.add_option("--calibration", calibration_path, "PSVS calibration file (the blob labels and D on the image)");
  app.add_option("--tob", tob_path, "TOB model YAML (models::TobModelConfig; the blob labels A, B, C)");
  app.add_option("--token", server.token, "session token (8-128 of [A-Za-z0-9._~-]; default: 32 random hex digits)");
  app.add_option("--allow-origin", server.allowed_origins,
                 "a browser origin allowed besides the console's own page (e.g. https://app.foxglove.dev); repeatable");
  app.add_option("--tls", server.tls_pem,
                 "serve https and wss with this PEM file: the certificate (chain), then its unencrypted private key");
  app.add_option("--duration-s", duration_s, "stop after this many seconds (0: until a signal)")
      ->check(hpt::cli::NonNegative());
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  if (!calibration_path.empty()) {
    auto c = hpt::models::LoadPsvsCalibration(calibration_path);
    if (!c) {
      std::fprintf(stderr, "hpt_console: %s\n", c.error().ToString().c_str());
      return 2;
    }
    bridge.camera = *c;
  }
  if (!tob_path.empty()) {
    auto t = hpt::LoadConfig<hpt::models::TobModelConfig>(tob_path);
    if (!t) {
      std::fprintf(stderr, "hpt_console: %s\n", t.error().ToString().c_str());
      return 2;
    }
    bridge.tob = *t;
  }
  if (server.token.empty()) {
    auto token = hpt::console::RandomToken();
    if (!token) {
      std::fprintf(stderr, "hpt_console: %s\n", token.error().ToString().c_str());
      return 1;
    }
    server.token = *token;
  }
  server.openssl_compat_module = HPT_OPENSSL3_COMPAT;
  if (hpt::Status st = server.Validate(); !st) {
    std::fprintf(stderr, "hpt_console: %s\n", st.error().ToString().c_str());
    return 2;
  }
  if (!server.tls_pem.empty()) {
    if (hpt::Status st = hpt::console::CheckTlsPem(server.tls_pem); !st) {
      std::fprintf(stderr, "hpt_console: %s\n", st.error().ToString().c_str());
      return 2;
    }
  }
  auto loaded = hpt::framework::ParticipantFromOptions({participant_path, domain, transport}, "hpt_console");
  if (!loaded) {
    std::fprintf(stderr, "hpt_console: %s\n", loaded.error().ToString().c_str());
    return 2;
  }
  auto console = hpt::console::Console::Start({*loaded, bridge, server});
  if (!console) {
    std::fprintf(stderr, "hpt_console: %s\n", console.error().ToString().c_str());
    const auto code = console.error().code;
    return code == hpt::ErrorCode::kNotFound || code == hpt::ErrorCode::kInvalidConfig ? 2 : 1;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::printf("hpt_console: domain %d, %s (Foxglove: %s)\n", (*console)->participant_config().domain_id,
              (*console)->PageUrl().c_str(), (*console)->WebSocketUrl().c_str());
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop) {
    (*console)->Poll();
    if (duration_s > 0 && std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(duration_s)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const std::size_t topics = (*console)->bridge().forwarded_topics().size();
  const std::uint64_t dropped = (*console)->server().total_dropped_images();
  const std::uint64_t refused = (*console)->server().refused_connections();
  console->reset();
  std::printf("hpt_console: stopped; %zu topics forwarded, %llu images dropped for slow browsers, %llu connections refused\n",
              topics, static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(refused));
  return 0;
}
