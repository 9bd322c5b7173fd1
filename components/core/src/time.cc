#include "hpt/core/time.h"

#include <ctime>

namespace hpt {

namespace {
TimeNs Read(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}
}  // namespace

TimeNs MonotonicNowNs() { return Read(CLOCK_MONOTONIC); }

TimeNs SteadyClock::NowNs() const { return MonotonicNowNs(); }

const SteadyClock& SteadyClock::Instance() {
  static const SteadyClock clock;
  return clock;
}

TimeNs WallClockOffsetNs() {
  const TimeNs m0 = Read(CLOCK_MONOTONIC);
  const TimeNs r = Read(CLOCK_REALTIME);
  const TimeNs m1 = Read(CLOCK_MONOTONIC);
  return r - (m0 + (m1 - m0) / 2);
}

}  // namespace hpt
