// The first composed app: a source and a checker as two processes over shared memory and over
// UDP loopback; and its errors on bad input.
#include <gtest/gtest.h>

#include "hpt/testing/env.h"
#include "hpt/testing/process.h"

namespace hpt {
namespace {

using std::chrono::seconds;
using testing::AppPath;
using testing::Process;
using testing::RunProcess;

std::vector<std::string> Args(std::initializer_list<std::string> extra) {
  std::vector<std::string> a{AppPath("frame_check"), "--domain", std::to_string(testing::UniqueDomainId()),
                             "--topic-suffix", testing::UniqueTopicSuffix()};
  a.insert(a.end(), extra);
  return a;
}

void ExpectTwoProcessRun(const std::string& transport, const std::string& width) {
  auto checker = Process::Start(Args({"--role", "check", "--frames", "60", "--rate", "100", "--transport", transport, "--width", width}));
  auto source = RunProcess(Args({"--role", "source", "--frames", "60", "--rate", "100", "--transport", transport, "--width", width}), seconds(60));
  const auto checked = checker.Wait(seconds(60));
  EXPECT_EQ(source.exit_code, 0) << source.output;
  ASSERT_EQ(checked.exit_code, 0) << checked.output;
  EXPECT_NE(checked.output.find("60 frames received, 0 invalid, 0 lost"), std::string::npos) << checked.output;
}

TEST(FrameCheckAppTest, TwoProcessesOverSharedMemoryDeliverEveryVgaFrame) { ExpectTwoProcessRun("shm", "640"); }
TEST(FrameCheckAppTest, TwoProcessesOverSharedMemoryDeliverEverySxgaFrame) { ExpectTwoProcessRun("shm", "1280"); }
TEST(FrameCheckAppTest, TwoProcessesOverUdpLoopbackDeliverEveryFrame) { ExpectTwoProcessRun("loopback", "640"); }

TEST(FrameCheckAppTest, ImageWhoseDeclaredSizeDisagreesIsReportedAndFailsTheRun) {
  const auto r = RunProcess(Args({"--frames", "20", "--rate", "200", "--corrupt-every", "7"}), seconds(60));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("frame 6: declared 641x480 but this image type holds 640x480"), std::string::npos) << r.output;
}

TEST(FrameCheckAppTest, MissingConfigFileIsAClearError) {
  const auto r = RunProcess(Args({"--participant", "/nonexistent/p.yaml"}), seconds(30));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("file /nonexistent/p.yaml does not exist"), std::string::npos) << r.output;
}

TEST(FrameCheckAppTest, MalformedConfigFileIsAClearError) {
  const auto path = testing::MakeTempDir() / "bad.yaml";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("domain_id: [3\n", f);
  std::fclose(f);
  const auto r = RunProcess(Args({"--participant", path.string()}), seconds(30));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("bad.yaml: malformed YAML at line"), std::string::npos) << r.output;
}

TEST(FrameCheckAppTest, UnknownTransportProfileIsAClearError) {
  const auto r = RunProcess(Args({"--transport", "multicast"}), seconds(30));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("'multicast' is not one of {shm, loopback, lan}"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hpt
