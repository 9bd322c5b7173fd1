// hpt_record: records HumanPT DDS topics into MCAP files.
//   hpt_record -o session.mcap                      every discovered hpt/* topic, zstd
//   hpt_record --config record.yaml --participant participant.yaml --calibration psvs.yaml
//   hpt_record --wait-for-command                   start/stop/split by msg::RecorderCommand
// Signals: SIGINT/SIGTERM stop and close the file; SIGUSR1 starts the next file.
// Live counts (per topic: received, written, dropped, rate) every --status-period-s seconds.
// Exit codes: 0 clean stop, 1 runtime error (e.g. full disk: recover the file with
// `hpt_mcap_tool recover`), 2 bad command line or config.
// g++ 12 at -O3 reports a false -Wmaybe-uninitialized inside LoadConfigFromString<T> for this
// config type (T is value-initialized there); silenced for that header only, first included here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "hpt/cli/command_line.h"
#include "hpt/core/config.h"
#pragma GCC diagnostic pop

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "hpt/framework/participant.h"
#include "hpt/framework/participant_options.h"
#include "hpt/recorder/dds_recorder.h"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_split{false};

void OnSignal(int sig) {
  if (sig == SIGUSR1) {
    g_split = true;
  } else {
    g_stop = true;
  }
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

hpt::Expected<hpt::recorder::SessionInfo> MakeSessionInfo(const std::vector<std::string>& calibration_files) {
  hpt::recorder::SessionInfo info;
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  info.metadata["start_time_utc"] = UtcNow();
  info.metadata["host"] = host;
  info.metadata["hpt_version"] = "0.1.0";
  info.metadata["recorder"] = "hpt_record (Fast DDS 2.9, MCAP omgidl/cdr)";
  std::string list;
  for (const auto& path : calibration_files) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return hpt::MakeError(hpt::ErrorCode::kNotFound, "calibration file " + path + " cannot be read");
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const uint64_t now = static_cast<uint64_t>(std::time(nullptr)) * 1'000'000'000ull;
    info.attachments.push_back({now, 0, path, "application/yaml", std::move(bytes)});
    list += (list.empty() ? "" : ",") + path;
  }
  info.metadata["calibration_files"] = list;
  return info;
}

