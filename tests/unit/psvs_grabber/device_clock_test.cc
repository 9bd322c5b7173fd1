#include "hpt/psvs_grabber/device_clock.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <random>

namespace hpt::psvs_grabber {
namespace {

// A device clock with an offset and a drift against the host, frames every 28 ms, each
// reaching the host after 400 us plus an exponential latency (mean 2 ms): seeded.
struct Rig {
  TimeNs offset_ns = 1'798'000'000'000'000'000;  // a device on Unix time, the host at boot time
  double drift = 40e-6;                          // the device clock runs 40 ppm slow
  TimeNs min_latency_ns = 400'000;
  double mean_extra_latency_ns = 2e6;
  // Host time of device time d: the true mapping the mapper should find (plus min latency).
  TimeNs HostOf(TimeNs device_ns, TimeNs device0_ns) const {
    return device_ns - offset_ns +
           static_cast<TimeNs>(drift * static_cast<double>(device_ns - device0_ns));
  }
};

TEST(DeviceClockMapperTest, RecoversOffsetAndDriftWithinTheLeastLatency) {
  Rig rig;
  DeviceClockMapper mapper;
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> extra(1.0 / rig.mean_extra_latency_ns);
  const TimeNs device0 = rig.offset_ns + 5 * kNsPerSecond;
  TimeNs last = 0;
  double worst_after_warmup = 0.0;
  for (int i = 0; i < 2000; ++i) {  // 56 s
    const TimeNs device = device0 + static_cast<TimeNs>(i) * 28 * kNsPerMs;
    const TimeNs event_host = rig.HostOf(device, device0);
    const TimeNs received = event_host + rig.min_latency_ns + static_cast<TimeNs>(extra(rng));
    const TimeNs mapped = mapper.Map(device, received);
    EXPECT_LE(mapped, received) << "frame " << i;  // never after its own reception
    if (i > 0) {
      EXPECT_GT(mapped, last) << "frame " << i;
    }
    last = mapped;
    if (i >= 400) {  // after 11 s: a full window with drift
      const double err = static_cast<double>(mapped - event_host);
      worst_after_warmup = std::max(worst_after_warmup, std::abs(err - static_cast<double>(rig.min_latency_ns)));
    }
  }
  // The mapping is late by the least latency (400 us) and otherwise within 100 us; the raw
  // reception time scatters by milliseconds.
  EXPECT_LT(worst_after_warmup, 100e3);
  const DeviceClockEstimate e = mapper.estimate();
  std::printf("mapped - (event + least latency): worst %.1f us after 11 s; drift %.2f ppm (true %.2f)\n",
              worst_after_warmup * 1e-3, e.drift * 1e6, rig.drift * 1e6);
  EXPECT_TRUE(e.drift_estimated);
  EXPECT_NEAR(e.drift, rig.drift, 5e-6);
  EXPECT_EQ(mapper.steps(), 0u);
}

TEST(DeviceClockMapperTest, ShortWindowUsesTheLeastOffsetWithoutDrift) {
  DeviceClockMapper mapper;
  // Latencies 3, 1, 2 ms: the offset is the least one, 1 ms.
  EXPECT_EQ(mapper.Map(1000 * kNsPerMs, 3 * kNsPerMs), 3 * kNsPerMs);
  EXPECT_EQ(mapper.Map(1028 * kNsPerMs, 29 * kNsPerMs), 29 * kNsPerMs);
  EXPECT_EQ(mapper.Map(1056 * kNsPerMs, 58 * kNsPerMs), 57 * kNsPerMs);
  const DeviceClockEstimate e = mapper.estimate();
  EXPECT_FALSE(e.drift_estimated);
  EXPECT_EQ(e.drift, 0.0);
  EXPECT_EQ(e.offset_ns, 1 * kNsPerMs - 1000 * kNsPerMs);
  EXPECT_EQ(e.points, 3u);
}

TEST(DeviceClockMapperTest, AStepOrAClockGoingBackStartsAgain) {
  DeviceClockMapper mapper;
  TimeNs d = 0, h = 0;
  for (int i = 0; i < 10; ++i) {
    d += 28 * kNsPerMs;
    h += 28 * kNsPerMs;
    mapper.Map(d, h + kNsPerMs);
  }
  // The device clock jumps 1 s forward: the pair lies 1 s below the line.
  d += kNsPerSecond + 28 * kNsPerMs;
  h += 28 * kNsPerMs;
  const TimeNs after_step = mapper.Map(d, h + kNsPerMs);
  EXPECT_EQ(mapper.steps(), 1u);
  EXPECT_EQ(mapper.estimate().points, 1u);
  EXPECT_EQ(after_step, h + kNsPerMs);
  // The device clock restarts at 0.
  h += 28 * kNsPerMs;
  const TimeNs after_reset = mapper.Map(5 * kNsPerMs, h + kNsPerMs);
  EXPECT_EQ(mapper.steps(), 2u);
  EXPECT_EQ(after_reset, h + kNsPerMs);
}

TEST(DeviceClockMapperTest, OutputStrictlyIncreasesWhenTheEstimateDrops) {
  DeviceClockMapper mapper;
  // A late first frame (20 ms), then a fast one 1 ms later in device time: the new least
  // offset would map the second before the first.
  const TimeNs a = mapper.Map(0, 20 * kNsPerMs);
  const TimeNs b = mapper.Map(1 * kNsPerMs, 1 * kNsPerMs + 100'000);
  EXPECT_EQ(a, 20 * kNsPerMs);
  EXPECT_EQ(b, a + 1);
}

TEST(DeviceClockConfigTest, BadValuesAreNamed) {
  DeviceClockConfig c;
  c.window_s = 0.0;
  c.max_points = 1;
  c.max_drift_ppm = -3.0;
  c.max_step_ms = 0.0;
  const Status st = c.Validate();
  ASSERT_FALSE(st);
  const std::string& m = st.error().message;
  EXPECT_NE(m.find("window_s: 0"), std::string::npos) << m;
  EXPECT_NE(m.find("max_points: 1"), std::string::npos) << m;
  EXPECT_NE(m.find("max_drift_ppm: -3"), std::string::npos) << m;
  EXPECT_NE(m.find("max_step_ms: 0"), std::string::npos) << m;
  EXPECT_NE(m.find("min_drift_span_s"), std::string::npos) << m;  // 2 > window_s 0
}

}  // namespace
}  // namespace hpt::psvs_grabber
