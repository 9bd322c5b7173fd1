#include "hpt/lockstep/lockstep.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <random>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/pbvs_controller/pbvs_controller.h"
#include "hpt/puma_alter/alter.h"
#include "observe.h"

namespace hpt::lockstep {
namespace {

double Round(double v, double q) { return std::round(v / q) * q; }

// The STATUS resolution of the ALTER profile: 0.01 mm and 0.001 deg (alter.h).
Pose QuantiseStatusPose(const Pose& X) {
  StateVector s = ToStateVector(X);
  s.x_mm = Round(s.x_mm, 0.01);
  s.y_mm = Round(s.y_mm, 0.01);
  s.z_mm = Round(s.z_mm, 0.01);
  s.yaw_deg = Round(s.yaw_deg, 0.001);
  s.pitch_deg = Round(s.pitch_deg, 0.001);
  s.roll_deg = Round(s.roll_deg, 0.001);
  return ToPose(s);
}

// a / b rounded toward +infinity, b > 0.
TimeNs CeilDiv(TimeNs a, TimeNs b) { return a >= 0 ? (a + b - 1) / b : -((-a) / b); }

// The pose at parameter f of the constant-velocity motion from a (f = 0) to b (f = 1); f > 1
// continues it (the arm in the next cycle, before its correction is known).
Pose AlongCycle(const Pose& a, const Pose& b, double f) {
  return f <= 1.0 ? InterpolatePose(a, b, f) : ConstantVelocityPose(a, b, f);
}

}  // namespace

Status LockstepConfig::Validate() const {
  ConfigProblems p;
  p.Merge("world", world.Validate());
  p.Merge("twin", twin.Validate());
  p.Merge("blobs", blobs.Validate());
  p.Merge("pbvs", pbvs.Validate());
  p.Merge("robot", robot.Validate());
  p.Merge("recorder", recorder.Validate());
  p.Merge("playback", playback.Validate());
  p.Check(base_in_world_mm.allFinite(), "base_in_world_mm", "must be finite");
  p.Check(base_in_world_deg.allFinite(), "base_in_world_deg", "must be finite");
  p.Merge("camera_timing", camera_timing.Validate());
  p.Check(std::isfinite(status_wait_ms) && status_wait_ms >= 0, "status_wait_ms",
          ValueToString(status_wait_ms) + " must be >= 0");
  p.Check(status_arrival_ms >= 0 && status_arrival_ms < robot.profile.cycle_ms, "status_arrival_ms",
          ValueToString(status_arrival_ms) + " must be in [0, robot.profile.cycle_ms)");
  p.Check(frame_period_cycles >= 1, "frame_period_cycles", ValueToString(frame_period_cycles) + " must be >= 1");
  p.Check(correction_delay_cycles >= 1 && correction_delay_cycles <= 50, "correction_delay_cycles",
          ValueToString(correction_delay_cycles) + " must be in [1, 50]");
  p.Check(initial_offset_mm.allFinite() && initial_offset_deg.allFinite(), "initial_offset_mm",
          "initial offsets must be finite");
  for (std::size_t i = 0; i < tob_hidden_s.size(); ++i) {
    const Eigen::Vector2d& w = tob_hidden_s[i];
    p.Check(w.allFinite() && w[0] < w[1], "tob_hidden_s[" + std::to_string(i) + "]",
            "[" + ValueToString(w[0]) + ", " + ValueToString(w[1]) + ") must be finite with from < to");
  }
  return p.ToStatus("lockstep config");
}

void DrawSeed(std::uint64_t seed, LockstepConfig* config) {
  config->twin.seed = seed;
  config->world.jitter.seed = seed;
  config->camera_timing.seed = seed;
  const sim_world::ScenePlacement d = sim_world::DrawScenePlacement(seed);
  config->base_in_world_mm += d.base_mm;
  config->base_in_world_deg += d.base_deg;
  config->pbvs.offset_mm += d.desired_mm;
  config->pbvs.offset_deg += d.desired_deg;
}

Expected<LockstepConfig> ExperimentConfig(std::string_view name, double duration_scale, const std::string& csv_file) {
  if (!(duration_scale > 0.0 && duration_scale <= 1.0)) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "duration_scale: " + ValueToString(duration_scale) + " must be in (0, 1]");
  }
  LockstepConfig c;
  c.name = std::string(name);
  // The rig's hand-eye: the camera 110 mm beyond the flange, slightly off axis and turned.
  c.twin.x_f_c_mm = Eigen::Vector3d(40.0, -30.0, 110.0);
  c.twin.x_f_c_ypr_deg = Eigen::Vector3d(2.0, -1.0, 0.5);
  c.playback.tool_xyz_mm = Eigen::Vector3d(0.0, 0.0, 250.0);
  c.playback.tool_ypr_deg = Eigen::Vector3d(0.0, 0.0, 180.0);  // torch z opposite the flange's z
  c.recorder.record_of = path_store::PathOf::kG;
  auto& w = c.world;
  if (name == "stationary") {
    w.script = sim_world::Script::kStationary;
    // The paper recorded 106 vectors (10 cycles each); the full run is 106 windows of 28 ms.
    w.stationary_duration_s = 106 * 10 * 0.028 * duration_scale;
    w.start_dwell_s = 1.5;
  } else if (name == "arc") {
    w.script = sim_world::Script::kArc;
    w.speed.speed_mm_s = 25.0 / duration_scale;
    w.start_dwell_s = 1.5;
  } else if (name == "trapezium") {
    w.script = sim_world::Script::kTrapezium;
    w.speed.speed_mm_s = 30.0 / duration_scale;
    w.start_dwell_s = 1.5;
    c.recorder.record_of = path_store::PathOf::kP;
  } else if (name == "csv") {
    if (csv_file.empty()) return MakeError(ErrorCode::kInvalidArgument, "experiment csv needs a pose file");
    w.script = sim_world::Script::kCsv;
    w.csv_file = csv_file;
    w.start_dwell_s = 1.5;
  } else {
    return MakeError(ErrorCode::kInvalidArgument, "unknown experiment '" + std::string(name) +
                                                      "' (one of stationary, arc, trapezium, csv)");
  }
  return c;
}

