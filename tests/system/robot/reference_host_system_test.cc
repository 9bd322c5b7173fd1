// An ALTER host written only from the published reference profile (docs/alter-link.md sections
// 1 and 2 restate it): its own DDCMP framing and CRC-16/ARC, its own STATUS and CORRECTION
// encoding, nothing from the project's codec or adapter. It opens the emulator's pseudo-terminal
// as a serial line, starts DDCMP (STRT until STACK, then ACK), and answers every STATUS with one
// CORRECTION in the reference's modes only: world or tool frame, incremental or cumulative, no
// ENTER bit. The emulator's default (its program enters ALTER when the link is up) must let it
// drive the arm. Waits are on conditions with timeouts, never fixed sleeps.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "hpt/core/realtime.h"
#include "hpt/puma_alter/emulator.h"
#include "hpt/testing/component_harness.h"
#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

// ---- The reference host (self-contained) ---------------------------------------------------

// CRC-16/ARC: polynomial 0xA001 reflected, initial value 0, LSB first, sent low byte first.
std::uint16_t RefCrc(const std::uint8_t* p, std::size_t n) {
  std::uint16_t crc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int b = 0; b < 8; ++b) crc = (crc & 1u) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001u) : static_cast<std::uint16_t>(crc >> 1);
  }
  return crc;
}

void PutCrc(std::vector<std::uint8_t>* v, std::size_t from) {
  const std::uint16_t c = RefCrc(v->data() + from, v->size() - from);
  v->push_back(static_cast<std::uint8_t>(c & 0xFF));
  v->push_back(static_cast<std::uint8_t>(c >> 8));
}

constexpr std::uint8_t kEnq = 0x05, kSoh = 0x81;
constexpr std::uint8_t kAck = 1, kStrt = 6, kStack = 7;

std::vector<std::uint8_t> RefControl(std::uint8_t type, std::uint8_t resp) {
  std::vector<std::uint8_t> v{kEnq, type, 0x40, resp, 0, 1};
  PutCrc(&v, 0);
  return v;
}

std::vector<std::uint8_t> RefData(const std::vector<std::uint8_t>& data, std::uint8_t resp, std::uint8_t num) {
  const std::size_t n = data.size();
  std::vector<std::uint8_t> v{kSoh, static_cast<std::uint8_t>(n & 0xFF), static_cast<std::uint8_t>(((n >> 8) & 0x3F) | 0x40), resp, num, 1};
  PutCrc(&v, 0);
  const std::size_t start = v.size();
  v.insert(v.end(), data.begin(), data.end());
  PutCrc(&v, start);
  return v;
}

std::int32_t GetI32(const std::uint8_t* p) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
                                   static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24);
}
void PutU16(std::vector<std::uint8_t>* v, std::uint16_t x) {
  v->push_back(static_cast<std::uint8_t>(x & 0xFF));
  v->push_back(static_cast<std::uint8_t>(x >> 8));
}
void PutI32(std::vector<std::uint8_t>* v, std::int32_t x) {
  const auto u = static_cast<std::uint32_t>(x);
  for (int i = 0; i < 4; ++i) v->push_back(static_cast<std::uint8_t>((u >> (8 * i)) & 0xFF));
}

// STATUS as the reference lays it out: cycle, flags, 6 joints (0.001 deg), x y z (0.01 mm),
// yaw pitch roll (0.001 deg), little endian.
struct RefStatus {
  std::uint16_t cycle = 0;
  double xyz_mm[3] = {0, 0, 0};
  double ypr_deg[3] = {0, 0, 0};
};

std::optional<RefStatus> ParseRefStatus(const std::vector<std::uint8_t>& d) {
  if (d.size() != 2 + 2 + 6 * 4 + 6 * 4) return std::nullopt;
  RefStatus s;
  s.cycle = static_cast<std::uint16_t>(d[0] | d[1] << 8);
  for (int i = 0; i < 3; ++i) s.xyz_mm[i] = GetI32(&d[28 + 4 * i]) * 0.01;
  for (int i = 0; i < 3; ++i) s.ypr_deg[i] = GetI32(&d[40 + 4 * i]) * 0.001;
  return s;
}

