#include "hpt/link_fault/forwarder.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <sstream>
#include <vector>

namespace hpt::link_fault {

namespace {

// Room for the virtio header and a segmentation-offload frame (64 KiB on a veth) with margin.
constexpr std::size_t kReadBufferBytes = 256 * 1024;
// struct virtio_net_hdr of <linux/virtio_net.h> (flags, gso_type, hdr_len, gso_size, csum_start,
// csum_offset: 10 bytes), which PACKET_VNET_HDR puts before each frame; that header is C only.
constexpr std::size_t kVnetHeaderBytes = 10;
// Frames read from one socket before the loop looks at the other side and the delay line again.
constexpr int kMaxReadsPerWake = 64;
// The receive buffer asked for, so that a descheduled forwarder loses no frame of a burst.
constexpr int kReceiveBufferBytes = 8 * 1024 * 1024;

int64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

struct Pending {
  int64_t release_ns = 0;
  uint64_t order = 0;  // arrival order: equal release times leave in the order they came
  int direction = 0;   // 0: a->b, 1: b->a
  bool duplicate = false;
  std::vector<uint8_t> bytes;  // virtio header + Ethernet frame
};

// std::push_heap keeps the largest on top; this makes it the earliest release.
bool LaterRelease(const Pending& x, const Pending& y) {
  return x.release_ns != y.release_ns ? x.release_ns > y.release_ns : x.order > y.order;
}

Expected<int> OpenPacketSocket(const std::string& interface) {
  const unsigned ifindex = if_nametoindex(interface.c_str());
  if (ifindex == 0) {
    return MakeError(ErrorCode::kNotFound, "interface " + interface + " does not exist in this network namespace");
  }
  // Protocol 0 at creation: the socket receives nothing until it is bound to its interface.
  const int fd = ::socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    const ErrorCode code = (errno == EPERM || errno == EACCES) ? ErrorCode::kPermissionDenied : ErrorCode::kIoError;
    return MakeError(code, Errno("interface " + interface + ": socket(AF_PACKET, SOCK_RAW) (needs CAP_NET_RAW)"));
  }
  const auto fail = [&](const std::string& call) {
    auto e = MakeError(ErrorCode::kIoError, Errno("interface " + interface + ": " + call));
    ::close(fd);
    return e;
  };
  const int one = 1;
  if (::setsockopt(fd, SOL_PACKET, PACKET_VNET_HDR, &one, sizeof one) != 0) return fail("PACKET_VNET_HDR");
  if (::setsockopt(fd, SOL_PACKET, PACKET_IGNORE_OUTGOING, &one, sizeof one) != 0) {
    return fail("PACKET_IGNORE_OUTGOING");
  }
  if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &kReceiveBufferBytes, sizeof kReceiveBufferBytes) != 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &kReceiveBufferBytes, sizeof kReceiveBufferBytes) != 0) {
    return fail("SO_RCVBUF");
  }
  sockaddr_ll address{};
  address.sll_family = AF_PACKET;
  address.sll_protocol = htons(ETH_P_ALL);
  address.sll_ifindex = static_cast<int>(ifindex);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) return fail("bind");
  packet_mreq membership{};
  membership.mr_ifindex = static_cast<int>(ifindex);
  membership.mr_type = PACKET_MR_PROMISC;
  if (::setsockopt(fd, SOL_PACKET, PACKET_ADD_MEMBERSHIP, &membership, sizeof membership) != 0) {
    return fail("PACKET_ADD_MEMBERSHIP promiscuous");
  }
  // Reading the statistics resets them: what was counted before the bind is not this run's.
  tpacket_stats discard{};
  socklen_t length = sizeof discard;
  ::getsockopt(fd, SOL_PACKET, PACKET_STATISTICS, &discard, &length);
  return fd;
}

}  // namespace

std::vector<std::string> ForwarderConfig::Problems() const {
  std::vector<std::string> p;
  if (interface_a.empty()) p.push_back("interface_a: empty");
  if (interface_b.empty()) p.push_back("interface_b: empty");
  if (!interface_a.empty() && interface_a == interface_b) {
    p.push_back("interface_b: " + interface_b + " is interface_a as well");
  }
  for (auto& s : a_to_b.Problems("a_to_b.")) p.push_back(std::move(s));
  for (auto& s : b_to_a.Problems("b_to_a.")) p.push_back(std::move(s));
  if (!(duration_s >= 0.0 && std::isfinite(duration_s))) {
    p.push_back("duration_s: " + std::to_string(duration_s) + " must be a finite number >= 0");
  }
  if (!(stats_period_s >= 0.0 && std::isfinite(stats_period_s))) {
    p.push_back("stats_period_s: " + std::to_string(stats_period_s) + " must be a finite number >= 0");
  }
  if (max_pending_frames < 1) {
    p.push_back("max_pending_frames: " + std::to_string(max_pending_frames) + " must be >= 1");
  }
  return p;
}

