#include "hpt/puma_alter/serial_port.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>

namespace hpt::puma_alter {
namespace {

std::string ErrnoText(int err) { return std::string(std::strerror(err)) + " (errno " + std::to_string(err) + ")"; }

Expected<speed_t> SpeedOf(int baud) {
  switch (baud) {
    case 19200: return static_cast<speed_t>(B19200);
    case 38400: return static_cast<speed_t>(B38400);
    default: break;
  }
  HPT_TRY(CheckBaudRate(baud));
  return MakeError(ErrorCode::kInvalidArgument, "baud rate " + std::to_string(baud) + " has no termios speed");
}

// Waits for `events` on fd until the deadline. Returns revents, 0 on timeout, -1 on error (errno).
int PollUntil(int fd, short events, TimeNs deadline_ns) {
  for (;;) {
    const TimeNs left = deadline_ns - MonotonicNowNs();
    timespec ts{};
    if (left > 0) {
      ts.tv_sec = static_cast<time_t>(left / kNsPerSecond);
      ts.tv_nsec = static_cast<long>(left % kNsPerSecond);
    }
    pollfd p{fd, events, 0};
    const int rc = ppoll(&p, 1, &ts, nullptr);
    if (rc < 0 && errno == EINTR) continue;
    if (rc <= 0) return rc;
    return p.revents;
  }
}

}  // namespace

const std::vector<int>& SupportedBaudRates() {
  static const std::vector<int> kRates{19200, 38400};
  return kRates;
}

Status CheckBaudRate(int baud_bps) {
  for (int r : SupportedBaudRates()) {
    if (r == baud_bps) return Ok();
  }
  return MakeError(ErrorCode::kInvalidArgument,
                   "baud rate " + std::to_string(baud_bps) + " bps is not supported by the ALTER line (19200, 38400)");
}

Error OpenErrorFromErrno(int err, const std::string& device) {
  switch (err) {
    case ENOENT:
    case ENODEV:
    case ENXIO:
      return MakeError(ErrorCode::kNotFound, "serial device " + device + " does not exist: " + ErrnoText(err));
    case EACCES:
    case EPERM:
      return MakeError(ErrorCode::kPermissionDenied,
                       "serial device " + device + ": permission denied (check the dialout group): " + ErrnoText(err));
    case ENOTTY:
      return MakeError(ErrorCode::kInvalidArgument, "serial device " + device + " is not a tty");
    case EIO:
      return MakeError(ErrorCode::kIoError, "serial device " + device + ": the line went away: " + ErrnoText(err));
    default:
      return MakeError(ErrorCode::kIoError, "serial device " + device + ": " + ErrnoText(err));
  }
}

Expected<SerialPort> SerialPort::Open(const std::string& device, int baud_bps) {
  HPT_TRY(CheckBaudRate(baud_bps));
  HPT_ASSIGN_OR_RETURN(const speed_t speed, SpeedOf(baud_bps));
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return OpenErrorFromErrno(errno, device);
  SerialPort port(fd, device, baud_bps);
  if (!::isatty(fd)) return OpenErrorFromErrno(ENOTTY, device);
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return OpenErrorFromErrno(errno, device);
  ::cfmakeraw(&t);
  t.c_cflag &= static_cast<tcflag_t>(~(PARENB | CSTOPB | CSIZE | CRTSCTS));
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= static_cast<tcflag_t>(~(IXON | IXOFF | IXANY));
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0) {
    return MakeError(ErrorCode::kInvalidArgument, "serial device " + device + ": cannot set " + std::to_string(baud_bps) + " bps");
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return OpenErrorFromErrno(errno, device);
  // Read back: a driver that silently refused the speed is a line that does not support it.
  termios back{};
  if (::tcgetattr(fd, &back) != 0) return OpenErrorFromErrno(errno, device);
  if (::cfgetospeed(&back) != speed) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "serial device " + device + " does not support " + std::to_string(baud_bps) + " bps");
  }
  ::tcflush(fd, TCIOFLUSH);
  return port;
}

Expected<SerialPort> SerialPort::AdoptPeer(int fd, std::string name, int baud_bps) {
  if (fd < 0) return MakeError(ErrorCode::kInvalidArgument, "peer line " + name + ": descriptor " + std::to_string(fd) + " is not open");
  SerialPort port(fd, std::move(name), baud_bps);
  HPT_TRY(CheckBaudRate(baud_bps));
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    const int err = errno;
    return MakeError(ErrorCode::kInvalidArgument, "peer line " + port.device_ + ": " + ErrnoText(err));
  }
  return port;
}

SerialPort::SerialPort(SerialPort&& o) noexcept : fd_(o.fd_), device_(std::move(o.device_)), baud_bps_(o.baud_bps_) { o.fd_ = -1; }

SerialPort& SerialPort::operator=(SerialPort&& o) noexcept {
  if (this != &o) {
    Close();
    fd_ = o.fd_;
    device_ = std::move(o.device_);
    baud_bps_ = o.baud_bps_;
    o.fd_ = -1;
  }
  return *this;
}

SerialPort::~SerialPort() { Close(); }

void SerialPort::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Expected<std::size_t> SerialPort::Read(std::span<std::uint8_t> buffer, TimeNs deadline_ns) {
  if (fd_ < 0) return MakeError(ErrorCode::kUnavailable, "serial device " + device_ + " is closed");
  // With VMIN = VTIME = 0 a tty read returns 0 when no byte is waiting, so 0 is not end of file;
  // the line is gone when read fails with EIO or poll reports a hang-up, or when poll keeps
  // saying "readable" and read keeps returning nothing.
  int empty_after_ready = 0;
  for (;;) {
    const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
    if (n > 0) return static_cast<std::size_t>(n);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      const int err = errno;
      return MakeError(ErrorCode::kIoError, "serial device " + device_ + ": the line went away: " + ErrnoText(err));
    }
    const int rev = PollUntil(fd_, POLLIN, deadline_ns);
    if (rev == 0) return std::size_t{0};
    if (rev < 0) {
      const int err = errno;
      return MakeError(ErrorCode::kIoError, "serial device " + device_ + ": poll failed: " + ErrnoText(err));
    }
    if ((rev & (POLLHUP | POLLERR | POLLNVAL)) != 0 && (rev & POLLIN) == 0) {
      return MakeError(ErrorCode::kIoError, "serial device " + device_ + ": the line went away (hang-up)");
    }
    if (++empty_after_ready > 2) {
      return MakeError(ErrorCode::kIoError, "serial device " + device_ + ": the line went away (end of file)");
    }
  }
}

Status SerialPort::WriteAll(std::span<const std::uint8_t> bytes, TimeNs deadline_ns) {
  if (fd_ < 0) return MakeError(ErrorCode::kUnavailable, "serial device " + device_ + " is closed");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      const int err = errno;
      return MakeError(ErrorCode::kIoError, "serial device " + device_ + ": the line went away: " + ErrnoText(err));
    }
    const int rev = PollUntil(fd_, POLLOUT, deadline_ns);
    if (rev == 0) {
      return MakeError(ErrorCode::kTimeout, "serial device " + device_ + ": write of " + std::to_string(bytes.size()) +
                                                " bytes missed its deadline after " + std::to_string(done));
    }
    if (rev < 0 || (rev & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
      return MakeError(ErrorCode::kIoError, "serial device " + device_ + ": the line went away (hang-up)");
    }
  }
  return Ok();
}

}  // namespace hpt::puma_alter