std::optional<path_store::ErrorTable> PaperTable(std::string_view name) {
  path_store::ErrorTable t;
  auto set = [&](int row, std::array<double, 6> v) {
    for (std::size_t i = 0; i < 6; ++i) {
      auto& a = t.axes[i];
      (row == 0 ? a.me : row == 1 ? a.mae : row == 2 ? a.max_e : a.sd) = v[i];
    }
  };
  if (name == "stationary") {  // Table 1 (106 vectors)
    t.count = 106;
    set(0, {1.13e-13, -4.3e-15, 2.44e-14, -6.1e-16, 1.0e-15, -8.8e-15});
    set(1, {0.0089, 0.0412, 0.0949, 0.0056, 0.0026, 0.0039});
    set(2, {0.0369, 0.1403, 0.352, 0.2972, 0.1401, 0.2041});
    set(3, {0.0116, 0.0508, 0.1170, 0.0290, 0.0137, 0.0199});
    return t;
  }
  if (name == "arc") {  // Table 2 (no SD published)
    set(0, {0.0436, 0.1093, -0.294, 0.1795, -0.0472, -0.1662});
    set(1, {0.2466, 0.4843, 0.3048, 0.6212, 0.4581, 0.4313});
    set(2, {1.1477, 1.7052, 1.0210, 1.8740, 1.7380, 0.8604});
    return t;
  }
  return std::nullopt;
}

