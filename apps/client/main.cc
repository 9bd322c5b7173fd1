// hpt_client: the client PC of the paper in one process. Composes the library components
// through framework::Executor from one session file: the grabber (PsvsGrabberComponent, the
// complex-image twin triggered by the simulated world's truth), the blob extractor, the TOB
// tracker (running the triangulator in its handler), the PBVS controller (stepped on each image
// or on each robot state) and the path store; runs the teaching session's phases, saves the
// taught path (paper text and CSV), then plays it back by publishing set points. Teaching ends
// when the simulated operator is done, or when the operator asks to play back
// (hpt/teach/session_command kSessionPlayBack, the console's "play back" button): the path so far
// is saved and played back, whatever the session's `playback` and --no-playback say.
//
//   hpt_client --config config/deploy/teach_demo_session.yaml --out out/demo
//   hpt_client --config ... --play out/demo/taught_path.csv     (playback only)
//   hpt_client --config ... --rt-priority 10   (every thread under SCHED_FIFO 10, as in the demo)
//
// Link loss. While teaching, a watchdog on the robot-state stream (session
// robot_state_timeout_ms, 3 ALTER cycles by default) finds the link lost: recording stops with a
// link_lost break in the path, the PBVS holds (a zero screw at once, status kControlLinkLost) and
// the log says "link lost". When robot states return, the PBVS re-acquires the TOB and resumes on
// its ramp; recording resumes in a new segment once the loop tracks again (session resume_cycles
// statuses under resume_error_mm). A link lost for session link_lost_timeout_s (5 s) ends the
// session: the path up to the break is saved (ending in that break) and the exit code is 9.
//
// The robot host's clock (session clock_sync). Before it tracks, the client measures the offset
// of the ALTER adapter's CLOCK_MONOTONIC from its own (the adapter's clock server, id 1) and
// waits for an estimate within clock_sync.max_uncertainty_ms (1 ms); without one after
// clock_sync.timeout_s it refuses to run (exit 10, naming the bound, the uncertainty reached and
// the replies counted). It keeps measuring all session long; the tracker puts every robot-state
// stamp on this host's clock (the camera's) before it enters the flange pose history, and the
// PBVS puts its screws' image stamps on the robot host's clock, on which the adapter checks
// them (docs/architecture.md section 10, "Time across hosts"). The link watchdog times robot
// states by their arrival here, so it needs no mapping.
//
// Exit codes: 0 done, 2 bad command line or config, 3 no robot (not in ALTER in time),
// 4 the TOB was never tracked, 5 the robot reached a limit (out of reach: stopped safely),
// 6 the TOB was lost for too long, 7 the path could not be saved or loaded, 8 timeout,
// 9 the robot states stopped for link_lost_timeout_s while teaching (the ALTER adapter or its
// link is down; the path up to the break is saved), 10 the robot host's clock could not be
// measured within clock_sync.max_uncertainty_ms in clock_sync.timeout_s, 130 interrupted.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include "hpt/blob_extractor/blob_extractor_component.h"
#include "hpt/cli/command_line.h"
#include "hpt/core/realtime.h"
#include "hpt/core/time.h"
#include "hpt/framework/clock_sync.h"
#include "hpt/framework/component.h"
#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/sim.h"
#include "hpt/path_store/path.h"
#include "hpt/path_store/path_store_component.h"
#include "hpt/pbvs_controller/pbvs_component.h"
#include "hpt/psvs_grabber/psvs_grabber_component.h"
#include "hpt/tob_tracker/tob_tracker_component.h"
#include "operator_settings.h"
#include "session_config.h"

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

using Clock = std::chrono::steady_clock;
using hpt::client::SessionConfig;

void Say(const char* fmt, const std::string& a = "") {
  std::printf("client: ");
  std::printf(fmt, a.c_str());
  std::printf("\n");
  std::fflush(stdout);
}