// CORRECTION: echoed cycle, mode (bit 0 tool, bit 1 cumulative), dx dy dz (0.01 mm),
// drx dry drz (0.001 deg).
struct RefCorrection {
  bool tool = false, cumulative = false;
  double d_mm[3] = {0, 0, 0};
  double r_deg[3] = {0, 0, 0};
};

std::vector<std::uint8_t> EncodeRefCorrection(std::uint16_t cycle, const RefCorrection& c) {
  std::vector<std::uint8_t> v;
  PutU16(&v, cycle);
  PutU16(&v, static_cast<std::uint16_t>((c.tool ? 1 : 0) | (c.cumulative ? 2 : 0)));
  for (double d : c.d_mm) PutI32(&v, static_cast<std::int32_t>(std::lround(d * 100.0)));
  for (double r : c.r_deg) PutI32(&v, static_cast<std::int32_t>(std::lround(r * 1000.0)));
  return v;
}

// The host: DDCMP start-up, then one CORRECTION per STATUS from `policy` (which sees every STATUS).
class RefHost {
 public:
  using Policy = std::function<RefCorrection(const RefStatus&)>;

  explicit RefHost(const std::string& device) {
    fd_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) return;
    termios t{};
    ::tcgetattr(fd_, &t);
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, B38400);
    ::cfsetospeed(&t, B38400);
    ::tcsetattr(fd_, TCSANOW, &t);
  }
  ~RefHost() {
    Stop();
    if (fd_ >= 0) ::close(fd_);
  }
  bool open() const { return fd_ >= 0; }

  void Start(Policy policy) {
    policy_ = std::move(policy);
    thread_ = std::thread([this] { Run(); });
  }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  void SetPolicy(Policy policy) {
    std::lock_guard<std::mutex> lock(mu_);
    policy_ = std::move(policy);
  }
  bool running() const { return running_; }
  std::uint64_t statuses() const { return statuses_; }
  std::optional<RefStatus> last() const {
    std::lock_guard<std::mutex> lock(mu_);
    return last_;
  }

 private:
  void Write(const std::vector<std::uint8_t>& v) {
    std::size_t done = 0;
    while (done < v.size()) {
      const ssize_t w = ::write(fd_, v.data() + done, v.size() - done);
      if (w > 0) {
        done += static_cast<std::size_t>(w);
      } else {
        pollfd p{fd_, POLLOUT, 0};
        ::poll(&p, 1, 5);
      }
    }
  }

  // Frames out of the byte stream: fill and stray bytes skipped, both CRCs checked.
  void Parse() {
    for (;;) {
      std::size_t i = 0;
      while (i < buf_.size() && buf_[i] != kEnq && buf_[i] != kSoh) ++i;
      buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(i));
      if (buf_.size() < 8) return;
      if (RefCrc(buf_.data(), 8) != 0) {  // a block followed by its CRC checks to 0
        buf_.erase(buf_.begin());
        continue;
      }
      if (buf_[0] == kEnq) {
        OnControl(buf_[1], buf_[3]);
        buf_.erase(buf_.begin(), buf_.begin() + 8);
        continue;
      }
      const std::size_t count = buf_[1] | static_cast<std::size_t>(buf_[2] & 0x3F) << 8;
      if (buf_.size() < 8 + count + 2) return;
      const std::uint8_t num = buf_[4];
      const bool good = RefCrc(buf_.data() + 8, count + 2) == 0;
      std::vector<std::uint8_t> data(buf_.begin() + 8, buf_.begin() + 8 + static_cast<std::ptrdiff_t>(count));
      buf_.erase(buf_.begin(), buf_.begin() + 8 + static_cast<std::ptrdiff_t>(count) + 2);
      if (good && running_ && num == static_cast<std::uint8_t>(r_ + 1)) {
        r_ = num;
        OnStatus(data);
      }
    }
  }

  void OnControl(std::uint8_t type, std::uint8_t /*resp*/) {
    if (type == kStack && !running_) {
      Write(RefControl(kAck, 0));
      running_ = true;
    }
  }

  void OnStatus(const std::vector<std::uint8_t>& data) {
    const auto s = ParseRefStatus(data);
    if (!s) return;
    RefCorrection c;
    {
      std::lock_guard<std::mutex> lock(mu_);
      last_ = *s;
      c = policy_(*s);
    }
    ++statuses_;
    n_ = static_cast<std::uint8_t>(n_ + 1);
    Write(RefData(EncodeRefCorrection(s->cycle, c), r_, n_));
  }

  void Run() {
    // Under SCHED_FIFO where allowed, as the project's adapter runs (a loaded machine's
    // scheduling delays exceed the exchange's slack); scheduling only, no protocol.
    (void)EnterRealtime("reference host", 20, /*lock_memory=*/false);
    auto next_strt = std::chrono::steady_clock::now();
    std::uint8_t tmp[256];
    while (!stop_) {
      if (!running_ && std::chrono::steady_clock::now() >= next_strt) {
        Write(RefControl(kStrt, 0));
        next_strt += std::chrono::milliseconds(200);
      }
      pollfd p{fd_, POLLIN, 0};
      ::poll(&p, 1, 5);
      for (;;) {
        const ssize_t n = ::read(fd_, tmp, sizeof tmp);
        if (n <= 0) break;
        buf_.insert(buf_.end(), tmp, tmp + n);
      }
      Parse();
    }
  }

  int fd_ = -1;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> statuses_{0};
  mutable std::mutex mu_;
  Policy policy_;
  std::optional<RefStatus> last_;
  std::vector<std::uint8_t> buf_;
  std::uint8_t r_ = 0, n_ = 0;
};