std::string ForwarderStats::ToJson() const {
  std::ostringstream os;
  os << "{\"final\": " << (final ? 1 : 0) << ", \"seed\": " << seed << ", \"start_monotonic_ns\": "
     << start_monotonic_ns << ", \"elapsed_ms\": " << static_cast<double>(elapsed_ns) / 1e6 << ", "
     << CountersJsonFields(a_to_b, "a_to_b.") << ", " << CountersJsonFields(b_to_a, "b_to_a.") << "}";
  return os.str();
}

Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return MakeError(ErrorCode::kIoError, Errno("stats file " + temporary + ": open"));
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      auto e = MakeError(ErrorCode::kIoError, Errno("stats file " + temporary + ": write"));
      ::close(fd);
      ::unlink(temporary.c_str());
      return e;
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    auto e = MakeError(ErrorCode::kIoError, Errno("stats file " + path + ": rename from " + temporary));
    ::unlink(temporary.c_str());
    return e;
  }
  return Ok();
}

struct Forwarder::Impl {
  ForwarderConfig config;
  int fd[2] = {-1, -1};  // 0: interface a, 1: interface b
  DirectionModel model[2];
  DirectionCounters counters[2];
  std::vector<Pending> delay_line;  // a heap under LaterRelease
  uint64_t next_order = 0;
  int64_t start_ns = 0;
  std::vector<uint8_t> buffer = std::vector<uint8_t>(kReadBufferBytes);

  explicit Impl(const ForwarderConfig& c)
      : config(c), model{DirectionModel(c.a_to_b, c.seed, 0), DirectionModel(c.b_to_a, c.seed, 1)} {}
  ~Impl() {
    for (int f : fd) {
      if (f >= 0) ::close(f);
    }
  }

  ForwarderStats Snapshot(bool final) {
    ForwarderStats s;
    // Direction d reads on socket d; its kernel drops are that socket's.
    for (int d = 0; d < 2; ++d) {
      tpacket_stats k{};
      socklen_t length = sizeof k;
      if (::getsockopt(fd[d], SOL_PACKET, PACKET_STATISTICS, &k, &length) == 0) counters[d].kernel_drops += k.tp_drops;
    }
    s.a_to_b = counters[0];
    s.b_to_a = counters[1];
    s.start_monotonic_ns = start_ns;
    s.elapsed_ns = NowNs() - start_ns;
    s.seed = config.seed;
    s.final = final;
    return s;
  }

  Status WriteStats(bool final) {
    if (config.stats_file.empty()) return Ok();
    return WriteFileAtomically(config.stats_file, Snapshot(final).ToJson() + "\n");
  }

  // Reads what socket `d` holds (at most kMaxReadsPerWake frames) and admits it to direction d.
  Status ReadSide(int d) {
    for (int i = 0; i < kMaxReadsPerWake; ++i) {
      const ssize_t n = ::recv(fd[d], buffer.data(), buffer.size(), MSG_TRUNC);
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) return Ok();
        if (errno == EINTR) continue;
        if (errno == ENETDOWN) return Ok();  // the interface is down; frames resume when it is up
        return MakeError(ErrorCode::kIoError,
                         Errno("interface " + (d == 0 ? config.interface_a : config.interface_b) + ": recv"));
      }
      const auto length = static_cast<std::size_t>(n);
      if (length <= kVnetHeaderBytes) continue;
      DirectionCounters& c = counters[d];
      const std::size_t frame_bytes = length - kVnetHeaderBytes;
      ++c.frames_in;
      c.bytes_in += frame_bytes;
      if (length > buffer.size()) {  // longer than any frame a veth hands over: not forwardable
        ++c.send_errors;
        continue;
      }
      const int64_t arrival_ns = NowNs() - start_ns;
      const Verdict v = model[d].Admit(arrival_ns, frame_bytes);
      switch (v.fate) {
        case Fate::kDropOutage: ++c.dropped_outage; continue;
        case Fate::kDropLoss: ++c.dropped_loss; continue;
        case Fate::kDropQueue: ++c.dropped_queue; continue;
        case Fate::kForward: break;
      }
      if (delay_line.size() >= static_cast<std::size_t>(config.max_pending_frames)) {
        ++c.dropped_backlog;
        continue;
      }
      if (v.reordered) ++c.reordered;
      if (v.duplicate) ++c.duplicated;
      Pending p;
      p.release_ns = v.release_ns;
      p.order = next_order++;
      p.direction = d;
      p.duplicate = v.duplicate;
      p.bytes.assign(buffer.begin(), buffer.begin() + static_cast<long>(length));
      delay_line.push_back(std::move(p));
      std::push_heap(delay_line.begin(), delay_line.end(), LaterRelease);
    }
    return Ok();
  }

  void Send(const Pending& p) {
    DirectionCounters& c = counters[p.direction];
    const int out = fd[1 - p.direction];
    for (int copy = 0; copy < (p.duplicate ? 2 : 1); ++copy) {
      if (::send(out, p.bytes.data(), p.bytes.size(), 0) == static_cast<ssize_t>(p.bytes.size())) {
        ++c.forwarded;
        c.bytes_forwarded += p.bytes.size() - kVnetHeaderBytes;
      } else {
        ++c.send_errors;
      }
    }
  }

  // Writes every frame due by `now_ns` (since start).
  void ReleaseDue(int64_t now_ns) {
    while (!delay_line.empty() && delay_line.front().release_ns <= now_ns) {
      std::pop_heap(delay_line.begin(), delay_line.end(), LaterRelease);
      Send(delay_line.back());
      delay_line.pop_back();
    }
  }
};

