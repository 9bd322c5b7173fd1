#include "hpt/puma_alter/serial_port.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <fstream>

#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

// A pty pair owned by the test: the master plays the far end of the line.
struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    grantpt(master);
    unlockpt(master);
    slave = ptsname(master);
  }
  ~Pty() {
    if (master >= 0) close(master);
  }
};

TEST(SerialPortTest, MissingDeviceIsNotFoundAndNamed) {
  auto p = SerialPort::Open("/dev/does-not-exist-hpt", 38400);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, ErrorCode::kNotFound);
  EXPECT_NE(p.error().message.find("/dev/does-not-exist-hpt"), std::string::npos);
}

TEST(SerialPortTest, RegularFileIsNotATty) {
  const auto f = testing::MakeTempDir() / "not_a_tty";
  std::ofstream(f) << "x";
  auto p = SerialPort::Open(f.string(), 38400);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(p.error().message.find("is not a tty"), std::string::npos) << p.error().message;
}

TEST(SerialPortTest, DevNullIsNotATty) {
  auto p = SerialPort::Open("/dev/null", 19200);
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("/dev/null is not a tty"), std::string::npos) << p.error().message;
}

TEST(SerialPortTest, UnsupportedBaudRateIsRefusedBeforeOpening) {
  Pty pty;
  auto p = SerialPort::Open(pty.slave, 115200);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(p.error().message.find("115200"), std::string::npos);
  EXPECT_NE(p.error().message.find("19200, 38400"), std::string::npos);
}

TEST(SerialPortTest, PermissionErrorsAreNamedAsSuch) {
  // As root open() ignores file modes, so the mapping is checked directly; then, when not root,
  // on a real file.
  const Error e = OpenErrorFromErrno(EACCES, "/dev/ttyS9");
  EXPECT_EQ(e.code, ErrorCode::kPermissionDenied);
  EXPECT_NE(e.message.find("/dev/ttyS9: permission denied"), std::string::npos);
  if (geteuid() != 0) {
    Pty pty;
    chmod(pty.slave.c_str(), 0);
    auto p = SerialPort::Open(pty.slave, 38400);
    ASSERT_FALSE(p);
    EXPECT_EQ(p.error().code, ErrorCode::kPermissionDenied);
  }
}

TEST(SerialPortTest, BytesPassBothWaysAndReadTimesOut) {
  Pty pty;
  auto p = SerialPort::Open(pty.slave, 38400);
  ASSERT_TRUE(p) << p.error().message;
  const std::uint8_t hello[] = {0x81, 0x00, 0xFF, 0x0A, 0x0D, 0x11, 0x13};  // raw: no CR/LF or XON/XOFF mangling
  ASSERT_EQ(write(pty.master, hello, sizeof(hello)), static_cast<ssize_t>(sizeof(hello)));
  std::uint8_t buf[16];
  auto n = p->Read(buf, MonotonicNowNs() + 1000 * kNsPerMs);
  ASSERT_TRUE(n);
  ASSERT_EQ(*n, sizeof(hello));
  EXPECT_EQ(std::vector<std::uint8_t>(buf, buf + *n), std::vector<std::uint8_t>(hello, hello + sizeof(hello)));
  ASSERT_TRUE(p->WriteAll(hello, MonotonicNowNs() + 1000 * kNsPerMs));
  std::uint8_t back[16];
  ssize_t got = 0;
  for (int i = 0; i < 100 && got <= 0; ++i) {
    got = read(pty.master, back, sizeof(back));
    if (got <= 0) usleep(1000);
  }
  EXPECT_EQ(got, static_cast<ssize_t>(sizeof(hello)));
  const TimeNs t0 = MonotonicNowNs();
  n = p->Read(buf, t0 + 20 * kNsPerMs);
  ASSERT_TRUE(n) << n.error().message;
  EXPECT_EQ(*n, 0u);
  EXPECT_GE(MonotonicNowNs() - t0, 20 * kNsPerMs);
}

TEST(SerialPortTest, ClosingTheFarEndIsALineThatWentAway) {
  auto pty = std::make_unique<Pty>();
  auto p = SerialPort::Open(pty->slave, 38400);
  ASSERT_TRUE(p);
  pty.reset();  // the controller side hangs up
  std::uint8_t buf[8];
  auto n = p->Read(buf, MonotonicNowNs() + 500 * kNsPerMs);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, ErrorCode::kIoError);
  EXPECT_NE(n.error().message.find("went away"), std::string::npos) << n.error().message;
}

TEST(SerialPortTest, CharTimeIsTenBitTimes) {
  EXPECT_EQ(CharTimeNs(38400), 260416);
  EXPECT_EQ(CharTimeNs(19200), 520833);
}

}  // namespace
}  // namespace hpt::puma_alter