void PrintStatus(const hpt::recorder::RecorderStats& s, std::map<std::string, uint64_t>* last, double period_s) {
  std::printf("-- %s  queue %llu msgs / %.1f MB\n", s.current_file.c_str(),
              static_cast<unsigned long long>(s.queued_messages), static_cast<double>(s.queued_bytes) / 1e6);
  for (const auto& t : s.topics) {
    const double rate = static_cast<double>(t.received - (*last)[t.topic]) / period_s;
    (*last)[t.topic] = t.received;
    std::printf("   %-40s %8llu recv %8llu written %6llu dropped %8.1f Hz %9.1f MB%s\n", t.topic.c_str(),
                static_cast<unsigned long long>(t.received), static_cast<unsigned long long>(t.written),
                static_cast<unsigned long long>(t.dropped), rate, static_cast<double>(t.bytes) / 1e6,
                t.has_schema ? "" : "  (no schema)");
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"Record HumanPT DDS topics into MCAP files"};
  std::string config_path;
  std::string participant_path;
  std::string output;
  std::string compression;
  std::vector<std::string> allow;
  std::vector<std::string> deny;
  std::vector<std::string> topics;
  std::vector<std::string> calibration;
  bool no_discover = false;
  bool wait_for_command = false;
  double duration_s = 0.0;
  double rotate_mb = 0.0;
  double rotate_s = 0.0;
  double status_period_s = 1.0;
  int domain = -1;
  std::string transport;
  app.add_option("--config", config_path, "DdsRecorderConfig YAML (recorder, allow, deny, topics, ...)");
  app.add_option("--participant", participant_path, "ParticipantConfig YAML");
  app.add_option("-o,--output", output, "output file (overrides the config)");
  app.add_option("--compression", compression, "zstd, lz4 or none");
  app.add_option("--allow", allow, "topic pattern to record (repeatable; replaces the config's)");
  app.add_option("--deny", deny, "topic pattern not to record (repeatable)");
  app.add_option("--topic", topics, "topic of topics.h to subscribe to at once (repeatable)");
  app.add_flag("--no-discover", no_discover, "record only the --topic list");
  app.add_flag("--wait-for-command", wait_for_command, "wait for kRecorderStart on the command topic");
  app.add_option("--duration-s", duration_s, "stop after this many seconds (0 = until a signal)")
      ->check(hpt::cli::NonNegative());
  app.add_option("--rotate-mb", rotate_mb, "start a new file every this many MB")
      ->check(hpt::cli::NonNegative());
  app.add_option("--rotate-s", rotate_s, "start a new file every this many seconds of data")
      ->check(hpt::cli::NonNegative());
  app.add_option("--calibration", calibration, "calibration file to attach (repeatable)");
  app.add_option("--status-period-s", status_period_s, "live counts period, s (0 = quiet)")
      ->check(hpt::cli::NonNegative());
  app.add_option("--domain", domain, "DDS domain id (overrides the participant config)")
      ->check(hpt::cli::Range(0, 232));
  app.add_option("--transport", transport, "shm, loopback or lan (overrides the participant config)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  hpt::recorder::DdsRecorderConfig cfg;
  if (!config_path.empty()) {
    auto loaded = hpt::LoadConfig<hpt::recorder::DdsRecorderConfig>(config_path);
    if (!loaded) {
      std::fprintf(stderr, "hpt_record: %s\n", loaded.error().ToString().c_str());
      return 2;
    }
    cfg = *loaded;
  }
  if (!output.empty()) cfg.recorder.output_path = output;
  if (!compression.empty()) {
    auto c = hpt::recorder::ParseCompression(compression);
    if (!c) {
      std::fprintf(stderr, "hpt_record: --compression: %s\n", c.error().message.c_str());
      return 2;
    }
    cfg.recorder.compression = *c;
    if (*c == hpt::recorder::Compression::kLz4) cfg.recorder.compression_level = 0;
  }
  if (!allow.empty()) cfg.allow = allow;
  for (const auto& d : deny) cfg.deny.push_back(d);
  for (const auto& t : topics) cfg.topics.push_back(t);
  if (no_discover) cfg.discover = false;
  if (wait_for_command) cfg.start_immediately = false;
  if (rotate_mb > 0) cfg.recorder.rotate_bytes = static_cast<uint64_t>(rotate_mb * 1e6);
  if (rotate_s > 0) cfg.recorder.rotate_duration_s = rotate_s;

  auto loaded = hpt::framework::ParticipantFromOptions({participant_path, domain, transport}, "hpt_record");
  if (!loaded) {
    std::fprintf(stderr, "hpt_record: %s\n", loaded.error().ToString().c_str());
    return 2;
  }
  hpt::framework::ParticipantConfig pcfg = *loaded;
  auto info = MakeSessionInfo(calibration);
  if (!info) {
    std::fprintf(stderr, "hpt_record: %s\n", info.error().ToString().c_str());
    return 2;
  }
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "hpt_record: %s\n", participant.error().ToString().c_str());
    return 1;
  }
  auto rec = hpt::recorder::DdsRecorder::Create(*participant, cfg, *info);
  if (!rec) {
    std::fprintf(stderr, "hpt_record: %s\n", rec.error().ToString().c_str());
    return rec.error().code == hpt::ErrorCode::kInvalidConfig ? 2 : 1;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGUSR1, OnSignal);
  std::printf("hpt_record: domain %d, %s, output %s\n", pcfg.domain_id,
              cfg.start_immediately ? "recording" : "waiting for a start command", cfg.recorder.output_path.c_str());
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  auto next_status = start + std::chrono::duration<double>(status_period_s);
  std::map<std::string, uint64_t> last;
  int rc = 0;
  while (!g_stop) {
    for (const auto& w : (*rec)->Poll()) std::fprintf(stderr, "hpt_record: warning: %s\n", w.c_str());
    if (g_split.exchange(false)) (*rec)->Split();
    const auto stats = (*rec)->stats();
    if (stats.error) {
      std::fprintf(stderr, "hpt_record: %s\n", stats.error->ToString().c_str());
      rc = 1;
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    if (status_period_s > 0 && now >= next_status) {
      PrintStatus(stats, &last, status_period_s);
      next_status += std::chrono::duration<double>(status_period_s);
    }
    if (duration_s > 0 && now - start >= std::chrono::duration<double>(duration_s)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const hpt::Status s = (*rec)->Stop();
  const auto stats = (*rec)->stats();
  PrintStatus(stats, &last, status_period_s > 0 ? status_period_s : 1.0);
  for (const auto& f : (*rec)->files()) std::printf("wrote %s\n", f.c_str());
  if (!s) {
    std::fprintf(stderr, "hpt_record: %s\n", s.error().ToString().c_str());
    return 1;
  }
  return rc;
}
