#include "hpt/puma_alter/realtime.h"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <cstring>
#include <string>

namespace hpt::puma_alter {

Status MakeThreadRealtime(int priority) {
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
  if (priority < 1 || priority > 99) {
    return MakeError(ErrorCode::kInvalidArgument, "realtime_priority " + std::to_string(priority) + " is outside 1..99");
  }
  sched_param p{};
  p.sched_priority = priority;
  const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p);
  if (rc != 0) {
    return MakeError(ErrorCode::kPermissionDenied,
                     "SCHED_FIFO priority " + std::to_string(priority) + " refused: " + std::strerror(rc));
  }
  return Ok();
}

}  // namespace hpt::puma_alter
