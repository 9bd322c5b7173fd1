#pragma once
/// @file
/// Real-time scheduling for the link loops (the 28 ms cycle leaves under 2 ms of slack at
/// 38 400 bps, see alter_profile.h).

#include "hpt/core/expected.h"

namespace hpt::puma_alter {

/// Puts the calling thread under SCHED_FIFO at `priority` (1..99) and sets its timer slack to
/// 1 ns. Errors: kInvalidArgument for a priority outside 1..99, kPermissionDenied without
/// CAP_SYS_NICE (the thread keeps its normal scheduling).
Status MakeThreadRealtime(int priority);

}  // namespace hpt::puma_alter
