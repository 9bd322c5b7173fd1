#pragma once
/// @file
/// A serial line in raw 8N1 mode (termios), read and written with deadlines (poll). Works on a
/// real port and on the slave side of a pseudo-terminal (which keeps but ignores the speed).
///
/// Errors name the device and the cause:
///  - kNotFound: the device does not exist;
///  - kPermissionDenied: open() refused (EACCES, EPERM);
///  - kInvalidArgument: the device is not a tty, or the baud rate is not one the line supports;
///  - kIoError: the line went away (EIO, POLLHUP/POLLERR: the other end of a pty closed, a USB
///    adapter was unplugged), or another read/write failure;
///  - kTimeout: a write could not finish before its deadline.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt::puma_alter {

/// The baud rates the ALTER line supports (the reference: 38 400, and the standard 19 200).
const std::vector<int>& SupportedBaudRates();

/// Ok when `baud_bps` is supported; kInvalidArgument naming the value and the supported set.
Status CheckBaudRate(int baud_bps);

/// Maps an errno from open() on `device` to the project's error (exposed for tests: some errnos
/// cannot be provoked as root).
Error OpenErrorFromErrno(int err, const std::string& device);

/// Bit time of one 8N1 character (start + 8 data + stop = 10 bits), ns.
constexpr TimeNs CharTimeNs(int baud_bps) { return static_cast<TimeNs>(10LL * 1'000'000'000LL / baud_bps); }

/// An open serial line. Move-only; closes on destruction.
class SerialPort {
 public:
  /// Opens `device` read/write, non-blocking, without becoming its controlling terminal, sets raw
  /// 8N1 at `baud_bps` with no flow control, and discards stale input and output.
  static Expected<SerialPort> Open(const std::string& device, int baud_bps);

  /// Wraps an open, connected stream descriptor that is not a tty (one end of a socketpair: the
  /// peer link benchmarks use to measure what a pseudo-terminal adds). Takes ownership and sets
  /// O_NONBLOCK; `name` stands for the device in errors. No termios: the speed is only recorded
  /// (CheckBaudRate still applies). Errors: kInvalidArgument for a closed descriptor or an
  /// unsupported baud rate.
  static Expected<SerialPort> AdoptPeer(int fd, std::string name, int baud_bps);

  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  /// Reads what is available, waiting until `deadline_ns` (CLOCK_MONOTONIC) for the first byte.
  /// Returns the number of bytes read, 0 when the deadline passed. kIoError when the line went
  /// away.
  Expected<std::size_t> Read(std::span<std::uint8_t> buffer, TimeNs deadline_ns);

  /// Writes all bytes before `deadline_ns`. kTimeout or kIoError otherwise.
  Status WriteAll(std::span<const std::uint8_t> bytes, TimeNs deadline_ns);

  /// Closes the device now.
  void Close();

  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& device() const { return device_; }
  int baud_bps() const { return baud_bps_; }

 private:
  SerialPort(int fd, std::string device, int baud) : fd_(fd), device_(std::move(device)), baud_bps_(baud) {}
  int fd_ = -1;
  std::string device_;
  int baud_bps_ = 0;
};

}  // namespace hpt::puma_alter