// ---- The test --------------------------------------------------------------------------------

// Polls `pred` until it holds or `timeout_ms` passes (the test helpers' WaitUntil).
bool WaitFor(const std::function<bool()>& pred, int timeout_ms) {
  return testing::WaitUntil(pred, std::chrono::milliseconds(timeout_ms));
}

// R = Rz(yaw) Ry(pitch) Rx(roll), its third column (the tool's z axis in the world).
void ToolZ(const double ypr_deg[3], double z[3]) {
  const double k = M_PI / 180.0;
  const double cy = std::cos(ypr_deg[0] * k), sy = std::sin(ypr_deg[0] * k);
  const double cp = std::cos(ypr_deg[1] * k), sp = std::sin(ypr_deg[1] * k);
  const double cr = std::cos(ypr_deg[2] * k), sr = std::sin(ypr_deg[2] * k);
  z[0] = cy * sp * cr + sy * sr;
  z[1] = sy * sp * cr - cy * sr;
  z[2] = cp * cr;
}

class ReferenceHostTest : public ::testing::Test {
 protected:
  void SetUp() override { Open(EmulatorConfig{}); }  // the defaults: the program enters ALTER at link-up
  void Open(EmulatorConfig cfg) {
    dir_ = testing::MakeTempDir();
    cfg.link_path = (dir_ / "puma").string();
    cfg.realtime_priority = 20;
    auto emu = PumaEmulator::Create(cfg);
    ASSERT_TRUE(emu) << emu.error().message;
    emu_ = std::move(*emu);
    emu_thread_ = std::thread([this] { emu_->Run(stop_); });
    host_ = std::make_unique<RefHost>(emu_->device_path());
    ASSERT_TRUE(host_->open()) << emu_->device_path();
  }
  void TearDown() override { Close(); }
  void Close() {
    host_.reset();
    stop_ = true;
    if (emu_thread_.joinable()) emu_thread_.join();
    emu_.reset();
    stop_ = false;
  }
  // Waits until the host has seen `n` more STATUS messages.
  bool WaitStatuses(std::uint64_t n, int timeout_ms = 4000) {
    const std::uint64_t start = host_->statuses();
    return WaitFor([&] { return host_->statuses() >= start + n; }, timeout_ms);
  }

