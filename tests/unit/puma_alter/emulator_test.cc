// The emulator's timing and line options (config, the peer descriptor, whole-message writes).
// No assertion here depends on how fast the machine is: only on order and causality (a STATUS
// never reaches the host before the line model says its last byte is in).
#include "hpt/puma_alter/emulator.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>

#include "hpt/core/config.h"
#include "hpt/puma_alter/alter.h"
#include "hpt/core/realtime.h"
#include "hpt/puma_alter/serial_port.h"

namespace hpt::puma_alter {
namespace {

TEST(EmulatorTimingTest, DefaultsRunRealtimeAndInjectIntoThePty) {
  const EmulatorConfig e;
  EXPECT_EQ(e.realtime_priority, kDefaultRealtimePriority);
  EXPECT_TRUE(e.lock_memory);
  EXPECT_EQ(e.pty_input, PtyInput::kInject);
  EXPECT_EQ(e.line_writes, LineWrites::kPerByte);
  EXPECT_EQ(e.spin_us, 0);
  EXPECT_EQ(e.cpu, -1);
  EXPECT_TRUE(e.Validate());
}

TEST(EmulatorTimingTest, TimingKeysRoundTripAndBadValuesAreNamed) {
  auto e = LoadConfigFromString<EmulatorConfig>("line_writes: per_byte\nspin_us: 250\ncpu: 1\nlock_memory: false\nrealtime_priority: 0\n");
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_EQ(e->line_writes, LineWrites::kPerByte);
  EXPECT_DOUBLE_EQ(e->spin_us, 250);
  EXPECT_EQ(e->cpu, 1);
  EXPECT_FALSE(e->lock_memory);
  EXPECT_EQ(e->realtime_priority, 0);

  EmulatorConfig bad;
  bad.spin_us = 6000;
  bad.cpu = -2;
  const Status s = bad.Validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("spin_us"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("6000"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("cpu"), std::string::npos) << s.error().message;

  auto unknown = LoadConfigFromString<EmulatorConfig>("line_writes: per_word\n");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("per_word"), std::string::npos) << unknown.error().message;
}

TEST(EmulatorTimingTest, PinningToACpuThatDoesNotExistIsRefusedAndNamed) {
  const Status s = PinThreadToCpu(CPU_SETSIZE + 5);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find(std::to_string(CPU_SETSIZE + 5)), std::string::npos) << s.error().message;
}

TEST(EmulatorPeerTest, RefusesWhatNeedsAPty) {
  EmulatorConfig linked;
  linked.link_path = "/tmp/puma_peer_link";
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  auto a = PumaEmulator::CreateOnPeer(linked, sv[0]);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, ErrorCode::kInvalidConfig);
  EXPECT_NE(a.error().message.find("link_path"), std::string::npos) << a.error().message;

  EmulatorConfig hang;
  hang.faults.push_back(FaultSpec{.kind = FaultKind::kHangUp, .cycle = 3});
  auto b = PumaEmulator::CreateOnPeer(hang, sv[0]);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("faults[0].kind"), std::string::npos) << b.error().message;

  auto c = PumaEmulator::CreateOnPeer(EmulatorConfig{}, -1);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().code, ErrorCode::kInvalidArgument);
  ::close(sv[0]);
  ::close(sv[1]);
}

TEST(SerialPortPeerTest, AdoptsAConnectedDescriptorButNotAClosedOneOrABadRate) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  auto bad_rate = SerialPort::AdoptPeer(::dup(sv[1]), "peer", 9600);
  ASSERT_FALSE(bad_rate);
  EXPECT_NE(bad_rate.error().message.find("9600"), std::string::npos);
  auto closed = SerialPort::AdoptPeer(-1, "peer", 38400);
  ASSERT_FALSE(closed);
  EXPECT_NE(closed.error().message.find("peer"), std::string::npos);
  auto port = SerialPort::AdoptPeer(sv[1], "peer", 38400);
  ASSERT_TRUE(port) << port.error().message;
  const std::uint8_t b[3] = {1, 2, 3};
  ASSERT_TRUE(port->WriteAll(b, MonotonicNowNs() + kNsPerSecond));
  std::uint8_t in[8];
  ASSERT_EQ(::read(sv[0], in, sizeof(in)), 3);
  EXPECT_EQ(in[2], 3);
  ::close(sv[0]);
}