Expected<LockstepResult> RunLockstep(const LockstepConfig& config_in) {
  HPT_TRY(config_in.Validate());
  LockstepConfig config = config_in;
  internal::ShareTwinCalibration(&config);
  config.world.tip_mm = config.twin.tob.tip_mm;
  config.playback.cycle_ms = config.robot.profile.cycle_ms;

  HPT_ASSIGN_OR_RETURN(const sim_world::SimWorld world, sim_world::SimWorld::Create(config.world));
  HPT_ASSIGN_OR_RETURN(auto twin, psvs_grabber::ComplexImageTwin::Create(config.twin));
  HPT_ASSIGN_OR_RETURN(auto extractor, blob_extractor::BlobExtractor::Create(config.blobs));
  HPT_ASSIGN_OR_RETURN(const triangulator::Triangulator tri, triangulator::Triangulator::Create(config.triangulator));
  HPT_ASSIGN_OR_RETURN(tob_tracker::TobTracker tracker, tob_tracker::TobTracker::Create(config.tracker));
  HPT_ASSIGN_OR_RETURN(auto pbvs, pbvs_controller::PbvsController::Create(config.pbvs));
  HPT_ASSIGN_OR_RETURN(auto recorder, path_store::PathRecorder::Create(config.recorder));

  const Pose X_W_B = MakePose(RotationExp(config.base_in_world_deg * (kPi / 180.0)), config.base_in_world_mm);
  const Pose X_B_W = X_W_B.inverse();
  const Pose X_F_C = twin->X_F_C();

  // Initial arm: the converged pose (X_C_G = X_C_D) for the TOB's start, then the offset.
  {
    const Pose X_C_D = pbvs->DesiredInCamera();
    const Pose X_W_G0 = world.At(0).X_W_G;
    const Pose X_W_F_conv = X_W_G0 * X_C_D.inverse() * X_F_C.inverse();
    const Pose offset = MakePose(RotationExp(config.initial_offset_deg * (kPi / 180.0)), config.initial_offset_mm);
    const Pose X_B_F0 = X_B_W * X_W_F_conv * offset;
    HPT_ASSIGN_OR_RETURN(const models::Puma761 arm, models::Puma761::Create(config.robot.arm));
    const models::PumaJoints seed = models::Puma761::FromDegrees(config.robot.initial_joints_deg);
    auto ik = arm.SolveNearest(X_B_F0, seed);
    if (!ik) {
      return MakeError(ErrorCode::kOutOfRange, "the start of the operator's path puts the flange at " +
                                                   ToString(ToStateVector(X_B_F0)) +
                                                   " (base frame), out of the robot's reach: " + ik.error().message);
    }
    config.robot.initial_joints_deg = models::Puma761::ToDegrees(ik->q);
  }
  HPT_ASSIGN_OR_RETURN(puma_alter::AlterController robot, puma_alter::AlterController::Create(config.robot));

  LockstepResult result;
  const double T_s = config.robot.profile.cycle_ms * 1e-3;
  const TimeNs T_ns = SecondsToNs(T_s);
  const psvs_grabber::CameraTimingConfig& cam = config.camera_timing;
  const bool free_run = cam.trigger == psvs_grabber::CameraTrigger::kFreeRun;
  const TimeNs status_arrival_ns = SecondsToNs(config.status_arrival_ms * 1e-3);
  const TimeNs mid_after_trigger_ns = cam.MidAfterTriggerNs();
  const TimeNs arrival_after_mid_ns = cam.ArrivalAfterMidNs();
  const TimeNs frame_period_ns = cam.FramePeriodNs();
  const std::vector<TimeNs> sub_offsets = psvs_grabber::SubExposureOffsetsNs(cam);
  std::vector<Pose> sub_poses(sub_offsets.size());
  std::mt19937_64 stamp_rng(cam.seed);
  std::normal_distribution<double> stamp_noise(0.0, cam.stamp_jitter_ms * 1e-3);
  TimeNs next_free_mid_ns = SecondsToNs(cam.free_run_phase_ms * 1e-3) + SecondsToNs(0.5 * cam.exposure_ms * 1e-3);
  const int total_cycles = static_cast<int>(std::ceil(world.duration_s() / T_s)) + 1;

  // Pending work between cycles.
  struct PendingFrame {
    TimeNs stamp_ns = 0;     // capture stamp (mid-exposure + stamp error)
    TimeNs arrival_ns = 0;   // on the host
    TimeNs ready_ns = 0;     // taken up by the tracker (arrival, or the STATUS it waits for)
    int cycle = 0;
    std::vector<tob_tracker::PointObservation> points;
    std::int64_t compute_ns = 0;
  };
  std::optional<PendingFrame> pending;  // the newest frame that has reached the host
  std::deque<PendingFrame> in_transfer;  // exposed, not yet taken up (arrival order)
  // Robot states sampled, not yet at the tracker (the STATUS line time).
  std::deque<std::pair<TimeNs, Pose>> status_in_flight;
  const TimeNs status_wait_ns = SecondsToNs(config.status_wait_ms * 1e-3);
  const bool aligned = config.tracker.flange_mode == tob_tracker::FlangeMode::kInterpolate;
  const auto feed_status = [&](TimeNs until_ns) {
    while (!status_in_flight.empty() && status_in_flight.front().first + status_arrival_ns <= until_ns) {
      tracker.AddFlangePose(status_in_flight.front().first, status_in_flight.front().second);
      status_in_flight.pop_front();
    }
  };
  std::deque<std::pair<int, pbvs_controller::Vector6d>> screws;  // (cycle to apply, screw)
  pbvs_controller::Vector6d current_screw = pbvs_controller::Vector6d::Zero();
  bool recording = false;
  cv::Mat image;
  blob_extractor::BlobSet blobs;
  std::vector<triangulator::BlobCentroid> centroids;
  centroids.reserve(blob_extractor::kMaxBlobs);
  bool entered = false;

  for (int k = 0; k < total_cycles; ++k) {
    const TimeNs t_k = static_cast<TimeNs>(k) * T_ns;
    // 1. STATUS.
    const Pose X_W_F_k = X_W_B * robot.X_W_F();
    const Pose X_W_F_reported = config.quantise_status ? X_W_B * QuantiseStatusPose(robot.X_W_F()) : X_W_F_k;
    status_in_flight.emplace_back(t_k, X_W_F_reported);  // reaches the tracker at t_k + status_arrival_ms
    result.flange_trace.push_back(ToStateVector(X_W_F_k));

    // Frames ready by now (on the host, and done waiting for a STATUS): the newest wins.
    while (!in_transfer.empty() && in_transfer.front().ready_ns <= t_k) {
      if (pending) ++result.frames_dropped;
      pending = std::move(in_transfer.front());
      in_transfer.pop_front();
    }
    // 2. The newest image on the host.
    pbvs_controller::ControllerInput in;
    in.now_ns = t_k;
    in.X_W_F = X_W_F_reported;
    in.X_F_C = X_F_C;
    std::optional<path_store::TobSample> sample;
    if (pending) {
      const auto c0 = std::chrono::steady_clock::now();
      // The robot states the tracker has when it takes the frame up.
      feed_status(pending->ready_ns);
      const tob_tracker::TobEstimate est = tracker.Process(pending->stamp_ns, pending->points);
      ++result.frames;
      if (est.status == tob_tracker::TobStatus::kFull) {
        ++result.frames_full;
      } else if (est.status == tob_tracker::TobStatus::kPositionOnly) {
        ++result.frames_position_only;
      } else {
        ++result.frames_lost;
      }
      if (est.status == tob_tracker::TobStatus::kLost) {
        in.target_lost = true;
      } else {
        pbvs_controller::Measurement m;
        m.X_C_G = est.X_C_G;
        m.position_only = est.status == tob_tracker::TobStatus::kPositionOnly;
        m.stamp_ns = est.stamp_ns;
        if (est.world_valid) m.X_W_F_at_capture = est.X_W_F;
        in.target = m;
        if (est.world_valid) {
          path_store::TobSample s;
          s.stamp_ns = est.stamp_ns;
          s.X_W_G = est.X_W_G;
          s.X_W_P = est.X_W_P;
          s.sources_seen = est.sources_seen;
          s.position_only = m.position_only;
          s.cov_G_W = tob_tracker::PoseCovarianceInW(est, X_F_C);
          s.p_W_F_mm = est.X_W_F.translation();
          s.p_C_G_mm = est.X_C_G.translation();
          sample = s;
        }
      }
      const pbvs_controller::ControllerOutput out = pbvs->Step(in);
      const auto c1 = std::chrono::steady_clock::now();
      result.compute_ns.push_back(pending->compute_ns +
                                  std::chrono::duration_cast<std::chrono::nanoseconds>(c1 - c0).count());
      screws.emplace_back(k - 1 + config.correction_delay_cycles, out.screw_f);
      if (world.At(pending->stamp_ns).moving) {
        result.max_tracking_error_mm = std::max(result.max_tracking_error_mm, out.error_f.head<3>().norm());
      }
      // Recording covers the frames captured while the operator moves (the stationary script:
      // its whole stationary span).
      recording = world.At(pending->stamp_ns).moving;
      pending.reset();
    } else {
      pbvs->Step(in);
    }
    feed_status(t_k);
    if (recording) {
      if (auto p = recorder->AddCycle(t_k, sample)) {
        result.recorded_window_frames += p->frames_used;
      }
    }

    // 3. CORRECTION for this cycle.
    while (!screws.empty() && screws.front().first <= k) {
      current_screw = screws.front().second;
      screws.pop_front();
    }
    puma_alter::AlterCorrection c;
    c.cycle = static_cast<std::uint16_t>(k & 0xffff);
    c.tool_frame = true;
    c.enter = !entered;
    c.d_mm = current_screw.head<3>() * T_s;
    c.r_deg = current_screw.tail<3>() * T_s;
    if (config.quantise_status) c = puma_alter::QuantizeCorrection(c);
    const Pose X_B_F_before = robot.X_W_F();
    const puma_alter::CycleReport rep = robot.EndCycle(c);
    entered = entered || rep.entered || robot.in_alter();
    if (rep.clamped) ++result.clamped_cycles;
    result.cycles = k + 1;
    if (rep.refused || rep.held) {
      robot.Hold();
      result.stopped_safely = true;
      result.stop_reason = "the session stopped at t = " + ValueToString(NsToSeconds(t_k)) +
                           " s: the robot refused the correction (" + rep.refusal +
                           "); the operator's path leaves the robot's reach. The arm holds at " +
                           ToString(ToStateVector(X_W_B * robot.X_W_F())) + " (W).";
      break;
    }
    const Pose X_B_F_after = robot.X_W_F();

    // 4. Captures whose mid-exposure falls in this cycle.
    std::vector<TimeNs> mids;
    if (free_run) {
      while (next_free_mid_ns < t_k + T_ns) {
        if (next_free_mid_ns >= t_k) mids.push_back(next_free_mid_ns);
        next_free_mid_ns += frame_period_ns;
      }
    } else if (k % config.frame_period_cycles == 0) {
      mids.push_back(t_k + status_arrival_ns + mid_after_trigger_ns);
    }
    for (const TimeNs t_c : mids) {
      const double t_c_s = NsToSeconds(t_c);
      const bool hidden = std::any_of(config.tob_hidden_s.begin(), config.tob_hidden_s.end(),
                                      [&](const Eigen::Vector2d& w) { return t_c_s >= w[0] && t_c_s < w[1]; });
      twin->SetOccluded(hidden ? std::array<bool, 3>{true, true, true} : config.twin.occluded);
      const auto X_W_F_true = [&](TimeNs t) {
        return X_W_B * AlongCycle(X_B_F_before, X_B_F_after, static_cast<double>(t - t_k) / static_cast<double>(T_ns));
      };
      const Pose X_C_G_mid = (X_W_F_true(t_c) * X_F_C).inverse() * world.At(t_c).X_W_G;
      for (std::size_t i = 0; i < sub_offsets.size(); ++i) {
        const TimeNs t = t_c + sub_offsets[i];
        sub_poses[i] = (X_W_F_true(t) * X_F_C).inverse() * world.At(t).X_W_G;
      }
      twin->RenderExposure(sub_poses, X_C_G_mid, &image);
      const auto c0 = std::chrono::steady_clock::now();
      blob_extractor::ImageView view{image.ptr<std::uint8_t>(0), image.cols, image.rows, static_cast<int>(image.step[0])};
      PendingFrame pf;
      pf.stamp_ns = t_c + (cam.stamp_jitter_ms > 0.0 ? SecondsToNs(stamp_noise(stamp_rng)) : 0);
      pf.arrival_ns = t_c + arrival_after_mid_ns;
      // With time alignment a frame that the next STATUS follows closely waits for it.
      const TimeNs next_status_ns = CeilDiv(pf.arrival_ns - status_arrival_ns, T_ns) * T_ns + status_arrival_ns;
      pf.ready_ns = aligned && next_status_ns - pf.arrival_ns <= status_wait_ns ? next_status_ns
                                                                                               : pf.arrival_ns;
      pf.cycle = k;
      pf.points = internal::ObservePoints(*extractor, tri, view, &blobs, &centroids);
      pf.compute_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - c0).count();
      in_transfer.push_back(std::move(pf));
    }
  }
  result.completed = !result.stopped_safely;
  recorder->Finish(result.stopped_safely ? path_store::BreakReason::kReachLimit : path_store::BreakReason::kEnd);
  result.path = recorder->path();
  // The truth of a vector: the mean of the true poses at the capture times of the frames it
  // kept, as the vector is the mean over its window. The pose at the vector's mean time differs
  // from it by the window's smoothing (the hand's 4.5 Hz jitter over a 0.28 s window, a curve's
  // sag s^2 / 24R), which is the filter's doing, not the measurement's error.
  path_store::PathRecorderConfig mean_cfg;
  mean_cfg.filter = path_store::PathFilter::kMean;
  const bool of_tip = result.path.of == path_store::PathOf::kP;
  for (std::size_t k = 0; k < result.path.points.size(); ++k) {
    std::vector<Pose> poses;
    for (const TimeNs t : recorder->kept_frame_stamps(k)) {
      const sim_world::TruthSample truth = world.At(t);
      poses.push_back(of_tip ? truth.X_W_P : truth.X_W_G);
    }
    result.truth.push_back(ToStateVector(path_store::CombinePoses(poses, mean_cfg)));
  }
  if (!result.path.points.empty()) {
    std::vector<StateVector> taught;
    for (const auto& p : result.path.points) taught.push_back(p.w);
    auto table = path_store::ComputeErrors(taught, result.truth);
    if (table) result.taught_errors = *table;
    if (auto z = path_store::ComputeErrorOverSigma(result.path.points, result.truth); z && z->count > 0) {
      result.taught_error_over_sigma = *z;
    }
  }

  // Playback of the taught path with the torch.
  if (config.play_back && result.completed && !result.path.points.empty()) {
    const Pose X_F_T = config.playback.X_F_T();
    const Pose start_T = X_W_B * robot.X_W_F() * X_F_T;
    HPT_ASSIGN_OR_RETURN(auto player, path_store::PathPlayer::Create(result.path, config.playback, start_T));
    result.played.assign(result.path.points.size(), StateVector{});
    result.played_time_s.assign(result.path.points.size(), 0.0);
    std::vector<bool> reached(result.path.points.size(), false);
    while (auto sp = player->Next()) {
      const Pose target_B_F = X_B_W * sp->X_W_F;
      puma_alter::AlterCorrection c = puma_alter::CorrectionBetween(robot.X_W_F(), target_B_F, false);
      c.cycle = static_cast<std::uint16_t>(sp->cycle & 0xffff);
      if (config.quantise_status) c = puma_alter::QuantizeCorrection(c);
      const puma_alter::CycleReport rep = robot.EndCycle(c);
      ++result.playback_cycles;
      if (sp->move == path_store::Move::kTransit) ++result.playback_transit_cycles;
      if (rep.refused || rep.held) {
        result.stop_reason = "playback stopped at cycle " + std::to_string(sp->cycle) + ": " + rep.refusal;
        break;
      }
      if (sp->at_point && sp->index >= 0 && static_cast<std::size_t>(sp->index) < result.played.size()) {
        const std::size_t i = static_cast<std::size_t>(sp->index);
        result.played[i] = ToStateVector(X_W_B * robot.X_W_F() * X_F_T);
        result.played_time_s[i] = sp->time_s;
        reached[i] = true;
      }
    }
    const bool all = std::all_of(reached.begin(), reached.end(), [](bool b) { return b; });
    if (all) {
      std::vector<StateVector> taught;
      for (const auto& p : result.path.points) taught.push_back(p.w);
      auto table = path_store::ComputeErrors(result.played, taught);
      if (table) result.played_errors = *table;
    } else {
      result.played.clear();
      result.played_time_s.clear();
    }
  }
  return result;
}

}  // namespace hpt::lockstep