  std::filesystem::path dir_;
  std::unique_ptr<PumaEmulator> emu_;
  std::atomic<bool> stop_{false};
  std::thread emu_thread_;
  std::unique_ptr<RefHost> host_;
};

TEST_F(ReferenceHostTest, ReferenceOnlyHostEntersTheLinkAndDrivesTheArmInEveryMode) {
  // Zero corrections until the link is up and the first STATUS has come.
  host_->Start([](const RefStatus&) { return RefCorrection{}; });
  ASSERT_TRUE(WaitFor([&] { return host_->running() && host_->statuses() >= 3; }, 4000)) << "no STATUS after DDCMP start-up";
  const EmulatorSnapshot s0 = emu_->Snapshot();
  EXPECT_TRUE(s0.in_alter) << "the program did not enter ALTER at link-up";
  EXPECT_EQ(s0.program_entries, 1u);
  EXPECT_EQ(s0.all_missed, 0u) << "misses before the host could answer";
  const RefStatus nominal = *host_->last();

  // 1. World, incremental: +0.5 mm in x for 20 STATUS messages.
  std::atomic<int> left{20};
  host_->SetPolicy([&](const RefStatus&) {
    RefCorrection c;
    if (left > 0) {
      c.d_mm[0] = 0.5;
      --left;
    }
    return c;
  });
  ASSERT_TRUE(WaitFor([&] { return left.load() == 0; }, 4000));
  ASSERT_TRUE(WaitStatuses(4));  // the last step is seen two STATUS later (deadline phase)
  const std::uint64_t missed1 = emu_->Snapshot().all_missed;
  RefStatus a = *host_->last();
  EXPECT_NEAR(a.xyz_mm[0] - nominal.xyz_mm[0], 10.0, 0.02 + 0.5 * static_cast<double>(missed1));
  EXPECT_NEAR(a.xyz_mm[1], nominal.xyz_mm[1], 0.02);
  EXPECT_NEAR(a.xyz_mm[2], nominal.xyz_mm[2], 0.02);

  // 2. World, cumulative: the whole offset from the nominal location, (0, 0, -5) mm: the arm
  // goes back from +10 mm in x and down 5 mm, limited to 2.8 mm per cycle on the way.
  host_->SetPolicy([](const RefStatus&) {
    RefCorrection c;
    c.cumulative = true;
    c.d_mm[2] = -5.0;
    return c;
  });
  ASSERT_TRUE(WaitStatuses(12));
  RefStatus b = *host_->last();
  EXPECT_NEAR(b.xyz_mm[0], nominal.xyz_mm[0], 0.02);
  EXPECT_NEAR(b.xyz_mm[1], nominal.xyz_mm[1], 0.02);
  EXPECT_NEAR(b.xyz_mm[2] - nominal.xyz_mm[2], -5.0, 0.02);

  // 3. Tool, incremental: 0.3 mm along the tool's z axis for 10 STATUS messages.
  const std::uint64_t missed_before3 = emu_->Snapshot().all_missed;
  left = 10;
  host_->SetPolicy([&](const RefStatus&) {
    RefCorrection c;
    c.tool = true;
    if (left > 0) {
      c.d_mm[2] = 0.3;
      --left;
    }
    return c;
  });
  ASSERT_TRUE(WaitFor([&] { return left.load() == 0; }, 4000));
  ASSERT_TRUE(WaitStatuses(4));
  const double missed3 = static_cast<double>(emu_->Snapshot().all_missed - missed_before3);
  RefStatus c = *host_->last();
  double z[3];
  ToolZ(b.ypr_deg, z);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.xyz_mm[i] - b.xyz_mm[i], 3.0 * z[i], 0.02 + 0.3 * missed3) << "axis " << i;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.ypr_deg[i], b.ypr_deg[i], 0.002) << "angle " << i;

  // 4. World, incremental rotation about the world z axis: 0.1 deg for 10 STATUS messages turns
  // the yaw by 1 deg (Rz(d) Rz(yaw) Ry Rx = Rz(yaw + d) Ry Rx) and leaves the position.
  const std::uint64_t missed_before4 = emu_->Snapshot().all_missed;
  left = 10;
  host_->SetPolicy([&](const RefStatus&) {
    RefCorrection r;
    if (left > 0) {
      r.r_deg[2] = 0.1;
      --left;
    }
    return r;
  });
  ASSERT_TRUE(WaitFor([&] { return left.load() == 0; }, 4000));
  ASSERT_TRUE(WaitStatuses(4));
  const double missed4 = static_cast<double>(emu_->Snapshot().all_missed - missed_before4);
  RefStatus d = *host_->last();
  EXPECT_NEAR(d.ypr_deg[0] - c.ypr_deg[0], 1.0, 0.002 + 0.1 * missed4);
  EXPECT_NEAR(d.ypr_deg[1], c.ypr_deg[1], 0.002);
  EXPECT_NEAR(d.ypr_deg[2], c.ypr_deg[2], 0.002);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.xyz_mm[i], c.xyz_mm[i], 0.02);

  // The controller's own view agrees with what the host was told, and nothing held the arm.
  const EmulatorSnapshot s = emu_->Snapshot();
  EXPECT_TRUE(s.in_alter);
  EXPECT_EQ(s.holds, 0u);
  EXPECT_EQ(s.entries, 1u);
  EXPECT_LE(s.all_missed, 3u) << "a loaded machine may delay a few answers, not more";
  std::printf("reference host: %llu STATUS answered, %llu missed, %llu valid corrections\n",
              static_cast<unsigned long long>(host_->statuses()), static_cast<unsigned long long>(s.all_missed),
              static_cast<unsigned long long>(s.corrections_valid));
}

