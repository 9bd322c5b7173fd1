// The remote end of a clock exchange for clock_offset_test: run (typically in a time namespace
// whose monotonic clock is offset, `unshare --time --fork --monotonic N`), it sends one hello
// datagram to 127.0.0.1:<port> and answers every 8-byte request with 16 bytes: the request's
// reception and the reply's sending on its own CLOCK_MONOTONIC (t2, t3, ns, host byte order).
// It ends on a request of 0 or after 10 s without one. Exit 2 on a bad command line.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hpt/core/time.h"

int main(int argc, char** argv) {
  char* end = nullptr;
  const long port = argc == 2 ? std::strtol(argv[1], &end, 10) : -1;
  if (argc != 2 || *end != '\0' || port < 1 || port > 65535) {
    std::fprintf(stderr, "usage: clock_echo <port on 127.0.0.1, 1..65535>\n");
    return 2;
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) {
    std::perror("clock_echo: socket");
    return 1;
  }
  sockaddr_in peer{};
  peer.sin_family = AF_INET;
  peer.sin_port = htons(static_cast<std::uint16_t>(port));
  peer.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const char hello = 'h';
  if (::sendto(fd, &hello, 1, 0, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 1) {
    std::perror("clock_echo: sendto");
    return 1;
  }
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 10'000) <= 0) return 0;
    std::int64_t request = 0;
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t n = ::recvfrom(fd, &request, sizeof request, 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    const hpt::TimeNs t2 = hpt::MonotonicNowNs();
    if (n != static_cast<ssize_t>(sizeof request)) continue;
    if (request == 0) return 0;
    std::int64_t reply[2] = {t2, 0};
    reply[1] = hpt::MonotonicNowNs();
    (void)::sendto(fd, reply, sizeof reply, 0, reinterpret_cast<const sockaddr*>(&from), from_len);
  }
}