// What the session's phase logic watches: the latest robot state (its flags), the latest truth
// (the operator's `done`) and the TOB states (tracked at all, lost for how long). Readers only:
// the stages themselves are the library components.
class SessionWatch {
 public:
  /// `resume_error_mm`: the position error under which a tracking status counts as tracked.
  hpt::Status Open(hpt::framework::Participant& p, double resume_error_mm) {
    resume_error_mm_ = resume_error_mm;
    hpt::framework::EndpointOpener open(p);
    HPT_TRY(open.Reader<hpt::msg::RobotState>(hpt::framework::topics::kRobotState, &robot_sub_,
                                              [this](const hpt::msg::RobotState& s, const hpt::framework::SampleMeta&) {
                                                std::lock_guard<std::mutex> lock(mutex_);
                                                robot_ = s;
                                                robot_rx_ = Clock::now();
                                              }));
    HPT_TRY(open.Reader<hpt::msg::ControllerStatus>(
        hpt::framework::topics::kControllerStatus, &status_sub_,
        [this](const hpt::msg::ControllerStatus& s, const hpt::framework::SampleMeta&) {
          const double e = std::hypot(s.error_f()[0], s.error_f()[1], s.error_f()[2]);
          if (s.mode() == hpt::msg::kControlTracking && e < resume_error_mm_) {
            ++tracked_streak_;
          } else {
            tracked_streak_ = 0;
          }
        }));
    // The operator's requests (the console's "play back").
    HPT_TRY(open.Reader<hpt::msg::SessionCommand>(
        hpt::framework::topics::kSessionCommand, &session_sub_,
        [this](const hpt::msg::SessionCommand& m, const hpt::framework::SampleMeta&) {
          if (m.command() == hpt::msg::kSessionPlayBack) play_requested_ = true;
        }));
    HPT_TRY(open.Reader<hpt::msg::SimTruth>(hpt::framework::topics::kSimTruth, &truth_sub_,
                                            [this](const hpt::msg::SimTruth& t, const hpt::framework::SampleMeta&) {
                                              std::lock_guard<std::mutex> lock(mutex_);
                                              truth_ = t;
                                            }));
    return open.Reader<hpt::msg::TobState>(hpt::framework::topics::kTobState, &tob_sub_,
                                           [this](const hpt::msg::TobState& s, const hpt::framework::SampleMeta&) {
                                             ++states_;
                                             if (s.status() == hpt::msg::kTobFull) ++full_;
                                             if (s.status() == hpt::msg::kTobNoWorldPose) ++no_world_pose_;
                                             latest_status_ = s.status();
                                           });
  }
  void Close() {
    session_sub_.reset();
    status_sub_.reset();
    tob_sub_.reset();
    truth_sub_.reset();
    robot_sub_.reset();
  }
  std::optional<hpt::msg::RobotState> robot() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return robot_;
  }
  std::optional<hpt::msg::SimTruth> truth() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return truth_;
  }
  /// The operator asked (hpt/teach/session_command) to end teaching and play the path back.
  bool play_requested() const { return play_requested_.load(); }
  std::uint64_t states() const { return states_.load(); }
  std::uint64_t full_states() const { return full_.load(); }
  /// TOB states seen without a flange pose at their capture time (kTobNoWorldPose).
  std::uint64_t no_world_pose_states() const { return no_world_pose_.load(); }
  /// The latest TobState's status; 0 before the first.
  std::uint32_t latest_status() const { return latest_status_.load(); }
  /// When the latest robot state arrived (empty before the first).
  std::optional<Clock::time_point> robot_received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return robot_rx_;
  }
  /// Consecutive controller statuses tracking under the resume bound.
  int tracked_streak() const { return tracked_streak_.load(); }
  void ResetTrackedStreak() { tracked_streak_ = 0; }

 private:
  mutable std::mutex mutex_;
  std::optional<hpt::msg::RobotState> robot_;
  std::optional<Clock::time_point> robot_rx_;
  double resume_error_mm_ = 0.0;
  std::atomic<int> tracked_streak_{0};
  std::unique_ptr<hpt::framework::Subscriber<hpt::msg::ControllerStatus>> status_sub_;
  std::optional<hpt::msg::SimTruth> truth_;
  std::atomic<std::uint64_t> states_{0};
  std::atomic<std::uint64_t> full_{0};
  std::atomic<std::uint64_t> no_world_pose_{0};
  std::atomic<std::uint32_t> latest_status_{0};
  std::unique_ptr<hpt::framework::Subscriber<hpt::msg::RobotState>> robot_sub_;
  std::unique_ptr<hpt::framework::Subscriber<hpt::msg::SimTruth>> truth_sub_;
  std::unique_ptr<hpt::framework::Subscriber<hpt::msg::SessionCommand>> session_sub_;
  std::atomic<bool> play_requested_{false};
  std::unique_ptr<hpt::framework::Subscriber<hpt::msg::TobState>> tob_sub_;
};

