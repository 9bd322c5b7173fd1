#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <poll.h>

#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_recovery.h"
#include "hpt/recorder/mcap_writer.h"
#include "hpt/testing/env.h"
#include "recorder_test_util.h"

namespace hpt::recorder {
namespace {

constexpr uint64_t kChunkBytes = 32 * 1024;
constexpr int kChunksBeforeKill = 6;
constexpr int kWaitMs = 20000;

// In a child process: writes messages on two channels forever, reporting each completed chunk's
// count on `report_fd`. Never returns.
[[noreturn]] void WriteForever(const std::string& path, int report_fd, FsyncPolicy fsync) {
  McapWriterOptions o;
  o.compression = Compression::kZstd;
  o.chunk_size_bytes = kChunkBytes;
  o.fsync = fsync;
  auto w = McapWriter::Create(path, o);
  if (!w) _exit(3);
  auto schema = (*w)->AddSchema("test::Payload", "omgidl", "module test { struct Payload { sequence<octet> d; }; };");
  auto a = (*w)->AddChannel("a", "cdr", *schema, {});
  auto b = (*w)->AddChannel("b", "cdr", *schema, {});
  if (!schema || !a || !b) _exit(4);
  std::vector<uint8_t> data(1500);
  uint64_t last_chunks = 0;
  for (uint64_t k = 0;; ++k) {
    for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(k * 31 + i);
    if (!(*w)->WriteMessage(k % 3 == 0 ? *b : *a, 1000 + k, 1000 + k, data)) _exit(5);
    if ((*w)->chunk_count() != last_chunks) {
      last_chunks = (*w)->chunk_count();
      const uint8_t c = static_cast<uint8_t>(std::min<uint64_t>(last_chunks, 255));
      if (::write(report_fd, &c, 1) != 1) _exit(6);
    }
  }
}

// Reads chunk reports until `want` chunks are done. False on timeout or child exit.
bool WaitForChunks(int fd, int want) {
  int seen = 0;
  while (seen < want) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, kWaitMs) <= 0) return false;
    uint8_t c = 0;
    if (::read(fd, &c, 1) != 1) return false;
    seen = c;
  }
  return true;
}

void CheckRecoveredSession(const std::string& in, const std::string& out, int min_chunks) {
  auto rep = RecoverMcap(in, out);
  ASSERT_TRUE(rep) << rep.error().message;
  EXPECT_FALSE(rep->input_complete);
  EXPECT_GE(rep->chunks_kept, static_cast<uint64_t>(min_chunks));
  EXPECT_LE(rep->chunks_dropped, 1u) << "at most the chunk being written when the process died";
  auto r = McapReader::Open(out);
  ASSERT_TRUE(r);
  auto s = (*r)->ReadSummary();
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->statistics->message_count, rep->messages_kept);
  // Every message up to the last kept one is there: sequences are contiguous from 0 per channel,
  // and the payloads are those the child wrote.
  std::map<std::string, uint32_t> next;
  uint64_t k = 0;
  ASSERT_TRUE((*r)->ReadIndexed({}, [&](const MessageView& m) {
    EXPECT_EQ(m.sequence, next[m.channel->topic]++);
    EXPECT_EQ(m.log_time, 1000 + k);
    EXPECT_EQ(m.data.size(), 1500u);
    EXPECT_EQ(m.data[7], static_cast<uint8_t>(k * 31 + 7));
    ++k;
    return true;
  }));
  EXPECT_EQ(k, rep->messages_kept);
}

TEST(McapCrashTest, RecorderKilledWithSigkillLeavesAFileWhoseCompleteChunksRecover) {
  const auto dir = testing::MakeTempDir();
  const std::string path = (dir / "killed.mcap").string();
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    WriteForever(path, fds[1], FsyncPolicy::kNone);
  }
  ::close(fds[1]);
  const bool reached = WaitForChunks(fds[0], kChunksBeforeKill);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(fds[0]);
  ASSERT_TRUE(reached) << "the child did not write " << kChunksBeforeKill << " chunks in time";
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  CheckRecoveredSession(path, (dir / "recovered.mcap").string(), kChunksBeforeKill);
}

TEST(McapCrashTest, FileSizeLimitFailsTheWriteCleanlyAndLeavesARecoverableFile) {
  const auto dir = testing::MakeTempDir();
  const std::string path = (dir / "full.mcap").string();
  constexpr rlim_t kLimitBytes = 200 * 1024;  // a "disk" that fills after a few chunks
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // write(2) then fails with EFBIG instead of killing the process
    rlimit lim{kLimitBytes, kLimitBytes};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(10);
    McapWriterOptions o;
    o.compression = Compression::kNone;
    o.chunk_size_bytes = kChunkBytes;
    auto w = McapWriter::Create(path, o);
    if (!w) _exit(11);
    auto schema = (*w)->AddSchema("test::Payload", "omgidl", "x");
    auto ch = (*w)->AddChannel("a", "cdr", *schema, {});
    std::vector<uint8_t> data(1500, 7);
    Status s = Ok();
    for (uint64_t k = 0; k < 100000 && s; ++k) s = (*w)->WriteMessage(*ch, 1000 + k, 1000 + k, data);
    if (s) _exit(12);                                       // never hit the limit
    if (s.error().code != ErrorCode::kIoError) _exit(13);
    if (s.error().message.find("byte offset") == std::string::npos) _exit(14);
    if (s.error().message.find(path) == std::string::npos) _exit(15);
    if ((*w)->WriteMessage(*ch, 1, 1, data)) _exit(16);     // the failed state sticks
    if ((*w)->Close()) _exit(17);                           // closing cannot succeed either
    _exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "child check failed (see the exit codes in the test)";
  EXPECT_LE(std::filesystem::file_size(path), kLimitBytes);
  auto rep = RecoverMcap(path, (dir / "recovered.mcap").string());
  ASSERT_TRUE(rep) << rep.error().message;
  EXPECT_GE(rep->chunks_kept, 4u) << "200 KiB hold several 32 KiB chunks";
  EXPECT_GT(rep->messages_kept, 0u);
}

TEST(McapCrashTest, WritingToAFullDeviceReturnsAnIoErrorNamingTheFile) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "/dev/full is missing";
  auto w = McapWriter::Create("/dev/full", McapWriterOptions{});
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, ErrorCode::kIoError);
  EXPECT_NE(w.error().message.find("/dev/full"), std::string::npos);
  EXPECT_NE(w.error().message.find(std::strerror(ENOSPC)), std::string::npos) << w.error().message;
}

TEST(McapCrashTest, MissingDirectoryIsNotFound) {
  auto w = McapWriter::Create("/nonexistent-dir-hpt/x.mcap", McapWriterOptions{});
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, ErrorCode::kNotFound);
  EXPECT_NE(w.error().message.find("/nonexistent-dir-hpt/x.mcap"), std::string::npos);
}

}  // namespace
}  // namespace hpt::recorder
