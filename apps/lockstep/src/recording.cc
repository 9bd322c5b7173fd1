#include "hpt/lockstep/recording.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/core/config.h"
#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/typed_reading.h"
#include "observe.h"

namespace hpt::lockstep {
namespace {

struct Truth {
  TimeNs stamp_ns = 0;
  Pose X_W_G = Pose::Identity();
  Pose X_W_P = Pose::Identity();
};

std::string ChannelType(const recorder::MessageView& m) {
  const auto t = m.channel->metadata.find("dds_type");
  if (t != m.channel->metadata.end()) return t->second;
  return m.schema != nullptr ? m.schema->name : std::string();
}

std::string StatesCsv(const std::vector<StateVector>& v, const std::vector<path_store::PathPoint>& points) {
  std::string s = "index,time_s,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg\n";
  char buf[256];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%zu,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", i,
                  i < points.size() ? points[i].time_s : 0.0, v[i].x_mm, v[i].y_mm, v[i].z_mm, v[i].yaw_deg,
                  v[i].pitch_deg, v[i].roll_deg);
    s += buf;
  }
  return s;
}

}  // namespace

Expected<RecordingResult> RunOnRecording(const std::string& mcap_path, const RecordingRunConfig& config_in) {
  RecordingRunConfig config = config_in;
  internal::ShareTwinCalibration(&config);
  {
    ConfigProblems p;
    p.Merge("twin", config.twin.Validate());
    p.Merge("blobs", config.blobs.Validate());
    p.Merge("recorder", config.recorder.Validate());
    p.Check(config.twin.camera.image_width_px == 640 && config.twin.camera.image_height_px == 480,
            "twin.camera.image_width_px", "recordings hold 640x480 complex images (ComplexImageVga)");
    HPT_TRY(p.ToStatus("recording run config"));
  }
  HPT_ASSIGN_OR_RETURN(auto extractor, blob_extractor::BlobExtractor::Create(config.blobs));
  HPT_ASSIGN_OR_RETURN(const triangulator::Triangulator tri, triangulator::Triangulator::Create(config.triangulator));
  HPT_ASSIGN_OR_RETURN(tob_tracker::TobTracker tracker, tob_tracker::TobTracker::Create(config.tracker));
  path_store::PathRecorderConfig rc = config.recorder;
  HPT_ASSIGN_OR_RETURN(auto path_recorder, path_store::PathRecorder::Create(rc));
  HPT_ASSIGN_OR_RETURN(auto reader, recorder::McapReader::Open(mcap_path));

  RecordingResult result;
  std::vector<Truth> truth;
  std::map<int, path_store::PathPoint> live;
  std::map<int, path_store::PathBreak> live_breaks;  // by number: the latest sample of each
  TimeNs live_origin_ns = 0;
  std::optional<path_store::PathOf> live_of;
  bool recording = config.record_all;
  blob_extractor::BlobSet blobs;
  std::vector<triangulator::BlobCentroid> centroids;
  Status failure = Ok();
  auto fail = [&](const recorder::MessageView& m, const Error& e) {
    failure = MakeError(e.code, mcap_path + ": topic '" + m.channel->topic + "' at log time " +
                                    std::to_string(m.log_time) + ": " + e.message);
    return false;
  };

  const Status read = reader->ReadMessages({}, [&](const recorder::MessageView& m) -> bool {
    const std::string type = ChannelType(m);
    if (type == "hpt::msg::RobotState") {
      auto s = recorder::DecodeCdr<msg::RobotState>(m.data, type);
      if (!s) return fail(m, s.error());
      tracker.AddFlangePose(static_cast<TimeNs>(s->header().stamp_ns()), framework::PoseFromMsg(s->w_f()));
      ++result.robot_states;
      // The path store's rule: the controller's limit flag, cycle after cycle, is a reach limit.
      if (recording) path_recorder->RobotLimit((s->flags() & msg::kRobotLimitHit) != 0);
    } else if (type == "hpt::msg::ComplexImageVga") {
      auto img = std::make_unique<msg::ComplexImageVga>();
      {
        auto s = recorder::DecodeCdr<msg::ComplexImageVga>(m.data, type);
        if (!s) return fail(m, s.error());
        *img = std::move(*s);
      }
      if (img->width() != 640 || img->height() != 480) {
        return fail(m, Error{ErrorCode::kInvalidArgument, "image of " + std::to_string(img->width()) + "x" +
                                                              std::to_string(img->height()) + " px, not 640x480"});
      }
      ++result.images;
      const auto stamp = static_cast<TimeNs>(img->header().stamp_ns());
      const blob_extractor::ImageView view{img->data().data(), 640, 480, 640};
      const std::vector<tob_tracker::PointObservation> points =
          internal::ObservePoints(*extractor, tri, view, &blobs, &centroids);
      const tob_tracker::TobEstimate est = tracker.Process(stamp, points);
      // Without a flange pose at the capture time the world poses are unknown: lost (as live).
      const bool lost = est.status == tob_tracker::TobStatus::kLost || !est.world_valid;
      if (lost) {
        ++result.frames_lost;
      } else if (est.status == tob_tracker::TobStatus::kFull) {
        ++result.frames_full;
      } else {
        ++result.frames_position_only;
      }
      if (recording) {
        std::optional<path_store::TobSample> sample;
        if (!lost && est.sources_seen > 0) {
          path_store::TobSample t;
          t.stamp_ns = est.stamp_ns;
          t.X_W_G = est.X_W_G;
          t.X_W_P = est.X_W_P;
          t.sources_seen = est.sources_seen;
          t.position_only = est.status != tob_tracker::TobStatus::kFull;
          t.p_C_G_mm = est.X_C_G.translation();
          sample = t;
        }
        ++result.recorded_frames;
        if (path_recorder->AddCycle(stamp, sample)) result.point_stamps_ns.push_back(stamp);
      }
    } else if (type == "hpt::msg::ControllerSettings" && !config.record_all &&
               m.channel->topic == framework::topics::kControllerSettings.name) {
      // Only the operator's requests: the components' read-backs on
      // kControllerSettingsApplied share the type and carry only their own fields.
      auto s = recorder::DecodeCdr<msg::ControllerSettings>(m.data, type);
      if (!s) return fail(m, s.error());
      // The path store's rule: a new kind or delay starts a new recorder.
      const path_store::PathOf of = s->record_of() == msg::kPathOfP ? path_store::PathOf::kP : path_store::PathOf::kG;
      const int delay = static_cast<int>(s->recording_delay_cycles());
      if (of != rc.record_of || (delay > 0 && delay != rc.recording_delay_cycles)) {
        path_store::PathRecorderConfig next = rc;
        next.record_of = of;
        if (delay > 0) next.recording_delay_cycles = delay;
        auto r = path_store::PathRecorder::Create(next);
        if (!r) return fail(m, r.error());
        path_recorder = std::move(*r);
        rc = next;
        result.point_stamps_ns.clear();
      }
      // The path store's rule: switched off while recording, the gap is an operator_stop break.
      if (recording && !s->record()) path_recorder->BeginBreak(path_store::BreakReason::kOperatorStop);
      if (!recording && s->record()) path_recorder->EndBreak(path_store::BreakReason::kOperatorStop);
      recording = s->record();
    } else if (type == "hpt::msg::SimTruth" && m.channel->topic == framework::topics::kSimTruth.name) {
      auto s = recorder::DecodeCdr<msg::SimTruth>(m.data, type);
      if (!s) return fail(m, s.error());
      truth.push_back({static_cast<TimeNs>(s->header().stamp_ns()), framework::PoseFromMsg(s->w_g()),
                       framework::PoseFromMsg(s->w_p())});
    } else if (type == "hpt::msg::PathPoint") {
      auto s = recorder::DecodeCdr<msg::PathPoint>(m.data, type);
      if (!s) return fail(m, s.error());
      path_store::PathPoint p;
      p.index = static_cast<int>(s->index());
      p.w = framework::FromMsg(s->w());
      p.sources_seen = static_cast<int>(s->sources_seen());
      p.frames_used = static_cast<int>(s->frames_used());
      p.segment = static_cast<int>(s->segment());
      live[p.index] = p;
      live_of = s->of() == msg::kPathOfP ? path_store::PathOf::kP : path_store::PathOf::kG;
    } else if (type == "hpt::msg::PathBreak") {
      auto s = recorder::DecodeCdr<msg::PathBreak>(m.data, type);
      if (!s) return fail(m, s.error());
      if (s->reason() > msg::kBreakReachLimit) {
        return fail(m, Error{ErrorCode::kProtocolError, "PathBreak " + std::to_string(s->number()) + ": reason " +
                                                            std::to_string(s->reason()) + " is not a kBreak* value"});
      }
      path_store::PathBreak b;
      b.before_index = static_cast<int>(s->before_index());
      static_assert(static_cast<unsigned>(path_store::BreakReason::kReachLimit) == msg::kBreakReachLimit &&
                    static_cast<unsigned>(path_store::BreakReason::kLinkLost) == msg::kBreakLinkLost);
      b.reason = static_cast<path_store::BreakReason>(s->reason());  // kBreak* = BreakReason's values
      b.start_time_s = s->start_time_s();
      b.end_time_s = s->end_time_s();
      live_breaks[static_cast<int>(s->number())] = b;
      live_origin_ns = static_cast<TimeNs>(s->origin_ns());
    }
    return true;
  });
  HPT_TRY(read);
  HPT_TRY(failure);
  if (result.images == 0 || result.robot_states == 0) {
    return MakeError(ErrorCode::kInvalidArgument,
                     mcap_path + ": the recording holds " + std::to_string(result.images) + " complex images and " +
                         std::to_string(result.robot_states) +
                         " robot states; the chain needs both (hpt/vision/complex_image_vga, hpt/robot/state)");
  }
  result.path = path_recorder->path();
  result.truth_samples = static_cast<int>(truth.size());

  // Truth of each vector: the mean of the last recording_delay_cycles truth samples up to its
  // last image (the demo report's rule).
  if (!truth.empty() && !result.path.points.empty()) {
    std::sort(truth.begin(), truth.end(), [](const Truth& a, const Truth& b) { return a.stamp_ns < b.stamp_ns; });
    path_store::PathRecorderConfig mean_cfg;
    mean_cfg.filter = path_store::PathFilter::kMean;
    std::vector<StateVector> taught;
    for (std::size_t k = 0; k < result.path.points.size() && k < result.point_stamps_ns.size(); ++k) {
      const auto end = std::upper_bound(truth.begin(), truth.end(), result.point_stamps_ns[k],
                                        [](TimeNs t, const Truth& s) { return t < s.stamp_ns; });
      const auto n = std::min<std::ptrdiff_t>(rc.recording_delay_cycles, end - truth.begin());
      if (n <= 0) break;  // truth starts later than this vector: compare none (counts must pair)
      std::vector<Pose> poses;
      for (auto it = end - n; it != end; ++it) poses.push_back(result.path.of == path_store::PathOf::kP ? it->X_W_P : it->X_W_G);
      result.truth.push_back(ToStateVector(path_store::CombinePoses(poses, mean_cfg)));
      taught.push_back(result.path.points[k].w);
    }
    if (!taught.empty()) {
      if (auto t = path_store::ComputeErrors(taught, result.truth)) result.taught_errors = *t;
    }
  }
  if (!live.empty()) {
    result.live_path.of = live_of.value_or(result.path.of);
    for (const auto& [index, p] : live) result.live_path.points.push_back(p);
    for (const auto& [number, b] : live_breaks) result.live_path.breaks.push_back(b);
    result.live_path.origin_ns = live_origin_ns;
    std::vector<StateVector> a;
    std::vector<StateVector> b;
    for (const auto& p : result.path.points) {
      if (auto it = live.find(p.index); it != live.end()) {
        a.push_back(p.w);
        b.push_back(it->second.w);
      }
    }
    if (!a.empty()) {
      if (auto t = path_store::ComputeErrors(a, b)) result.live_errors = *t;
    }
  }
  return result;
}

