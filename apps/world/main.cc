// hpt_world: the simulated world. A virtual operator (hpt::sim_world, the session's `operator`
// section) moves the TOB or its driver tip along a scripted path (stationary, the section 6 arc
// or trapezium, a line, or a CSV of poses) with a speed profile and hand jitter, and the world
// publishes the ground truth hpt::msg::SimTruth once per robot cycle:
// it is also the camera trigger of the client's grabber twin (one exposure per truth sample,
// triggered at the robot state's arrival; with the session's camera_timing the exposure starts
// after the trigger delay and the grabber continues the truths' motion over it).
//
//   hpt_world --config config/deploy/teach_demo_session.yaml [--participant p.yaml] [--rt-priority 10]
//
// The camera's clock. Each exposure is stamped with this host's CLOCK_MONOTONIC at the moment
// the triggering robot state arrives (the SimTruth header stamp, which the grabber twin gives
// its image), as a real camera on the client PC stamps its frames: not with the robot state's
// stamp, which is on the robot host's clock. The client puts the robot states on this clock
// (docs/architecture.md section 10, "Time across hosts"); the script's clock runs on it too.
//
// The flange pose of a truth is the arm's at the truth's stamp. A robot state carries the pose
// sampled before its STATUS went on the line (its stamp, the sampling instant on the robot
// host's clock), about 17 ms before it arrives here: the world puts that stamp on its own clock
// with the session's clock_sync (as the client does) and continues the motion of the two newest
// robot states at constant velocity to the truth's stamp (tob_tracker::FlangePoseHistory, as the
// tracker does), at most kMaxFlangeLeadNs beyond the newest (further, or with states too far
// apart for a velocity, it holds the newest pose). The
// arm's true step in that cycle is the next correction's, which the image of this very truth
// decides; the lockstep stepper, which knows it, moves the arm along it.
//
// At the first robot state the script is placed rigidly (SimWorld::Place) so that the TOB
// starts at the controller's desired point D in front of the camera (the operator holds it where
// the robot looks), and the script's clock starts once the PBVS loop reports tracking (the
// operator starts moving once the robot has locked on). The path keeps its relation to the TOB:
// with the session's TOB orientation (tob_ypr_deg [90, 0, 0], G facing the camera at D) the
// script's horizontal plane is square to the camera's axis, and the trapezium's bases run along
// the camera's y axis (for the default arm pose, sideways: the arm turns about J1 rather than
// stretching out, which the 451 mm base would not allow), its height along the camera's x axis.
// A play back asked for from the console (msg::SessionCommand, kSessionPlayBack) stops the
// operator where the TOB is: the script's clock holds while the robot plays the path back.
//
// Exit codes: 0 stopped by SIGINT/SIGTERM, 2 bad command line or config, 4 DDS set-up failed.
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include "hpt/cli/command_line.h"
#include "hpt/core/realtime.h"
#include "hpt/core/state_vector.h"
#include "hpt/core/time.h"
#include "hpt/framework/clock_sync.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/teach.h"
#include "hpt/pbvs_controller/pbvs_controller.h"
#include "hpt/sim_world/sim_world.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "session_config.h"

