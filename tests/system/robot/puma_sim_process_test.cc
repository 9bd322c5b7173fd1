// apps/puma_sim as a separate process: the adapter link opens the device it links, enters
// ALTER, moves the arm, and the process reports the cycles on stdout and exits cleanly on
// SIGTERM. Bad command lines exit with code 2 and name the culprit.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "hpt/puma_alter/adapter_link.h"
#include "hpt/testing/env.h"

extern char** environ;

namespace hpt::puma_alter {
namespace {

// Starts `args` with stdout and stderr to `log` (and stdin from `stdin_fd` when >= 0); returns
// the pid.
pid_t Spawn(const std::vector<std::string>& args, const std::filesystem::path& log, int stdin_fd = -1) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (stdin_fd >= 0) posix_spawn_file_actions_adddup2(&fa, stdin_fd, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

int WaitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kSim = (testing::BinaryDir() / "bin" / "hpt_puma_sim").string();

TEST(PumaSimProcessTest, AdapterDrivesTheArmOfTheSimulatorProcess) {
  const auto dir = testing::MakeTempDir();
  const auto link_path = dir / "puma";
  const auto log = dir / "sim.log";
  const pid_t pid = Spawn({kSim, "--link", link_path.string(), "--rt-priority", "20"}, log);
  ASSERT_GT(pid, 0);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!std::filesystem::exists(link_path) && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(std::filesystem::exists(link_path)) << ReadAll(log);
  AdapterLinkConfig cfg;
  cfg.device = link_path.string();
  cfg.realtime_priority = 20;
  auto link = AdapterLink::Open(cfg);
  ASSERT_TRUE(link) << link.error().message;
  std::atomic<int> states{0};
  std::atomic<double> x0{0}, x1{0};
  (*link)->SetStateCallback([&](const RobotStateSample& s) {
    if ((s.flags & kStateInAlter) == 0) return;
    if (states++ == 0) x0 = s.w_f.x_mm;
    x1 = s.w_f.x_mm;
  });
  std::thread run([&] { (*link)->Run(); });
  const auto stop_at = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  while (std::chrono::steady_clock::now() < stop_at) {
    ScrewCommand c;
    c.world_frame = true;
    c.v_mm_s = {40, 0, 0};
    (*link)->SetScrew(c);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  (*link)->Stop();
  run.join();
  kill(pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid), 0);
  EXPECT_GE(states.load(), 40);
  EXPECT_GT(x1.load() - x0.load(), 40.0 * 0.028 * 30);  // at least 30 cycles' worth of 1.12 mm
  const std::string out = ReadAll(log);
  EXPECT_NE(out.find("puma_sim: controller on /dev/pts/"), std::string::npos) << out;
  EXPECT_NE(out.find("link up"), std::string::npos) << out;
}

// The console: the program enters ALTER at link-up by itself, and leaves and re-enters it on
// the commands "leave" and "enter" (an adapter that never sends ENTER sees both).
TEST(PumaSimProcessTest, ConsoleCommandsLeaveAndEnterAlter) {
  const auto dir = testing::MakeTempDir();
  const auto link_path = dir / "puma";
  const auto log = dir / "sim.log";
  int in[2];
  ASSERT_EQ(::pipe2(in, O_CLOEXEC), 0);
  const pid_t pid = Spawn({kSim, "--link", link_path.string(), "--rt-priority", "20", "--no-dds", "--console"}, log, in[0]);
  ASSERT_GT(pid, 0);
  ::close(in[0]);
  const auto say = [&](const std::string& line) { return ::write(in[1], line.data(), line.size()) == static_cast<ssize_t>(line.size()); };
  const auto until = [](const std::function<bool()>& pred) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(4);
    while (!pred() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return pred();
  };
  ASSERT_TRUE(until([&] { return std::filesystem::exists(link_path); })) << ReadAll(log);
  AdapterLinkConfig cfg;
  cfg.device = link_path.string();
  cfg.realtime_priority = 20;
  cfg.adapter.auto_enter = false;
  auto link = AdapterLink::Open(cfg);
  ASSERT_TRUE(link) << link.error().message;
  std::atomic<bool> in_alter{false};
  (*link)->SetStateCallback([&](const RobotStateSample& s) { in_alter = (s.flags & kStateInAlter) != 0; });
  std::thread run([&] { (*link)->Run(); });
  EXPECT_TRUE(until([&] { return in_alter.load(); })) << "the program did not enter ALTER at link-up";
  ASSERT_TRUE(say("leave\n"));
  EXPECT_TRUE(until([&] { return !in_alter.load(); })) << "leave";
  ASSERT_TRUE(say("meteor\nenter\n"));
  EXPECT_TRUE(until([&] { return in_alter.load(); })) << "enter";
  (*link)->Stop();
  run.join();
  ::close(in[1]);
  kill(pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid), 0);
  EXPECT_NE(ReadAll(log).find("console command 'meteor' is neither enter nor leave"), std::string::npos) << ReadAll(log);
}

TEST(PumaSimProcessTest, BadFaultSpecificationExitsWithCodeTwoAndNamesIt) {
  const auto log = testing::MakeTempDir() / "sim.log";
  const pid_t pid = Spawn({kSim, "--fault", "meteor@3"}, log);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(WaitExit(pid), 2);
  EXPECT_NE(ReadAll(log).find("unknown kind 'meteor'"), std::string::npos) << ReadAll(log);
}

TEST(PumaSimProcessTest, UnsupportedBaudRateExitsWithCodeTwoAndNamesIt) {
  const auto log = testing::MakeTempDir() / "sim.log";
  const pid_t pid = Spawn({kSim, "--baud", "9600"}, log);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(WaitExit(pid), 2);
  // Refused on the command line, naming the option, the value and the rates there are.
  EXPECT_NE(ReadAll(log).find("--baud: 9600 not in {19200,38400}"), std::string::npos) << ReadAll(log);
}

}  // namespace
}  // namespace hpt::puma_alter