// Corrections take effect at the cycle's deadline: the one answering STATUS k is first seen in
// STATUS k + 2, never in k + 1, whenever within the deadline it landed.
TEST_F(ReferenceHostTest, CorrectionAnsweringStatusKIsSeenInStatusKPlus2) {
  std::mutex mu;
  std::vector<std::pair<std::uint16_t, double>> xs;  // cycle, x
  std::optional<std::uint16_t> moved_at;
  host_->Start([&](const RefStatus& s) {
    std::lock_guard<std::mutex> lock(mu);
    xs.emplace_back(s.cycle, s.xyz_mm[0]);
    RefCorrection c;
    if (xs.size() == 10) {
      c.d_mm[0] = 1.0;  // one step, answering this STATUS
      moved_at = s.cycle;
    }
    return c;
  });
  ASSERT_TRUE(WaitFor([&] { return host_->statuses() >= 16; }, 4000));
  host_->Stop();
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_TRUE(moved_at.has_value());
  std::optional<std::uint16_t> first_seen;
  for (std::size_t i = 1; i < xs.size(); ++i) {
    if (!first_seen && xs[i].second - xs[0].second > 0.5) first_seen = xs[i].first;
  }
  ASSERT_TRUE(first_seen.has_value()) << "the step never showed";
  EXPECT_EQ(static_cast<std::uint16_t>(*first_seen - *moved_at), 2u);
  EXPECT_EQ(emu_->Snapshot().all_missed, 0u);
}

// The behaviour before the program entered ALTER (alter_entry host): a host without the ENTER
// extension gets STATUS but never moves the arm.
TEST_F(ReferenceHostTest, WithHostEntryAReferenceOnlyHostCannotMoveTheArm) {
  Close();
  EmulatorConfig cfg;
  cfg.alter_entry = AlterEntry::kHost;
  Open(cfg);
  host_->Start([](const RefStatus&) {
    RefCorrection c;
    c.d_mm[0] = 0.5;
    return c;
  });
  ASSERT_TRUE(WaitFor([&] { return host_->statuses() >= 10; }, 4000));
  const EmulatorSnapshot s = emu_->Snapshot();
  EXPECT_FALSE(s.in_alter);
  EXPECT_EQ(s.moves, 0u);
  EXPECT_EQ(s.all_missed, 0u) << "no misses out of ALTER";
}

}  // namespace
}  // namespace hpt::puma_alter
