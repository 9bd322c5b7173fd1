// Domain leases (domain_lease.h): an id is held by one process at a time, and given back by the
// kernel when its holder ends.
#include "hpt/framework/domain_lease.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include "hpt/testing/env.h"

namespace hpt::framework {
namespace {

// A forked child that leases from `range` in `dir`, writes the id (or -1 on an error) to
// `result_fd` and keeps its lease until the parent closes `release_fd`.
struct Child {
  pid_t pid = -1;
  int release_fd = -1;
  int result_fd = -1;
};

Child LeaseInChild(const DomainRange& range, const std::string& dir) {
  int release[2], result[2];
  EXPECT_EQ(::pipe(release), 0);
  EXPECT_EQ(::pipe(result), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Only its own two pipe ends: an inherited end of another child's pipe would keep that
    // child from ever seeing its release.
    for (int fd = 3; fd < 1024; ++fd) {
      if (fd != release[0] && fd != result[1]) ::close(fd);
    }
    const auto id = LeaseDomain(range, dir);
    const int v = id ? *id : -1;
    if (::write(result[1], &v, sizeof v) != sizeof v) ::_exit(2);
    char c;
    while (::read(release[0], &c, 1) > 0) {
    }
    ::_exit(0);
  }
  ::close(release[0]);
  ::close(result[1]);
  return {pid, release[1], result[0]};
}

int ResultOf(const Child& c) {
  int v = -2;
  EXPECT_EQ(::read(c.result_fd, &v, sizeof v), static_cast<ssize_t>(sizeof v));
  return v;
}

void End(Child& c) {
  ::close(c.release_fd);
  ::close(c.result_fd);
  int status = 0;
  ::waitpid(c.pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST(DomainLeaseTest, EachIdHasOneHolderAndComesBackWhenItsHolderEnds) {
  const std::string dir = testing::MakeTempDir().string();
  const DomainRange range{40, 3, 41};

  Child a = LeaseInChild(range, dir);
  EXPECT_EQ(ResultOf(a), 41);  // the preferred id first
  Child b = LeaseInChild(range, dir);
  EXPECT_EQ(ResultOf(b), 42);
  Child c = LeaseInChild(range, dir);
  EXPECT_EQ(ResultOf(c), 40);  // wrapped around
  Child d = LeaseInChild(range, dir);
  EXPECT_EQ(ResultOf(d), -1);  // all three held
  End(d);

  End(b);  // 42 is free again, and only 42
  Child e = LeaseInChild(range, dir);
  EXPECT_EQ(ResultOf(e), 42);
  End(a);
  End(c);
  End(e);
  EXPECT_TRUE(std::filesystem::exists(DomainLeasePath(41, dir)));
}

TEST(DomainLeaseTest, ASecondLeaseInOneProcessGetsAnotherId) {
  const std::string dir = testing::MakeTempDir().string();
  Child c = LeaseInChild({60, 2, 60}, dir);  // holds 60
  ASSERT_EQ(ResultOf(c), 60);
  // In this process: 60 is taken, so 61; then the range is full.
  const auto first = LeaseDomain({60, 2, 60}, dir);
  ASSERT_TRUE(first) << first.error().ToString();
  EXPECT_EQ(*first, 61);
  const auto second = LeaseDomain({60, 2, 61}, dir);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::kUnavailable);
  EXPECT_NE(second.error().message.find("[60, 62)"), std::string::npos) << second.error().message;
  End(c);
}

TEST(DomainLeaseTest, BadRangesAndDirectoriesAreNamed) {
  const auto empty = LeaseDomain({10, 0, 10}, "/tmp");
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  const auto high = LeaseDomain({230, 10, 230}, "/tmp");
  ASSERT_FALSE(high);
  EXPECT_NE(high.error().message.find("[230, 240)"), std::string::npos) << high.error().message;
  const auto nodir = LeaseDomain({10, 5, 10}, "/nonexistent/hpt");
  ASSERT_FALSE(nodir);
  EXPECT_EQ(nodir.error().code, ErrorCode::kIoError);
  EXPECT_NE(nodir.error().message.find("/nonexistent/hpt/hpt_domain_10.lock"), std::string::npos)
      << nodir.error().message;
}

}  // namespace
}  // namespace hpt::framework
