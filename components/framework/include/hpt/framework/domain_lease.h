#pragma once
/// @file
/// DDS domain ids leased on this machine, so that processes that each pick a domain of their own
/// (the test suite's processes, hpt_demo without --domain) never pick the same one.
///
/// Fast DDS's shared-memory transport, and every profile on one host, joins all participants of
/// one domain id. Two sessions that drew the same id from their pids met each other: one
/// session's recorder answered another session's console. A lease is an exclusive flock(2) on
/// `<dir>/hpt_domain_<id>.lock`: whoever holds it owns the domain id, and the kernel drops the
/// lock when the last process holding the file descriptor ends (also on a crash or SIGKILL), so a
/// lease never goes stale. The descriptor is inherited by child processes (no FD_CLOEXEC): a
/// session's apps hold their domain as long as any of them runs. Other programs take part with
/// util-linux's flock(1) on the same files (tests/system/console/harness.mjs does). The lock
/// files are never to be deleted: a new file of the same name is another lock.

#include <string>

#include "hpt/core/expected.h"

namespace hpt::framework {

/// Where leases live unless told otherwise: /dev/shm, beside Fast DDS's own shared-memory files,
/// one registry for every user of the machine (the files are created world-readable; a lock
/// needs only read access).
inline constexpr const char* kDomainLeaseDir = "/dev/shm";

/// The ids a lease may take: [first, first + count), tried from `preferred` upwards, wrapping
/// around (a `preferred` outside the range starts at `first`). Domain ids above 232 do not fit
/// Fast DDS's UDP port formula (participant.h): keep ranges within [0, 232].
struct DomainRange {
  int first = 10;
  int count = 200;
  int preferred = 10;
};

/// Leases the first free id of `range` for the rest of this process's life (and its children's,
/// see the file comment) and returns it. A second lease in the same process gets another id.
/// Errors: kInvalidArgument naming the range when it is empty or outside [0, 232];
/// kUnavailable naming the range and `dir` when every id in it is leased; kIoError naming the
/// file and the OS error when a lock file cannot be opened (no such directory, no permission).
Expected<int> LeaseDomain(const DomainRange& range, const std::string& dir = kDomainLeaseDir);

/// LeaseDomain's id, or `range.preferred` unleased when there is no lease to be had, with a line
/// "<who>: <the error>; using domain <preferred> unleased" on stderr (for a program that must run
/// on a domain all the same: it may then meet another process on it).
int LeaseDomainOrPreferred(const DomainRange& range, const char* who);

/// The lock file of domain `id` in `dir`: "<dir>/hpt_domain_<id>.lock".
std::string DomainLeasePath(int id, const std::string& dir = kDomainLeaseDir);

}  // namespace hpt::framework