// The emulator on a socketpair, a DDCMP host on the other end: the link comes up, STATUS
// messages arrive in cycle order, and the line model holds byte by byte: whenever a read
// returns, no byte of a STATUS frame is in that is not yet due (byte i of an n-byte frame is due
// (n - 1 - i) character times before the last). Causality only: a slow reader passes as well.
TEST(EmulatorPeerTest, SendsOnlyWhatIsDueAndNeverAStatusBeforeItsLastByte) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv), 0);
  EmulatorConfig cfg;
  cfg.realtime_priority = 0;
  cfg.lock_memory = false;
  cfg.line_writes = LineWrites::kPerMessage;
  cfg.spin_us = 2000;
  auto emu = PumaEmulator::CreateOnPeer(cfg, sv[0]);
  ASSERT_TRUE(emu) << emu.error().message;
  EXPECT_EQ((*emu)->device_path(), "");
  std::mutex mu;
  std::vector<StatusWrite> writes;
  (*emu)->SetStatusWriteObserver([&](const StatusWrite& w) {
    std::lock_guard<std::mutex> lock(mu);
    writes.push_back(w);
  });
  std::atomic<bool> stop{false};
  std::thread run([&] { (*emu)->Run(stop); });

  auto port = SerialPort::AdoptPeer(sv[1], "socketpair", 38400);
  ASSERT_TRUE(port) << port.error().message;
  DdcmpLink link(AlterDdcmpDefaults());
  DdcmpStreamDecoder decoder;
  std::vector<std::uint8_t> tx;
  link.Start(MonotonicNowNs(), &tx);
  ASSERT_TRUE(port->WriteAll(tx, MonotonicNowNs() + kNsPerSecond));
  std::vector<std::int64_t> cycles;
  std::vector<TimeNs> received;
  std::uint64_t fed = 0;
  std::vector<std::pair<TimeNs, std::uint64_t>> read_log;  // (time after the read, bytes in so far)
  struct Frame {
    std::int64_t cycle;
    std::uint64_t offset, end;
  };
  std::vector<Frame> frames;
  const TimeNs give_up = MonotonicNowNs() + 10 * kNsPerSecond;
  std::uint8_t buf[512];
  while (cycles.size() < 6 && MonotonicNowNs() < give_up) {
    auto n = port->Read(buf, MonotonicNowNs() + 100 * kNsPerMs);
    ASSERT_TRUE(n) << n.error().message;
    if (*n == 0) continue;
    const TimeNs now = MonotonicNowNs();
    std::vector<DecodeEvent> events;
    decoder.Feed(std::span<const std::uint8_t>(buf, *n), &events);
    fed += *n;
    read_log.emplace_back(now, fed);
    tx.clear();
    std::vector<std::vector<std::uint8_t>> delivered;
    for (const DecodeEvent& e : events) {
      const std::size_t before = delivered.size();
      link.OnEvent(e, now, &tx, &delivered);
      if (delivered.size() > before) {
        auto st = DecodeStatus(delivered.back());
        if (st) frames.push_back(Frame{st->cycle, e.offset, e.end_offset});
      }
    }
    for (const auto& payload : delivered) {
      auto st = DecodeStatus(payload);
      ASSERT_TRUE(st) << st.error().message;
      cycles.push_back(st->cycle);
      received.push_back(now);
    }
    if (!tx.empty()) {
      ASSERT_TRUE(port->WriteAll(tx, now + kNsPerSecond));
    }
  }
  stop = true;
  run.join();
  ASSERT_EQ(cycles.size(), 6u);
  EXPECT_TRUE(link.running());
  for (std::size_t i = 1; i < cycles.size(); ++i) EXPECT_EQ(cycles[i], cycles[i - 1] + 1);
  ASSERT_EQ(frames.size(), cycles.size());
  const TimeNs char_ns = CharTimeNs(38400);
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_GE(writes.size(), cycles.size());
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    const auto w = std::find_if(writes.begin(), writes.end(), [&](const StatusWrite& s) { return (s.cycle & 0xFFFF) == cycles[i]; });
    ASSERT_NE(w, writes.end()) << "cycle " << cycles[i];
    EXPECT_GE(w->written_ns, w->due_ns) << "cycle " << cycles[i];
    EXPECT_GE(received[i], w->due_ns) << "cycle " << cycles[i];
    const Frame& f = frames[i];
    for (const auto& [t, in] : read_log) {
      if (in <= f.offset || in > f.end) continue;
      const TimeNs last_in_due = w->due_ns - static_cast<TimeNs>(f.end - in) * char_ns;
      EXPECT_GE(t, last_in_due) << "cycle " << cycles[i] << ": byte " << (in - f.offset - 1) << " of " << (f.end - f.offset)
                                << " was in before it was due";
    }
  }
}

}  // namespace
}  // namespace hpt::puma_alter
