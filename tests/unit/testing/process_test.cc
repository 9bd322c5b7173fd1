#include "hpt/testing/process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>

namespace hpt::testing {
namespace {

constexpr auto kTimeout = std::chrono::seconds(30);

TEST(ProcessTest, OutputExitCodeAndEnvironmentOverrides) {
  ASSERT_EQ(::setenv("HPT_PROCESS_TEST_KEPT", "kept", 1), 0);
  ASSERT_EQ(::setenv("HPT_PROCESS_TEST_REPLACED", "old", 1), 0);
  const auto r = RunProcess(
      {"/bin/sh", "-c",
       "echo $HPT_PROCESS_TEST_KEPT $HPT_PROCESS_TEST_REPLACED $HPT_PROCESS_TEST_NEW; echo err >&2; exit 7"},
      kTimeout, {"HPT_PROCESS_TEST_REPLACED=new", "HPT_PROCESS_TEST_NEW=added"});
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.exit_code, 7);
  EXPECT_NE(r.output.find("kept new added\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("err\n"), std::string::npos) << "stderr is captured too: " << r.output;
}

TEST(ProcessTest, AProgramThatCannotBeStartedGivesExitCode127AndSaysWhy) {
  const auto r = RunProcess({"/nonexistent/hpt_no_such_app", "--x"}, kTimeout);
  EXPECT_EQ(r.exit_code, 127);
  EXPECT_NE(r.output.find("cannot exec /nonexistent/hpt_no_such_app"), std::string::npos) << r.output;
}

TEST(ProcessTest, ASignalledChildReportsTheSignal) {
  Process p = Process::Start({"/bin/sleep", "30"});
  p.Signal(SIGTERM);
  const auto r = p.Wait(kTimeout);
  EXPECT_EQ(r.exit_code, 128 + SIGTERM);
}

}  // namespace
}  // namespace hpt::testing
