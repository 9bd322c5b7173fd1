#include "hpt/calib/recording_input.h"

#include <algorithm>
#include <set>
#include <vector>

#include <Eigen/Geometry>

#include "hpt/core/state_vector.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/session_recorder.h"
#include "hpt/recorder/typed_reading.h"

namespace hpt::calib {
namespace {

struct TimedPose {
  int64_t t_ns;
  Pose X;
};

// X_W_F at t between the bracketing states (linear translation, slerp rotation), if both lie
// within max_gap of t.
std::optional<Pose> Interpolate(const std::vector<TimedPose>& states, int64_t t, int64_t max_gap) {
  const auto after = std::lower_bound(states.begin(), states.end(), t,
                                      [](const TimedPose& s, int64_t v) { return s.t_ns < v; });
  if (after == states.end() || after->t_ns - t > max_gap) return std::nullopt;
  if (after->t_ns == t) return after->X;
  if (after == states.begin()) return std::nullopt;
  const auto before = std::prev(after);
  if (t - before->t_ns > max_gap) return std::nullopt;
  const double a = static_cast<double>(t - before->t_ns) / static_cast<double>(after->t_ns - before->t_ns);
  const Eigen::Quaterniond q0(before->X.linear()), q1(after->X.linear());
  const Eigen::Vector3d p = (1.0 - a) * before->X.translation() + a * after->X.translation();
  return MakePose(q0.slerp(a, q1).toRotationMatrix(), p);
}

int64_t TimeOf(const msg::Header& h, const recorder::MessageView& m, bool use_log_time) {
  return use_log_time ? static_cast<int64_t>(m.log_time) : h.stamp_ns();
}

std::string TopicsOf(recorder::McapReader& reader) {
  auto summary = reader.ReadSummary();
  if (!summary) return "(no summary)";
  std::set<std::string> topics;
  for (const auto& [id, ch] : summary->channels) topics.insert(ch.topic);
  std::string out;
  for (const auto& t : topics) out += (out.empty() ? "" : ", ") + t;
  return out.empty() ? "(none)" : out;
}

}  // namespace

struct RecordingWriter::Impl {
  std::unique_ptr<recorder::SessionRecorder> rec;
  recorder::SessionRecorder::TopicId image_topic = 0, robot_topic = 0;
  bool closed = false;
};

RecordingWriter::RecordingWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

RecordingWriter::~RecordingWriter() {
  if (impl_ && !impl_->closed) (void)Close();
}

Expected<std::unique_ptr<RecordingWriter>> RecordingWriter::Create(const std::filesystem::path& path,
                                                                   const RecordingInputOptions& topics) {
  recorder::SessionRecorderConfig cfg;
  cfg.output_path = path.string();
  recorder::SessionInfo info;
  info.metadata["source"] = "hpt calibration synthetic session";
  HPT_ASSIGN_OR_RETURN(auto rec, recorder::SessionRecorder::Create(cfg, info));
  auto impl = std::make_unique<Impl>();
  HPT_ASSIGN_OR_RETURN(impl->image_topic, rec->AddTopic(topics.image_topic, "hpt::msg::ComplexImageVga", "sensor"));
  HPT_ASSIGN_OR_RETURN(impl->robot_topic, rec->AddTopic(topics.robot_topic, "hpt::msg::RobotState", "state"));
  impl->rec = std::move(rec);
  return std::unique_ptr<RecordingWriter>(new RecordingWriter(std::move(impl)));
}

Status RecordingWriter::AddImage(int64_t stamp_ns, uint64_t seq, const cv::Mat& image, uint64_t log_ns) {
  if (image.cols != 640 || image.rows != 480 || image.type() != CV_8UC1 || !image.isContinuous()) {
    return MakeError(ErrorCode::kInvalidArgument, "RecordingWriter::AddImage: need a continuous 640x480 CV_8UC1 image, got " +
                                                      std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                                      " type " + std::to_string(image.type()));
  }
  auto img = std::make_unique<msg::ComplexImageVga>();  // 300 KiB: not on the stack
  img->header().stamp_ns(stamp_ns);
  img->header().seq(seq);
  img->width(640);
  img->height(480);
  img->encoding(msg::kEncodingMono8);
  std::copy(image.data, image.data + image.total(), img->data().begin());
  const auto cdr = recorder::EncodeCdr(*img);
  if (!impl_->rec->Offer(impl_->image_topic, log_ns, static_cast<uint64_t>(stamp_ns), cdr))
    return MakeError(ErrorCode::kUnavailable, "RecordingWriter: image seq " + std::to_string(seq) + " was dropped");
  return Ok();
}

Status RecordingWriter::AddRobotState(int64_t stamp_ns, uint32_t cycle, const Pose& X_W_F, uint64_t log_ns) {
  msg::RobotState r;
  r.header().stamp_ns(stamp_ns);
  r.header().seq(cycle);
  r.header().frame_id(1);  // W
  r.cycle(cycle);
  const StateVector sv = ToStateVector(X_W_F);
  r.w_f().x_mm(sv.x_mm);
  r.w_f().y_mm(sv.y_mm);
  r.w_f().z_mm(sv.z_mm);
  r.w_f().yaw_deg(sv.yaw_deg);
  r.w_f().pitch_deg(sv.pitch_deg);
  r.w_f().roll_deg(sv.roll_deg);
  const auto cdr = recorder::EncodeCdr(r);
  if (!impl_->rec->Offer(impl_->robot_topic, log_ns, static_cast<uint64_t>(stamp_ns), cdr))
    return MakeError(ErrorCode::kUnavailable, "RecordingWriter: robot state " + std::to_string(cycle) + " was dropped");
  return Ok();
}

Status RecordingWriter::Close() {
  impl_->closed = true;
  return impl_->rec->Stop();
}

Status RecordingInputOptions::Validate() const {
  if (max_robot_gap_ns <= 0)
    return MakeError(ErrorCode::kInvalidConfig, "max_robot_gap_ns " + std::to_string(max_robot_gap_ns) + " must be > 0");
  if (stride < 1) return MakeError(ErrorCode::kInvalidConfig, "stride " + std::to_string(stride) + " must be >= 1");
  if (max_images < 0) return MakeError(ErrorCode::kInvalidConfig, "max_images " + std::to_string(max_images) + " must be >= 0");
  if (image_topic.empty()) return MakeError(ErrorCode::kInvalidConfig, "image_topic must not be empty");
  return Ok();
}

Status ForEachRecordedImage(const std::filesystem::path& recording, const RecordingInputOptions& options,
                            const std::function<Status(const RecordedImage&)>& callback, RecordingScan* scan) {
  HPT_TRY(options.Validate());
  HPT_ASSIGN_OR_RETURN(auto reader, recorder::McapReader::Open(recording.string()));
  const std::string file = recording.string();
  RecordingScan counts;

  std::vector<TimedPose> states;
  if (!options.robot_topic.empty()) {
    recorder::ReadFilter robot_filter;
    robot_filter.topics = {options.robot_topic};
    const Status s = recorder::ForEachSample<msg::RobotState>(
        *reader, "hpt::msg::RobotState", robot_filter, [&](const msg::RobotState& r, const recorder::MessageView& m) {
          const auto& w = r.w_f();
          const StateVector sv{w.x_mm(), w.y_mm(), w.z_mm(), w.yaw_deg(), w.pitch_deg(), w.roll_deg()};
          states.push_back({TimeOf(r.header(), m, options.use_log_time), ToPose(sv)});
          return true;
        });
    if (!s) return MakeError(s.error().code, file + ": " + s.error().message);
  }
  std::stable_sort(states.begin(), states.end(), [](const TimedPose& a, const TimedPose& b) { return a.t_ns < b.t_ns; });
  counts.robot_states = static_cast<int>(states.size());

  recorder::ReadFilter image_filter;
  image_filter.topics = {options.image_topic};
  Status user = Ok();
  bool stop = false;
  // One pass per image type; a topic carries one of them.
  auto deliver = [&](const msg::Header& h, uint32_t width, uint32_t height, uint32_t encoding, uint32_t want_w,
                     uint32_t want_h, const uint8_t* data, const recorder::MessageView& m) {
    if (stop) return false;
    const int index = counts.images_seen++;
    if (width != want_w || height != want_h || encoding != msg::kEncodingMono8) {
      user = MakeError(ErrorCode::kInvalidArgument,
                       file + ": topic '" + options.image_topic + "' seq " + std::to_string(h.seq()) + ": width " +
                           std::to_string(width) + ", height " + std::to_string(height) + ", encoding " +
                           std::to_string(encoding) + " (need " + std::to_string(want_w) + "x" + std::to_string(want_h) +
                           ", mono8 = " + std::to_string(msg::kEncodingMono8) + ")");
      stop = true;
      return false;
    }
    if (index % options.stride != 0) return true;
    RecordedImage img;
    img.name = options.image_topic + "#" + std::to_string(h.seq());
    img.stamp_ns = TimeOf(h, m, options.use_log_time);
    img.image = cv::Mat(static_cast<int>(height), static_cast<int>(width), CV_8UC1, const_cast<uint8_t*>(data)).clone();
    img.X_W_F = Interpolate(states, img.stamp_ns, options.max_robot_gap_ns);
    if (!img.X_W_F) ++counts.images_without_pose;
    ++counts.images_delivered;
    user = callback(img);
    if (!user || (options.max_images > 0 && counts.images_delivered >= options.max_images)) {
      stop = true;
      return false;
    }
    return true;
  };
  Status read = recorder::ForEachSample<msg::ComplexImageVga>(
      *reader, "hpt::msg::ComplexImageVga", image_filter, [&](const msg::ComplexImageVga& i, const recorder::MessageView& m) {
        return deliver(i.header(), i.width(), i.height(), i.encoding(), 640, 480, i.data().data(), m);
      });
  if (read && !stop) {
    read = recorder::ForEachSample<msg::ComplexImageSxga>(
        *reader, "hpt::msg::ComplexImageSxga", image_filter,
        [&](const msg::ComplexImageSxga& i, const recorder::MessageView& m) {
          return deliver(i.header(), i.width(), i.height(), i.encoding(), 1280, 1024, i.data().data(), m);
        });
  }
  if (scan != nullptr) *scan = counts;
  if (!read) return MakeError(read.error().code, file + ": " + read.error().message);
  HPT_TRY(user);
  if (counts.images_seen == 0) {
    return MakeError(ErrorCode::kNotFound, file + ": no ComplexImageVga/Sxga message on topic '" + options.image_topic +
                                               "' (topics in the file: " + TopicsOf(*reader) + ")");
  }
  return Ok();
}

}  // namespace hpt::calib
