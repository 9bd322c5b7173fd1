#include "hpt/framework/domain_lease.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace hpt::framework {

std::string DomainLeasePath(int id, const std::string& dir) {
  return dir + "/hpt_domain_" + std::to_string(id) + ".lock";
}

Expected<int> LeaseDomain(const DomainRange& range, const std::string& dir) {
  const std::string span = "[" + std::to_string(range.first) + ", " + std::to_string(range.first + range.count) + ")";
  if (range.count <= 0 || range.first < 0 || range.first + range.count - 1 > 232) {
    return Unexpected(MakeError(ErrorCode::kInvalidArgument,
                                "domain lease range " + span + " is empty or outside [0, 232]"));
  }
  const int start = range.preferred >= range.first && range.preferred < range.first + range.count
                        ? range.preferred - range.first
                        : 0;
  for (int i = 0; i < range.count; ++i) {
    const int id = range.first + (start + i) % range.count;
    const std::string path = DomainLeasePath(id, dir);
    // Read-only is enough for flock(2), so a file another user created still serves.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CREAT | O_NOCTTY, 0644);
    if (fd < 0) {
      return Unexpected(MakeError(ErrorCode::kIoError, "domain lease " + path + ": " + std::strerror(errno)));
    }
    ::fchmod(fd, 0644);  // the umask's bits back (fails harmlessly on another user's file)
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return id;  // the descriptor stays open: the lease
    const int err = errno;
    ::close(fd);
    if (err != EWOULDBLOCK) {
      return Unexpected(MakeError(ErrorCode::kIoError, "domain lease " + path + ": flock: " + std::strerror(err)));
    }
  }
  return Unexpected(MakeError(ErrorCode::kUnavailable, "every DDS domain id in " + span + " is leased (lock files " +
                                                           DomainLeasePath(range.first, dir) + " and on)"));
}

int LeaseDomainOrPreferred(const DomainRange& range, const char* who) {
  const auto leased = LeaseDomain(range);
  if (leased) return *leased;
  std::fprintf(stderr, "%s: %s; using domain %d unleased\n", who, leased.error().ToString().c_str(), range.preferred);
  return range.preferred;
}

}  // namespace hpt::framework
