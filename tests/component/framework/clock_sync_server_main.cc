// The server end of clock_sync_test: a participant on 127.0.0.1 (the loopback profile, as two
// hosts would meet over UDP) answering clock requests, run in a time namespace whose
// CLOCK_MONOTONIC is offset. Usage: clock_sync_server DOMAIN TOPIC_SUFFIX SECONDS. Exit 2 on a
// bad command line, 1 when DDS cannot be set up.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "hpt/framework/clock_sync.h"
#include "hpt/framework/participant.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: clock_sync_server DOMAIN TOPIC_SUFFIX SECONDS\n");
    return 2;
  }
  hpt::framework::ParticipantConfig c;
  c.domain_id = std::atoi(argv[1]);
  c.name = "clock_sync_server";
  c.transport = hpt::framework::TransportProfile::kLoopback;
  const int seconds = std::atoi(argv[3]);
  if (!c.Validate() || seconds < 1) {
    std::fprintf(stderr, "clock_sync_server: bad domain '%s' or seconds '%s'\n", argv[1], argv[3]);
    return 2;
  }
  auto participant = hpt::framework::Participant::Create(c);
  if (!participant) {
    std::fprintf(stderr, "clock_sync_server: %s\n", participant.error().ToString().c_str());
    return 1;
  }
  auto server = hpt::framework::ClockSyncServer::Create(*participant, 7, argv[2]);
  if (!server) {
    std::fprintf(stderr, "clock_sync_server: %s\n", server.error().ToString().c_str());
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::seconds(seconds));
  std::printf("clock_sync_server: answered %llu requests\n", static_cast<unsigned long long>((*server)->answered()));
  return 0;
}