namespace {

hpt::Pose FromMsg(const hpt::msg::StateVector& s) { return hpt::framework::PoseFromMsg(s); }
hpt::msg::StateVector ToMsg(const hpt::Pose& X) { return hpt::framework::PoseToMsg(X); }

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

// The flange pose is continued at most this far beyond the newest robot state's sampling instant.
constexpr hpt::TimeNs kMaxFlangeLeadNs = 100'000'000;


}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"HumanPT simulated world: the virtual operator and the ground truth"};
  std::string config_path, participant_path;
  app.add_option("--config", config_path, "session file (YAML, keys of SessionConfig)")->required();
  app.add_option("--participant", participant_path, "DDS participant config (YAML); default shm, domain 0");
  int rt_priority = 0;
  app.add_option("--rt-priority", rt_priority,
                 "SCHED_FIFO priority of every thread of this process, the middleware's included (0 = normal scheduling)")
      ->check(hpt::cli::Range(0, 99));
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  auto cfg = hpt::client::LoadSessionConfig(config_path);
  if (!cfg) {
    std::fprintf(stderr, "world: %s\n", cfg.error().ToString().c_str());
    return 2;
  }
  auto op = hpt::sim_world::SimWorld::Create(cfg->operator_script);
  if (!op) {
    std::fprintf(stderr, "world: %s\n", op.error().ToString().c_str());
    return 2;
  }
  auto pbvs = hpt::pbvs_controller::PbvsController::Create(cfg->pbvs);
  if (!pbvs) {
    std::fprintf(stderr, "world: %s\n", pbvs.error().ToString().c_str());
    return 2;
  }
  const hpt::Pose X_C_D = (*pbvs)->DesiredInCamera();
  const hpt::Pose X_F_C = cfg->X_F_C();

  hpt::framework::ParticipantConfig pcfg;
  if (!participant_path.empty()) {
    auto p = hpt::LoadConfig<hpt::framework::ParticipantConfig>(participant_path);
    if (!p) {
      std::fprintf(stderr, "world: %s\n", p.error().ToString().c_str());
      return 2;
    }
    pcfg = *p;
  }
  pcfg.name = "world";
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "world: %s\n", participant.error().ToString().c_str());
    return 4;
  }
  auto truth_pub = (*participant)->CreatePublisher<hpt::msg::SimTruth>(
      hpt::framework::topics::kSimTruth, hpt::framework::LateReaderHistory(hpt::framework::topics::kSimTruthHistory));
  if (!truth_pub) {
    std::fprintf(stderr, "world: %s\n", truth_pub.error().ToString().c_str());
    return 4;
  }
  // The robot host's clock, to put the robot states' sampling instants on this host's.
  std::unique_ptr<hpt::framework::ClockSyncClient> clock;
  if (cfg->clock_sync.enabled && cfg->clock_sync.map_stamps) {
    hpt::framework::ClockSyncClientConfig cc;
    cc.period_ms = cfg->clock_sync.period_ms;
    cc.server_id = static_cast<std::uint32_t>(cfg->clock_sync.server_id);
    auto k = hpt::framework::ClockSyncClient::Create(*participant, cc);
    if (!k) {
      std::fprintf(stderr, "world: %s\n", k.error().ToString().c_str());
      return 4;
    }
    clock = std::move(*k);
  }
  hpt::tob_tracker::FlangePoseHistory flange(2);  // the two newest robot states, on this host's clock
  std::mutex mu;
  bool anchored = false;
  std::optional<hpt::TimeNs> script_start_ns;
  std::atomic<bool> tracking{false};
  std::uint64_t seq = 0;
  bool said_done = false;
  hpt::sim_world::SimWorld& oper = *op;
  auto status_sub = (*participant)->CreateSubscriber<hpt::msg::ControllerStatus>(
      hpt::framework::topics::kControllerStatus, [&](const hpt::msg::ControllerStatus& s, const hpt::framework::SampleMeta&) {
        if (s.mode() == hpt::msg::kControlTracking) tracking = true;
      });
  // The robot state handler only hands the state over: the truth is computed and published on
  // the world's own thread, so that a reliable write never runs on the middleware's reception
  // thread (which also delivers the robot states).
  std::condition_variable cv;
  std::optional<hpt::msg::RobotState> pending;
  hpt::TimeNs pending_exposure_ns = 0;
  auto robot_sub = (*participant)->CreateSubscriber<hpt::msg::RobotState>(
      hpt::framework::topics::kRobotState, [&](const hpt::msg::RobotState& r, const hpt::framework::SampleMeta&) {
        const hpt::TimeNs exposure_ns = hpt::MonotonicNowNs();  // the trigger's arrival: this host's clock
        std::lock_guard<std::mutex> lock(mu);
        pending = r;
        pending_exposure_ns = exposure_ns;
        cv.notify_one();
      });
  // A play back asked for from the console (msg::SessionCommand): the operator stops where the
  // TOB is and holds it there, as one who puts the target down, while the robot plays the path.
  std::atomic<bool> play_back{false};
  std::optional<hpt::TimeNs> held_script_ns;  // the script's time it holds at
  auto command_sub = (*participant)->CreateSubscriber<hpt::msg::SessionCommand>(
      hpt::framework::topics::kSessionCommand, [&](const hpt::msg::SessionCommand& c, const hpt::framework::SampleMeta&) {
        if (c.command() == hpt::msg::kSessionPlayBack) play_back = true;
      });
  auto handle = [&](const hpt::msg::RobotState& r, hpt::TimeNs exposure_ns) {
        const hpt::TimeNs t = exposure_ns;
        // Until the robot host's clock is measured the stamps cannot be compared with this
        // host's: the pose is held, and no sample is kept.
        const auto remote_ns = static_cast<hpt::TimeNs>(r.header().stamp_ns());
        const bool on_this_clock = !clock || clock->Estimate().has_value();
        const hpt::Pose X_W_F_sampled = FromMsg(r.w_f());
        if (on_this_clock) (void)flange.Add(clock ? clock->mapping()->RemoteToLocal(remote_ns) : remote_ns, X_W_F_sampled);
        const hpt::Pose X_W_F =
            on_this_clock ? flange.At(t, kMaxFlangeLeadNs).value_or(flange.Latest().value_or(X_W_F_sampled)) : X_W_F_sampled;
        if (!anchored) {
          const hpt::Pose X_W_C = X_W_F * X_F_C;
          oper.Place(X_W_C * X_C_D);
          anchored = true;
          std::printf("world: TOB placed at the desired point, %s; path %.1f mm, script %.1f s\n",
                      hpt::ToString(hpt::ToStateVector(X_W_C * X_C_D), 1).c_str(), oper.path_length_mm(),
                      oper.duration_s());
          std::fflush(stdout);
        }
        if (!script_start_ns && tracking) {
          script_start_ns = t;
          std::printf("world: the robot tracks the TOB: the operator starts\n");
          std::fflush(stdout);
        }
        // Before the operator starts, the script's start (its clock at -1 s).
        hpt::TimeNs ts = script_start_ns ? t - *script_start_ns : -hpt::SecondsToNs(1.0);
        if (play_back && !held_script_ns) {
          held_script_ns = ts;
          std::printf("world: play back asked for: the operator holds the TOB where it is\n");
          std::fflush(stdout);
        }
        if (held_script_ns) ts = *held_script_ns;
        const hpt::sim_world::TruthSample s = oper.At(ts);
        hpt::msg::SimTruth m;
        m.header().stamp_ns(t);
        m.header().seq(seq++);
        m.header().source_id(1);
        m.header().frame_id(1);
        m.w_g(ToMsg(s.X_W_G));
        m.w_p(ToMsg(s.X_W_P));
        m.w_f(ToMsg(X_W_F));
        m.segment(static_cast<std::uint32_t>(s.segment));
        m.done(s.done);
        (void)(*truth_pub)->Publish(m);
        if (s.done && !said_done) {
          said_done = true;
          std::printf("world: the operator has finished the path\n");
          std::fflush(stdout);
        }
      };
  std::thread worker([&] {
    while (true) {
      hpt::msg::RobotState r;
      hpt::TimeNs exposure_ns = 0;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return g_stop.load() || pending.has_value(); });
        if (g_stop) return;
        if (!pending) continue;
        r = *pending;
        exposure_ns = pending_exposure_ns;
        pending.reset();
      }
      handle(r, exposure_ns);
    }
  });
  if (!robot_sub || !status_sub || !command_sub) {
    std::fprintf(stderr, "world: cannot subscribe: %s\n",
                 (!robot_sub ? robot_sub.error() : !status_sub ? status_sub.error() : command_sub.error()).ToString().c_str());
    return 4;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::string path_name = "?";
  for (const auto& e : EnumNames(hpt::sim_world::Script{})) {
    if (e.value == cfg->operator_script.script) path_name = e.name;
  }
  // Every thread (the middleware's reception threads and the truth worker: the capture -> image
  // path) once everything is set up: a start under SCHED_FIFO would hold the CPUs from the
  // serial line's kernel work (hpt/core/realtime.h, MakeProcessRealtime).
  (void)hpt::EnterRealtimeProcess("world", rt_priority);
  std::printf("world: waiting for the robot; operator path %s\n", path_name.c_str());
  std::fflush(stdout);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  worker.join();
  robot_sub->reset();
  status_sub->reset();
  return 0;
}