std::string FormatRecordingReport(const RecordingResult& r) {
  const std::string frame = r.path.of == path_store::PathOf::kP ? "P" : "G";
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "Recording: %d complex images (%d with three sources, %d position only, %d lost), %d robot states, "
                "%d truth samples; %d images recorded into %zu vectors of %s\n",
                r.images, r.frames_full, r.frames_position_only, r.frames_lost, r.robot_states, r.truth_samples,
                r.recorded_frames, r.path.points.size(), frame.c_str());
  std::string s = buf;
  if (r.taught_errors) {
    s += '\n';
    s += path_store::FormatErrorTable(*r.taught_errors,
                                             "Taught " + frame + " against the recorded truth (mm, deg), " +
                                                 std::to_string(r.taught_errors->count) + " vectors",
                                             frame);
  } else {
    s += "\nno truth in the recording (hpt/sim/truth): no error table against it\n";
  }
  if (r.live_errors) {
    s += '\n';
    s += path_store::FormatErrorTable(*r.live_errors,
                                             "Taught here against the live session's path (mm, deg), " +
                                                 std::to_string(r.live_errors->count) + " vectors of " +
                                                 std::to_string(r.live_path.points.size()),
                                             frame);
  }
  return s;
}

Status WriteRecordingOutputs(const RecordingResult& r, const std::string& dir_name) {
  const std::filesystem::path dir(dir_name);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, dir.string() + ": cannot create the folder: " + ec.message());
  HPT_TRY(path_store::WritePathText(dir / "taught.txt", r.path));
  HPT_TRY(path_store::WritePathCsv(dir / "taught.csv", r.path));
  if (!r.truth.empty()) HPT_TRY(WriteFileAtomically(dir / "truth.csv", StatesCsv(r.truth, r.path.points)));
  HPT_TRY(WriteFileAtomically(dir / "errors.txt", FormatRecordingReport(r)));
  return Ok();
}

}  // namespace hpt::lockstep