struct Client {
  SessionConfig cfg;
  std::shared_ptr<hpt::framework::Participant> participant;
  hpt::framework::Executor executor;  // owns the components, in pipeline order
  hpt::psvs_grabber::PsvsGrabberComponent* grabber = nullptr;
  hpt::pbvs_controller::PbvsComponent* pbvs = nullptr;
  hpt::tob_tracker::TobTrackerComponent* tracker = nullptr;
  hpt::path_store::PathStoreComponent* store = nullptr;
  SessionWatch watch;
  std::unique_ptr<hpt::framework::Publisher<hpt::msg::ControllerSettings>> settings_pub;
  // What the components report: an operator's value (hpt_console) survives the phase changes.
  hpt::client::OperatorSettings operator_settings;

  // The phase's `record`, the other fields as the components last reported them (the session
  // file's values before their first report).
  void PublishSettings(bool record) {
    hpt::msg::ControllerSettings s;
    s.zcamera_offset_mm(cfg.pbvs.zcamera_offset_mm);
    s.offset_mm({cfg.pbvs.offset_mm.x(), cfg.pbvs.offset_mm.y(), cfg.pbvs.offset_mm.z()});
    s.offset_deg({cfg.pbvs.offset_deg.x(), cfg.pbvs.offset_deg.y(), cfg.pbvs.offset_deg.z()});
    s.stop_on_current_location(cfg.pbvs.stop_on_current_location);
    s.record(record);
    s.record_of(cfg.path_store.recorder.record_of == hpt::path_store::PathOf::kP ? hpt::msg::kPathOfP : hpt::msg::kPathOfG);
    s.recording_delay_cycles(static_cast<std::uint32_t>(cfg.path_store.recorder.recording_delay_cycles));
    s = operator_settings.Compose(s, record);
    s.header().stamp_ns(hpt::MonotonicNowNs());
    (void)settings_pub->Publish(s);
  }

  // Robot flags of the latest state: 0 none, else the kRobot* bits that stop a session.
  std::uint32_t RobotFault() const {
    const auto r = watch.robot();
    if (!r) return 0;
    return r->flags() & (hpt::msg::kRobotLimitHit | hpt::msg::kRobotError);
  }

