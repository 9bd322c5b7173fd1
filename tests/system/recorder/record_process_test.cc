// The real hpt_record process, killed with SIGKILL in the middle of a session, leaves a file
// from which `hpt_mcap_tool recover` keeps every complete chunk; `hpt_mcap_tool check` reports
// where a cut file ends.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/testing/dds.h"
#include "hpt/testing/env.h"

namespace hpt {
namespace {

namespace fs = std::filesystem;

std::string Bin(const std::string& name) { return (testing::BinaryDir() / "bin" / name).string(); }

pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    FILE* f = std::freopen(log.c_str(), "w", stdout);
    (void)f;
    ::dup2(STDOUT_FILENO, STDERR_FILENO);
    ::setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int RunAndWait(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = Spawn(args, log);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Stops the spawned process when the test leaves early (a failed assertion): SIGTERM, then
// SIGKILL; nothing once it has been reaped (pid set to -1).
struct StopOnExit {
  pid_t pid = -1;
  ~StopOnExit() {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    for (int i = 0; i < 500 && ::waitpid(pid, nullptr, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (::waitpid(pid, nullptr, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(RecordProcessTest, RecorderKilledWithSigkillLeavesAFileThatRecoverKeepsChunkByChunk) {
  const fs::path dir = testing::MakeTempDir();
  const std::string suffix = testing::UniqueTopicSuffix() + "_kill";
  const framework::Topic topic = framework::topics::kRobotState.WithSuffix(suffix);
  const std::string config = (dir / "record.yaml").string();
  std::ofstream(config) << "recorder:\n  chunk_size_bytes: 8192\n  compression: lz4\n  compression_level: 0\n"
                        << "allow: [\"" << topic.name << "\"]\n";
  const std::string out = (dir / "killed.mcap").string();
  // A domain of its own, wiped first: the kill below may spoil its shared-memory ports.
  const int domain = testing::ReservedDomainId(testing::ReservedDomain::kRecorderKill);
  const pid_t rec = Spawn({Bin("hpt_record"), "--config", config, "-o", out, "--domain", std::to_string(domain),
                           "--status-period-s", "0"},
                          (dir / "record.log").string());
  ASSERT_GT(rec, 0);
  StopOnExit guard{rec};

  auto p = testing::MakeTestParticipant("robot", framework::TransportProfile::kShm, domain);
  ASSERT_TRUE(p);
  auto pub = p->CreatePublisher<msg::RobotState>(topic);
  ASSERT_TRUE(pub);
  ASSERT_TRUE((*pub)->WaitForMatch(1, testing::kMatchTimeoutNs)) << ReadText((dir / "record.log").string());
  // Publish until the file holds several chunks, then kill the recorder mid-stream.
  constexpr uintmax_t kBytesBeforeKill = 64 * 1024;
  uint64_t k = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    msg::RobotState s;
    s.header().seq(k);
    s.cycle(static_cast<uint32_t>(k));
    ASSERT_TRUE((*pub)->Publish(s));
    ++k;
    if (k % 50 == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      std::error_code ec;
      if (fs::file_size(out, ec) >= kBytesBeforeKill) break;
    }
  }
  // A few more, far less than a chunk (8 KiB, about 60 states): the file may have just closed a
  // chunk holding everything sent so far, and these must be in the open chunk (or not yet
  // received) when the kill lands, so that the cut loses something whatever the timing.
  for (int extra = 0; extra < 10; ++extra, ++k) {
    msg::RobotState s;
    s.header().seq(k);
    s.cycle(static_cast<uint32_t>(k));
    ASSERT_TRUE((*pub)->Publish(s));
  }
  ASSERT_EQ(::kill(rec, SIGKILL), 0);
  int status = 0;
  ::waitpid(rec, &status, 0);
  guard.pid = -1;
  ASSERT_TRUE(WIFSIGNALED(status)) << "the recorder ended before the kill: " << ReadText((dir / "record.log").string());
  ASSERT_GE(fs::file_size(out), kBytesBeforeKill) << "publishing never filled the file";

  // check: the cut file is reported (exit 1) with the offset where it ends.
  const std::string check_log = (dir / "check.log").string();
  EXPECT_EQ(RunAndWait({Bin("hpt_mcap_tool"), "check", out}, check_log), 1);
  EXPECT_NE(ReadText(check_log).find("problem: byte "), std::string::npos) << ReadText(check_log);

  const std::string recovered = (dir / "recovered.mcap").string();
  const std::string recover_log = (dir / "recover.log").string();
  ASSERT_EQ(RunAndWait({Bin("hpt_mcap_tool"), "recover", out, recovered}, recover_log), 0) << ReadText(recover_log);
  auto r = recorder::McapReader::Open(recovered);
  ASSERT_TRUE(r);
  auto summary = (*r)->ReadSummary();
  ASSERT_TRUE(summary) << summary.error().message;
  ASSERT_TRUE(summary->statistics);
  const uint64_t kept = summary->statistics->message_count;
  EXPECT_GT(kept, 300u) << "64 KiB of lz4 chunks hold hundreds of robot states";
  // Every kept message is one that was published, in order, with none missing before the cut:
  // the recording sequence counts from 0 and the published header.seq matches it.
  uint64_t n = 0;
  ASSERT_TRUE((*r)->ReadIndexed({}, [&](const recorder::MessageView& m) {
    EXPECT_EQ(m.sequence, n);
    EXPECT_EQ(m.channel->topic, topic.name);
    EXPECT_EQ(m.data.size(), 4u + 24u + 16u + 6u * 8u + 48u) << "a RobotState payload";
    ++n;
    return true;
  }));
  EXPECT_EQ(n, kept);
  EXPECT_LT(kept, k) << "the open chunk was lost with the process, as documented";
  const std::string info_log = (dir / "info.log").string();
  EXPECT_EQ(RunAndWait({Bin("hpt_mcap_tool"), "info", recovered}, info_log), 0);
  EXPECT_NE(ReadText(info_log).find(topic.name), std::string::npos) << ReadText(info_log);
  EXPECT_NE(ReadText(info_log).find("hpt::msg::RobotState"), std::string::npos);
  const std::string cat_log = (dir / "cat.log").string();
  EXPECT_EQ(RunAndWait({Bin("hpt_mcap_tool"), "cat", recovered, "--topic", topic.name}, cat_log), 0);
  EXPECT_NE(ReadText(cat_log).find(topic.name + " seq 0 "), std::string::npos) << ReadText(cat_log).substr(0, 400);
  const std::string check2 = (dir / "check2.log").string();
  EXPECT_EQ(RunAndWait({Bin("hpt_mcap_tool"), "check", recovered}, check2), 0) << ReadText(check2);
}

}  // namespace
}  // namespace hpt