Forwarder::Forwarder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Forwarder::~Forwarder() = default;

Expected<std::unique_ptr<Forwarder>> Forwarder::Create(const ForwarderConfig& config) {
  const auto problems = config.Problems();
  if (!problems.empty()) {
    std::string message;
    for (const auto& p : problems) message += (message.empty() ? "" : "; ") + p;
    return MakeError(ErrorCode::kInvalidConfig, message);
  }
  auto impl = std::make_unique<Impl>(config);
  HPT_ASSIGN_OR_RETURN(impl->fd[0], OpenPacketSocket(config.interface_a));
  HPT_ASSIGN_OR_RETURN(impl->fd[1], OpenPacketSocket(config.interface_b));
  impl->start_ns = NowNs();
  HPT_TRY(impl->WriteStats(false));
  return std::unique_ptr<Forwarder>(new Forwarder(std::move(impl)));
}

Expected<ForwarderStats> Forwarder::Run(int stop_fd) {
  Impl& m = *impl_;
  const int64_t end_ns = m.config.duration_s > 0.0
                             ? static_cast<int64_t>(std::llround(m.config.duration_s * 1e9))
                             : std::numeric_limits<int64_t>::max();
  const int64_t period_ns = static_cast<int64_t>(std::llround(m.config.stats_period_s * 1e9));
  int64_t next_stats_ns = period_ns > 0 && !m.config.stats_file.empty() ? period_ns : std::numeric_limits<int64_t>::max();
  pollfd fds[3] = {{m.fd[0], POLLIN, 0}, {m.fd[1], POLLIN, 0}, {stop_fd, POLLIN, 0}};
  const nfds_t nfds = stop_fd >= 0 ? 3 : 2;
  for (;;) {
    int64_t now_ns = NowNs() - m.start_ns;
    m.ReleaseDue(now_ns);
    if (now_ns >= end_ns) break;
    if (now_ns >= next_stats_ns) {
      HPT_TRY(m.WriteStats(false));
      next_stats_ns += period_ns;
    }
    int64_t wake_ns = std::min(end_ns, next_stats_ns);
    if (!m.delay_line.empty()) wake_ns = std::min(wake_ns, m.delay_line.front().release_ns);
    timespec timeout{};
    timespec* timeout_ptr = nullptr;
    if (wake_ns != std::numeric_limits<int64_t>::max()) {
      const int64_t wait_ns = std::max<int64_t>(0, wake_ns - now_ns);
      timeout.tv_sec = static_cast<time_t>(wait_ns / 1'000'000'000);
      timeout.tv_nsec = static_cast<long>(wait_ns % 1'000'000'000);
      timeout_ptr = &timeout;
    }
    const int ready = ::ppoll(fds, nfds, timeout_ptr, nullptr);
    if (ready < 0) {
      if (errno == EINTR) continue;
      return MakeError(ErrorCode::kIoError, Errno("ppoll"));
    }
    if (nfds == 3 && (fds[2].revents & (POLLIN | POLLHUP | POLLERR)) != 0) break;
    for (int d = 0; d < 2; ++d) {
      if ((fds[d].revents & POLLNVAL) != 0) {
        return MakeError(ErrorCode::kIoError,
                         "interface " + (d == 0 ? m.config.interface_a : m.config.interface_b) + ": socket closed");
      }
      // POLLERR too: the read takes the pending error (ENETDOWN while the interface is down).
      if (fds[d].revents != 0) HPT_TRY(m.ReadSide(d));
    }
  }
  HPT_TRY(m.WriteStats(true));
  return m.Snapshot(true);
}

ForwarderStats Forwarder::stats() const { return impl_->Snapshot(false); }

}  // namespace hpt::link_fault