  // Builds the components of the session file into the executor (not yet started).
  hpt::Status Compose() {
    hpt::psvs_grabber::PsvsGrabberComponentConfig gc;
    gc.twin = cfg.twin;
    gc.trigger = hpt::psvs_grabber::GrabberTrigger::kSimTruth;
    gc.timing_enabled = cfg.camera_timing_enabled;
    gc.timing = cfg.camera_timing;
    gc.source_id = 1;
    HPT_ASSIGN_OR_RETURN(auto g, hpt::psvs_grabber::PsvsGrabberComponent::Create(gc, participant));
    hpt::blob_extractor::BlobExtractorComponentConfig ec;
    ec.extractor = cfg.extractor;
    HPT_ASSIGN_OR_RETURN(auto e, hpt::blob_extractor::BlobExtractorComponent::Create(ec, participant));
    // The triangulator runs inside the tracker's handler (no StereoPoints hop: the measured
    // capture -> CORRECTION latency of the composed client stays that of one stage).
    hpt::tob_tracker::TobTrackerComponentConfig tc;
    tc.tracker = cfg.tracker;
    tc.triangulate = true;
    tc.triangulator = cfg.triangulator;
    HPT_ASSIGN_OR_RETURN(auto t, hpt::tob_tracker::TobTrackerComponent::Create(tc, participant));
    hpt::pbvs_controller::PbvsComponentConfig pc;
    pc.controller = cfg.pbvs;
    pc.hand_eye_xyz_mm = cfg.twin.x_f_c_mm;
    pc.hand_eye_ypr_deg = cfg.twin.x_f_c_ypr_deg;
    pc.step_on = cfg.session.loop_on_image ? hpt::pbvs_controller::StepTrigger::kTobState
                                           : hpt::pbvs_controller::StepTrigger::kRobotState;
    HPT_ASSIGN_OR_RETURN(auto b, hpt::pbvs_controller::PbvsComponent::Create(pc, participant));
    HPT_ASSIGN_OR_RETURN(auto s, hpt::path_store::PathStoreComponent::Create(cfg.path_store, participant));
    HPT_ASSIGN_OR_RETURN(settings_pub,
                         participant->CreatePublisher<hpt::msg::ControllerSettings>(hpt::framework::topics::kControllerSettings));
    grabber = g.get();
    pbvs = b.get();
    tracker = t.get();
    store = s.get();
    executor.Add(std::move(g));
    executor.Add(std::move(e));
    executor.Add(std::move(t));
    executor.Add(std::move(b));
    executor.Add(std::move(s));
    HPT_TRY(operator_settings.Open(*participant));
    return watch.Open(*participant, cfg.session.resume_error_mm);
  }
};

