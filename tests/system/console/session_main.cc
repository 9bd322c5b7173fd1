// hpt_console_test_session: a small live session for the console's tests, in one process over
// Fast DDS shared memory: the real grabber twin, blob extractor, tracker (triangulating), PBVS
// controller and path store components, with a robot state and a rendered complex image every
// 1/rate s (the TOB circling 20 mm about 620 mm in front of the camera, the flange fixed).
//   hpt_console_test_session --domain 190 --rate-hz 30 --duration-s 20
// The components answer live settings as in hpt_client; the path store records once `record`
// is switched on (e.g. by hpt_console), or from the start with --record. Exit codes: 0 done, 1 a component failed, 2 bad command line.
#include "hpt/cli/command_line.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <thread>

#include "hpt/blob_extractor/blob_extractor_component.h"
#include "hpt/core/pose.h"
#include "hpt/core/time.h"
#include "hpt/framework/component.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/participant.h"
#include "hpt/path_store/path_store_component.h"
#include "hpt/pbvs_controller/pbvs_component.h"
#include "hpt/psvs_grabber/psvs_grabber_component.h"
#include "hpt/tob_tracker/tob_tracker_component.h"

namespace {
std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"A small live session (twin, vision, PBVS, path store) for the console's tests"};
  int domain = 0;
  double rate_hz = 30.0;
  double duration_s = 20.0;
  std::string suffix;
  app.add_option("--domain", domain, "DDS domain id")->check(hpt::cli::Range(0, 232));
  app.add_option("--rate-hz", rate_hz, "images per second")->check(hpt::cli::Positive());
  app.add_option("--duration-s", duration_s, "run time, s")->check(hpt::cli::Positive());
  app.add_option("--topic-suffix", suffix, "appended to every topic name");
  bool record = false;
  app.add_flag("--record", record, "the path store records from the start (else once `record` is switched on)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  hpt::framework::ParticipantConfig pcfg;
  pcfg.name = "hpt_console_test_session";
  pcfg.domain_id = domain;
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "session: %s\n", participant.error().ToString().c_str());
    return 1;
  }
  hpt::psvs_grabber::PsvsGrabberComponentConfig gc;
  gc.topic_suffix = suffix;
  gc.source_id = 1;
  hpt::blob_extractor::BlobExtractorComponentConfig ec;
  ec.topic_suffix = suffix;
  hpt::tob_tracker::TobTrackerComponentConfig tc;
  tc.triangulate = true;
  tc.topic_suffix = suffix;
  hpt::pbvs_controller::PbvsComponentConfig bc;
  bc.topic_suffix = suffix;
  hpt::path_store::PathStoreComponentConfig sc;
  sc.topic_suffix = suffix;
  sc.recorder.recording_delay_cycles = 3;
  sc.record_on_start = record;
  auto g = hpt::psvs_grabber::PsvsGrabberComponent::Create(gc, *participant);
  auto e = hpt::blob_extractor::BlobExtractorComponent::Create(ec, *participant);
  auto t = hpt::tob_tracker::TobTrackerComponent::Create(tc, *participant);
  auto b = hpt::pbvs_controller::PbvsComponent::Create(bc, *participant);
  auto s = hpt::path_store::PathStoreComponent::Create(sc, *participant);
  const hpt::Error* failure = !g ? &g.error() : !e ? &e.error() : !t ? &t.error() : !b ? &b.error() : !s ? &s.error() : nullptr;
  if (failure != nullptr) {
    std::fprintf(stderr, "session: %s\n", failure->ToString().c_str());
    return 1;
  }
  hpt::psvs_grabber::PsvsGrabberComponent* grabber = g->get();
  auto robot = (*participant)->CreatePublisher<hpt::msg::RobotState>(hpt::framework::topics::kRobotState.WithSuffix(suffix));
  if (!robot) {
    std::fprintf(stderr, "session: %s\n", robot.error().ToString().c_str());
    return 1;
  }
  // The operator's session commands, as hpt_client takes them (it ends teaching and plays back);
  // this session only says that it got one.
  auto session_commands = (*participant)->CreateSubscriber<hpt::msg::SessionCommand>(
      hpt::framework::topics::kSessionCommand.WithSuffix(suffix),
      [](const hpt::msg::SessionCommand& m, const hpt::framework::SampleMeta&) {
        std::printf("session: session command %u (seq %llu)%s\n", m.command(),
                    static_cast<unsigned long long>(m.header().seq()),
                    m.command() == hpt::msg::kSessionPlayBack ? ": play back" : "");
        std::fflush(stdout);
      });
  if (!session_commands) {
    std::fprintf(stderr, "session: %s\n", session_commands.error().ToString().c_str());
    return 1;
  }
  hpt::framework::Executor executor;
  executor.Add(std::move(*g));
  executor.Add(std::move(*e));
  executor.Add(std::move(*t));
  executor.Add(std::move(*b));
  executor.Add(std::move(*s));
  if (hpt::Status st = executor.Start(); !st) {
    std::fprintf(stderr, "session: %s\n", st.error().ToString().c_str());
    return 1;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::printf("session: domain %d, %.0f images/s for %.0f s\n", domain, rate_hz, duration_s);
  std::fflush(stdout);
  const hpt::Pose X_W_F = hpt::MakePose(hpt::RotationExp({0.0, 0.0, 0.0}), {0.0, 650.0, 650.0});
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  std::uint64_t seq = 0;
  std::uint64_t failed = 0;
  while (!g_stop && std::chrono::steady_clock::now() - start < std::chrono::duration<double>(duration_s)) {
    const double time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double a = 2.0 * M_PI * time_s / 8.0;  // one turn in 8 s
    const hpt::Pose X_C_G = hpt::MakePose(hpt::RotationExp({0.3, 0.0, 0.0}) * Eigen::Vector3d(1, -1, -1).asDiagonal() *
                                              hpt::RotationExp({0.0, 0.0, 0.5}),
                                          {-40.0 + 20.0 * std::cos(a), 8.0 + 20.0 * std::sin(a), 620.0});
    const hpt::TimeNs now = hpt::MonotonicNowNs();
    hpt::msg::RobotState rs;
    rs.header().stamp_ns(now);
    rs.header().seq(seq);
    rs.header().frame_id(1);
    rs.cycle(static_cast<std::uint32_t>(seq));
    rs.w_f(hpt::framework::PoseToMsg(X_W_F));
    (void)(*robot)->Publish(rs);
    if (!grabber->PublishSyntheticInCamera(X_C_G, now)) ++failed;
    ++seq;
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  executor.Stop();
  std::printf("session: %llu images sent (%llu failed)\n", static_cast<unsigned long long>(seq),
              static_cast<unsigned long long>(failed));
  return 0;
}