bool WaitFor(const std::function<bool()>& cond, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (!cond()) {
    if (g_stop || Clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// Watches the robot's limit/error flags for `limit_cycles` consecutive cycles.
class FaultWatch {
 public:
  explicit FaultWatch(int cycles) : cycles_(cycles) {}
  bool Tripped(const Client& c) {
    const auto r = c.watch.robot();
    if (!r || r->cycle() == last_cycle_) return false;
    last_cycle_ = r->cycle();
    flags_ = r->flags();
    if (c.RobotFault() != 0) {
      ++count_;
      missed_ = std::max(missed_, r->missed_cycles());
    } else {
      count_ = 0;
      missed_ = 0;
    }
    return count_ >= cycles_;
  }
  std::string Describe() const {
    std::string s;
    if (flags_ & hpt::msg::kRobotLimitHit) s += "limit";
    if (flags_ & hpt::msg::kRobotError) s += s.empty() ? "error" : " and error";
    return s + " flag at robot cycle " + std::to_string(last_cycle_);
  }
  /// Why the controller raised it: missed cycles (late CORRECTIONs) or a refused correction.
  std::string Cause() const {
    if (missed_ > 0) {
      return "the controller held the arm after " + std::to_string(missed_) +
             " missed ALTER cycles in a row (CORRECTIONs arrived after their deadline: the machine is overloaded "
             "or the line too slow)";
    }
    return "the operator's path leaves the robot's reach";
  }

 private:
  int cycles_;
  int count_ = 0;
  std::uint32_t last_cycle_ = 0xffffffffu;
  std::uint32_t flags_ = 0;
  std::uint32_t missed_ = 0;
};

int SavePath(const Client& c, const hpt::path_store::Path& path, const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  const auto txt = out / "taught_path.txt", csv = out / "taught_path.csv";
  if (auto s = hpt::path_store::WritePathText(txt, path); !s) {
    Say("cannot save the path: %s", s.error().ToString());
    return 7;
  }
  if (auto s = hpt::path_store::WritePathCsv(csv, path); !s) {
    Say("cannot save the path: %s", s.error().ToString());
    return 7;
  }
  (void)c;
  std::printf("client: saved %zu path points in %d segment(s) to %s and %s\n", path.points.size(),
              hpt::path_store::SegmentCount(path), txt.c_str(), csv.c_str());
  for (const auto& b : path.breaks) {
    std::printf("client: break before point %d: %s, from %.3f s to %.3f s\n", b.before_index,
                std::string(hpt::path_store::BreakReasonName(b.reason)).c_str(), b.start_time_s, b.end_time_s);
  }
  std::fflush(stdout);
  return 0;
}

// A path file: CSV (by its .csv extension) or the paper's plain text.
hpt::Expected<hpt::path_store::Path> LoadPath(const std::filesystem::path& file) {
  return file.extension() == ".csv" ? hpt::path_store::ReadPathCsv(file) : hpt::path_store::ReadPathText(file);
}

int Playback(Client& c, const std::filesystem::path& file) {
  auto path = LoadPath(file);
  if (!path) {
    Say("cannot play back: %s", path.error().ToString());
    return 7;
  }
  path->of = hpt::path_store::PathOf::kP;
  (void)c.pbvs->Deactivate();  // the loop stops commanding screws: set points only from now on
  if (auto s = c.store->StartPlayback(*path); !s) {
    Say("cannot play back: %s", s.error().ToString());
    return 7;
  }
  std::printf("client: playing back %zu points from %s\n", path->points.size(), file.c_str());
  std::fflush(stdout);
  if (!WaitFor([&] { return c.store->playing(); }, 5.0)) {
    Say("playback did not start (no robot state?)");
    return 3;
  }
  FaultWatch watch(c.cfg.session.limit_cycles);
  const auto t0 = Clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(c.cfg.session.playback_timeout_s);
  while (c.store->playing()) {
    if (g_stop) return 130;
    if (watch.Tripped(c)) {
      Say("the robot reported its %s during playback: playback stopped, the arm holds", watch.Describe() + " (" + watch.Cause() + ")");
      return 5;
    }
    if (Clock::now() > deadline) {
      Say("playback timed out");
      return 8;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::printf("client: playback finished in %.1f s\n", std::chrono::duration<double>(Clock::now() - t0).count());
  std::fflush(stdout);
  return 0;
}

int Teach(Client& c, const std::filesystem::path& out) {
  Say("teaching: waiting for the TOB to be tracked");
  if (!WaitFor([&] { return c.watch.full_states() >= 3; }, c.cfg.session.acquire_timeout_s)) {
    const auto r = c.watch.robot();
    const auto no_pose = c.watch.no_world_pose_states();
    std::printf("client: the TOB was never seen with its three sources (%llu images rendered, %llu TOB states, %llu "
                "full, %llu without a flange pose at their capture time; last robot cycle %u): %s\n",
                static_cast<unsigned long long>(c.grabber->published()), static_cast<unsigned long long>(c.watch.states()),
                static_cast<unsigned long long>(c.watch.full_states()), static_cast<unsigned long long>(no_pose),
                r ? r->cycle() : 0u,
                no_pose > 0 ? "no robot state lies within tracker.max_flange_extrapolation_ms of the images' capture "
                              "times: are the robot states' stamps on this host's clock (clock_sync)?"
                            : "is the world running, the TOB in view, and do robot states still arrive?");
    std::fflush(stdout);
    return 4;
  }
  c.PublishSettings(true);
  Say("teaching: recording (the operator moves the TOB)");
  FaultWatch watch(c.cfg.session.limit_cycles);
  const auto& ss = c.cfg.session;
  const auto deadline = Clock::now() + std::chrono::duration<double>(ss.teach_timeout_s);
  auto lost_since = Clock::now();
  bool lost = false;
  // The robot-state watchdog.
  bool link_lost = false, reacquiring = false, states_back = false;
  Clock::time_point link_lost_at{}, last_state_at{};
  int segment = 0;
  int code = 0;
  auto ms_since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
  while (true) {
    if (g_stop) {
      code = 130;
      break;
    }
    const auto rx = c.watch.robot_received();
    const double age_ms = rx ? ms_since(*rx) : 0.0;
    if (!link_lost && rx && age_ms > ss.robot_state_timeout_ms) {
      link_lost = true;
      reacquiring = false;
      states_back = false;
      link_lost_at = Clock::now();
      last_state_at = *rx;
      c.pbvs->LinkLost();
      c.store->BeginBreak(hpt::path_store::BreakReason::kLinkLost);
      c.watch.ResetTrackedStreak();
      const auto r = c.watch.robot();
      std::printf("client: link lost: no robot state for %.0f ms (%.1f ALTER cycles) after robot cycle %u: recording "
                  "stopped (a link_lost break), the arm holds (zero screw, status link_lost)\n",
                  age_ms, age_ms / 28.0, r ? r->cycle() : 0u);
      std::fflush(stdout);
    }
    if (link_lost) {
      // Back once robot states arrive again with the controller in ALTER: an outage longer than
      // its missed-cycle limit made it hold the arm, leave ALTER and raise its error flag, which
      // the adapter's ENTER clears. Until then the loop holds: the flags are the outage's, not a
      // fault of the session.
      const auto r = c.watch.robot();
      if (rx && *rx > last_state_at && !states_back) {
        states_back = true;
        const bool in_alter = r && (r->flags() & hpt::msg::kRobotInAlter) != 0;
        std::printf("client: robot states back after %.2f s (robot cycle %u)%s\n",
                    std::chrono::duration<double>(*rx - last_state_at).count(), r ? r->cycle() : 0u,
                    in_alter ? "" : "; the controller left ALTER during the outage: waiting for the adapter to re-enter");
        std::fflush(stdout);
      }
      const bool ready = states_back && r && (r->flags() & hpt::msg::kRobotInAlter) != 0 &&
                         (r->flags() & (hpt::msg::kRobotError | hpt::msg::kRobotLimitHit)) == 0 &&
                         ms_since(*rx) <= ss.robot_state_timeout_ms;
      if (ready) {
        std::printf("client: link back after %.2f s (robot cycle %u, in ALTER): re-acquiring the TOB before recording "
                    "resumes\n",
                    std::chrono::duration<double>(Clock::now() - last_state_at).count(), r->cycle());
        std::fflush(stdout);
        link_lost = false;
        states_back = false;
        reacquiring = true;
        c.watch.ResetTrackedStreak();
        c.pbvs->LinkRestored();
        watch = FaultWatch(ss.limit_cycles);
        lost = false;  // the TOB-lost timer restarts with the link
      } else if (Clock::now() - link_lost_at > std::chrono::duration<double>(ss.link_lost_timeout_s)) {
        std::printf("client: link lost for good: %s for %.1f s (link_lost_timeout_s %.1f): session ended, the path up "
                    "to the break is saved (exit 9)\n",
                    states_back ? "robot states but the controller not back in ALTER" : "no robot state",
                    ms_since(last_state_at) / 1000.0, ss.link_lost_timeout_s);
        std::fflush(stdout);
        code = 9;
        break;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        continue;
      }
    }
    if (reacquiring && c.watch.tracked_streak() >= ss.resume_cycles) {
      reacquiring = false;
      c.store->EndBreak(hpt::path_store::BreakReason::kLinkLost);
      ++segment;
      std::printf("client: TOB re-acquired (%d statuses tracking under %.1f mm): recording resumed in segment %d\n",
                  ss.resume_cycles, ss.resume_error_mm, segment);
      std::fflush(stdout);
    }
    const auto truth = c.watch.truth();
    if (truth && truth->done()) break;
    if (c.watch.play_requested()) {
      std::printf("client: the operator asked to play the path back: teaching ends here\n");
      std::fflush(stdout);
      break;
    }
    if (watch.Tripped(c)) {
      std::printf("client: the robot reported its %s: %s. Session stopped safely: the loop no longer moves the arm, "
                  "the path so far is saved.\n",
                  watch.Describe().c_str(), watch.Cause().c_str());
      code = 5;
      break;
    }
    // A TOB seen without a flange pose at its capture time moves nothing either: lost for the loop.
    const std::uint32_t status = c.watch.latest_status();
    const bool lost_now = status == hpt::msg::kTobLost || status == hpt::msg::kTobNoWorldPose;
    if (lost_now && !lost) lost_since = Clock::now();
    lost = lost_now;
    if (lost && Clock::now() - lost_since > std::chrono::duration<double>(ss.lost_timeout_s)) {
      std::printf("client: the TOB has been lost for %.1f s: session stopped safely (the arm holds), the path so far is "
                  "saved.\n",
                  ss.lost_timeout_s);
      code = 6;
      break;
    }
    if (Clock::now() > deadline) {
      Say("teaching timed out");
      code = 8;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // The path ends in a break saying why: the end of the operator's script, the link lost for
  // good (the break that is open, as long as the session waited), the TOB lost, or a stop.
  using hpt::path_store::BreakReason;
  const BreakReason reason = code == 0 ? BreakReason::kEnd
                             : code == 9 ? BreakReason::kLinkLost
                             : code == 6 ? BreakReason::kTobLost
                                         : BreakReason::kOperatorStop;
  c.store->FinishPath(reason, code == 9 ? ms_since(last_state_at) / 1000.0 : 0.0);
  if (code != 0) (void)c.pbvs->Deactivate();  // zero screws: the adapter sends zero corrections
  c.PublishSettings(false);
  // Let the recorder see the settings before the path is read (reliable, usually < 1 ms).
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const hpt::path_store::Path path = c.store->path();
  if (path.points.empty()) {
    Say("no path point was recorded");
    return code != 0 ? code : 7;
  }
  if (const int s = SavePath(c, path, out); s != 0) return s;
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"HumanPT client: grabber twin, blob extractor, triangulator, TOB tracker, PBVS and path store"};
  std::string config_path, participant_path, out_dir = "out/demo", play_file;
  bool no_playback = false;
  app.add_option("--config", config_path, "session file (YAML, keys of SessionConfig)")->required();
  app.add_option("--participant", participant_path, "DDS participant config (YAML); default shm, domain 0");
  app.add_option("--out", out_dir, "folder for the taught path files");
  app.add_option("--play", play_file, "play this path file back (CSV or paper text) instead of teaching");
  app.add_flag("--no-playback", no_playback, "teach only");
  int rt_priority = 0;
  app.add_option("--rt-priority", rt_priority,
                 "SCHED_FIFO priority of every thread of this process, the middleware's included (0 = normal scheduling)")
      ->check(hpt::cli::Range(0, 99));
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  auto cfg = hpt::client::LoadSessionConfig(config_path);
  if (!cfg) {
    std::fprintf(stderr, "client: %s\n", cfg.error().ToString().c_str());
    return 2;
  }
  hpt::framework::ParticipantConfig pcfg;
  pcfg.name = "client";
  if (!participant_path.empty()) {
    auto p = hpt::LoadConfig<hpt::framework::ParticipantConfig>(participant_path);
    if (!p) {
      std::fprintf(stderr, "client: %s\n", p.error().ToString().c_str());
      return 2;
    }
    pcfg = *p;
    pcfg.name = "client";
  }
  if (!play_file.empty()) {
    // Check the file before anything starts: a malformed row is reported with its line.
    if (auto path = LoadPath(play_file); !path) {
      std::fprintf(stderr, "client: cannot play back: %s\n", path.error().ToString().c_str());
      return 7;
    } else if (path->points.empty()) {
      std::fprintf(stderr, "client: cannot play back: %s holds no path point\n", play_file.c_str());
      return 7;
    }
  }
  auto participant = hpt::framework::Participant::Create(pcfg);
  if (!participant) {
    std::fprintf(stderr, "client: %s\n", participant.error().ToString().c_str());
    return 2;
  }
  auto fail = [](const hpt::Error& e) {
    std::fprintf(stderr, "client: %s\n", e.ToString().c_str());
    return 2;
  };
  // The robot host's clock: asked at once, so that the exchanges run while the components are
  // composed.
  const auto& cs = cfg->clock_sync;
  std::unique_ptr<hpt::framework::ClockSyncClient> clock;
  if (cs.enabled) {
    hpt::framework::ClockSyncClientConfig cc;
    cc.period_ms = cs.period_ms;
    cc.server_id = static_cast<std::uint32_t>(cs.server_id);
    auto k = hpt::framework::ClockSyncClient::Create(*participant, cc);
    if (!k) return fail(k.error());
    clock = std::move(*k);
  }
  Client c;
  c.cfg = *cfg;
  c.participant = *participant;
  if (auto s = c.Compose(); !s) return fail(s.error());
  if (clock) {
    std::printf("client: waiting for the robot host's clock (clock server id %d, offset within +- %.3f ms, at most %.1f s)\n",
                cs.server_id, cs.max_uncertainty_ms, cs.timeout_s);
    std::fflush(stdout);
    auto o = clock->WaitForEstimate(static_cast<hpt::TimeNs>(cs.max_uncertainty_ms * 1e6), hpt::SecondsToNs(cs.timeout_s));
    if (!o) {
      std::printf("client: refusing to track: %s; the bound is clock_sync.max_uncertainty_ms %.3f, the wait "
                  "clock_sync.timeout_s %.1f: is the ALTER adapter running with its clock server (id %d) and reachable?\n",
                  o.error().message.c_str(), cs.max_uncertainty_ms, cs.timeout_s, cs.server_id);
      std::fflush(stdout);
      return 10;
    }
    std::printf("client: the robot host's clock: offset %+.6f s +- %.3f ms (round trip %.3f ms, %llu replies); %s\n",
                hpt::NsToSeconds(o->offset_ns), static_cast<double>(o->uncertainty_ns) * 1e-6,
                static_cast<double>(o->delay_ns) * 1e-6, static_cast<unsigned long long>(clock->replies()),
                cs.map_stamps ? "robot-state stamps go on this host's clock, screw stamps on the robot host's"
                              : "stamps NOT mapped (clock_sync.map_stamps false)");
    std::fflush(stdout);
    if (cs.map_stamps) {
      c.tracker->SetClockMapping(clock->mapping());
      c.pbvs->SetClockMapping(clock->mapping());
    }
  }
  if (auto s = c.executor.Start(); !s) return fail(s.error());
  // Every thread (the middleware's reception threads, the grabber's render thread: the whole
  // image -> screw path) once the components are up: a start under SCHED_FIFO would hold the
  // CPUs from the serial line's kernel work (hpt/core/realtime.h, MakeProcessRealtime).
  (void)hpt::EnterRealtimeProcess("client", rt_priority);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  Say(c.cfg.session.loop_on_image
          ? "components up (grabber, blob extractor, tob tracker with its triangulator, pbvs on each image, path "
            "store); waiting for the robot"
          : "components up (grabber, blob extractor, tob tracker with its triangulator, pbvs on each robot cycle, "
            "path store); waiting for the robot");
  int code = 0;
  if (!WaitFor([&] {
        const auto r = c.watch.robot();
        return r && (r->flags() & hpt::msg::kRobotInAlter) != 0;
      }, c.cfg.session.robot_timeout_s)) {
    Say("no robot state in ALTER: is the ALTER adapter running on this domain?");
    code = g_stop ? 130 : 3;
  } else if (!play_file.empty()) {
    code = Playback(c, play_file);
  } else {
    code = Teach(c, out_dir);
    // The operator's "play back" plays even where the session file or --no-playback says not to.
    const bool play = c.cfg.session.playback && !no_playback;
    if (code == 0 && (play || c.watch.play_requested())) code = Playback(c, std::filesystem::path(out_dir) / "taught_path.csv");
  }
  c.watch.Close();
  c.executor.Stop();
  if (clock) {
    if (const auto o = clock->Estimate()) {
      std::printf("client: the robot host's clock at the end: offset %+.6f s +- %.3f ms (%llu replies, %llu refused)\n",
                  hpt::NsToSeconds(o->offset_ns), static_cast<double>(o->uncertainty_ns) * 1e-6,
                  static_cast<unsigned long long>(clock->replies()), static_cast<unsigned long long>(clock->refused()));
    }
  }
  Say(code == 0 ? "session finished" : "session ended early");
  return code;
}
