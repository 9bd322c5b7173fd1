// hpt_frame_check: a synthetic complex-image source and a frame checker, composed over DDS.
//
//   hpt_frame_check --role both   --frames 200            (two components, one process)
//   hpt_frame_check --role source --frames 200 &           (one component per process)
//   hpt_frame_check --role check  --frames 200
//
// The source publishes mono8 frames (640x480 or 1280x1024) through loaned samples at a set rate,
// each filled with a pattern derived from its sequence number; the checker verifies size,
// encoding and pattern of every frame, counts gaps, and exits non-zero on any invalid frame.
#include <cstdio>
#include <memory>
#include <mutex>

#include "hpt/cli/command_line.h"
#include "hpt/framework/component.h"
#include "hpt/framework/participant.h"
#include "hpt/msg/system.h"
#include "hpt/msg/vision.h"

namespace hpt::apps {
namespace {

using framework::Component;
using framework::Participant;

// The pattern: byte (r, c) of frame s is (r + 3 c + s) mod 251.
std::uint8_t PatternAt(std::uint64_t seq, std::size_t row, std::size_t col) {
  return static_cast<std::uint8_t>((row + 3 * col + seq) % 251);
}

// Checkers report on the frame report topic with the image topic's suffix.
framework::Topic ReportTopic(const framework::Topic& image_topic) {
  const auto& base = framework::topics::kComplexImageVga.name.size() <= image_topic.name.size() &&
                             image_topic.name.rfind(framework::topics::kComplexImageVga.name, 0) == 0
                         ? framework::topics::kComplexImageVga.name
                         : framework::topics::kComplexImageSxga.name;
  return framework::topics::kFrameReport.WithSuffix(image_topic.name.substr(base.size()));
}

template <typename Image>
constexpr std::uint32_t kWidth = sizeof(std::declval<Image>().data()) == 307200 ? 640 : 1280;
template <typename Image>
constexpr std::uint32_t kHeight = sizeof(std::declval<Image>().data()) == 307200 ? 480 : 1024;

struct SourceConfig {
  int frames = 100;        ///< frames to send, >= 1
  double rate_hz = 36.0;   ///< frame rate, (0, 1000]
  int corrupt_every = 0;   ///< declare a wrong width on every N-th frame (0 = never): for tests
};

/// Publishes `frames` synthetic complex images on the image topic (loaned, zero-copy where the
/// transport allows). Publishes nothing before a checker reports (on the frame report topic)
/// that its reader has matched this writer: images are best effort, so frames sent before the
/// reader's side of the match completes would be lost.
template <typename Image>
class PatternSource final : public Component {
 public:
  PatternSource(std::shared_ptr<Participant> participant, framework::Topic topic, SourceConfig config)
      : participant_(std::move(participant)), topic_(std::move(topic)), config_(config) {}
  std::string name() const override { return "pattern_source"; }
  Status Configure() override {
    HPT_ASSIGN_OR_RETURN(pub_, participant_->CreatePublisher<Image>(topic_));
    HPT_ASSIGN_OR_RETURN(reports_, participant_->CreateSubscriber<msg::FrameReport>(
                                       ReportTopic(topic_), [this](const msg::FrameReport& r, const framework::SampleMeta&) {
                                         std::lock_guard<std::mutex> lock(mutex_);
                                         if (r.header().source_id() >= 1) reader_ready_ = true;
                                       }));
    return Ok();
  }
  Status Activate() override {
    activated_ns_ = MonotonicNowNs();
    return Ok();
  }
  TimeNs period_ns() const override { return static_cast<TimeNs>(1e9 / config_.rate_hz); }
  bool done() const override { return sent_ >= static_cast<std::uint64_t>(config_.frames); }
  Status Tick(TimeNs now_ns) override {
    if (done()) return Ok();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!reader_ready_) {
        if (now_ns - activated_ns_ > 20 * kNsPerSecond) {
          return MakeError(ErrorCode::kTimeout, "no frame checker reported a matched reader on " + topic_.name + " within 20 s");
        }
        return Ok();
      }
    }
    HPT_ASSIGN_OR_RETURN(auto loan, pub_->Borrow());
    Image& img = *loan;
    img.header().stamp_ns() = now_ns;
    img.header().seq() = sent_;
    img.header().source_id() = 1;
    img.width() = kWidth<Image>;
    img.height() = kHeight<Image>;
    img.encoding() = msg::kEncodingMono8;
    if (config_.corrupt_every > 0 && (sent_ + 1) % static_cast<std::uint64_t>(config_.corrupt_every) == 0) {
      img.width() = kWidth<Image> + 1;
    }
    auto* px = img.data().data();
    for (std::size_t r = 0; r < kHeight<Image>; ++r) {
      for (std::size_t c = 0; c < kWidth<Image>; ++c) px[r * kWidth<Image> + c] = PatternAt(sent_, r, c);
    }
    HPT_TRY(pub_->Publish(std::move(loan)));
    ++sent_;
    return Ok();
  }

 private:
  std::shared_ptr<Participant> participant_;
  framework::Topic topic_;
  SourceConfig config_;
  std::unique_ptr<framework::Publisher<Image>> pub_;
  std::unique_ptr<framework::Subscriber<msg::FrameReport>> reports_;
  std::mutex mutex_;
  bool reader_ready_ = false;
  TimeNs activated_ns_ = 0;
  std::uint64_t sent_ = 0;
};

/// Checks every frame it receives; done after `expected` frames or 3 s of silence after the first.
template <typename Image>
class FrameChecker final : public Component {
 public:
  FrameChecker(std::shared_ptr<Participant> participant, framework::Topic topic, int expected)
      : participant_(std::move(participant)), topic_(std::move(topic)), expected_(expected) {}
  std::string name() const override { return "frame_checker"; }
  Status Configure() override {
    HPT_ASSIGN_OR_RETURN(sub_, participant_->CreateSubscriber<Image>(
                                   topic_, [this](const Image& img, const framework::SampleMeta&) { Check(img); }));
    HPT_ASSIGN_OR_RETURN(report_pub_, participant_->CreatePublisher<msg::FrameReport>(ReportTopic(topic_)));
    return Ok();
  }
  TimeNs period_ns() const override { return 50 * kNsPerMs; }
  // Reports its counts and how many image writers its reader has matched (header.source_id).
  Status Tick(TimeNs now_ns) override {
    msg::FrameReport report;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (received_ > 0 && now_ns - last_ns_ > 3 * kNsPerSecond) silent_ = true;
      report.header().stamp_ns() = now_ns;
      report.header().seq() = reports_sent_++;
      report.header().source_id() = static_cast<std::uint32_t>(sub_->matched());
      report.frames_received() = received_;
      report.frames_invalid() = invalid_;
      report.frames_lost() = lost_;
    }
    return report_pub_->Publish(report);
  }
  bool done() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return silent_ || received_ + lost_ >= static_cast<std::uint64_t>(expected_);
  }
  void Report() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::printf("frame_check: %llu frames received, %llu invalid, %llu lost (sequence gaps)\n",
                static_cast<unsigned long long>(received_), static_cast<unsigned long long>(invalid_),
                static_cast<unsigned long long>(lost_));
    if (!first_error_.empty()) std::printf("frame_check: first invalid frame: %s\n", first_error_.c_str());
  }
  bool ok() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return invalid_ == 0 && received_ > 0;
  }

 private:
  void Check(const Image& img) {
    std::string error;
    const std::uint64_t seq = img.header().seq();
    if (img.width() != kWidth<Image> || img.height() != kHeight<Image>) {
      error = "frame " + std::to_string(seq) + ": declared " + std::to_string(img.width()) + "x" +
              std::to_string(img.height()) + " but this image type holds " + std::to_string(kWidth<Image>) + "x" +
              std::to_string(kHeight<Image>);
    } else if (img.encoding() != msg::kEncodingMono8) {
      error = "frame " + std::to_string(seq) + ": encoding " + std::to_string(img.encoding()) + " is not mono8";
    } else {
      const auto* px = img.data().data();
      for (std::size_t r = 0; r < kHeight<Image> && error.empty(); r += 7) {
        for (std::size_t c = 0; c < kWidth<Image>; c += 5) {
          if (px[r * kWidth<Image> + c] != PatternAt(seq, r, c)) {
            error = "frame " + std::to_string(seq) + ": pixel (" + std::to_string(c) + ", " + std::to_string(r) +
                    ") is " + std::to_string(px[r * kWidth<Image> + c]) + ", expected " +
                    std::to_string(PatternAt(seq, r, c));
            break;
          }
        }
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (received_ > 0 && seq > last_seq_ + 1) lost_ += seq - last_seq_ - 1;
    last_seq_ = seq;
    ++received_;
    last_ns_ = MonotonicNowNs();
    if (!error.empty()) {
      ++invalid_;
      if (first_error_.empty()) first_error_ = error;
    }
  }

  std::shared_ptr<Participant> participant_;
  framework::Topic topic_;
  int expected_;
  std::unique_ptr<framework::Subscriber<Image>> sub_;
  std::unique_ptr<framework::Publisher<msg::FrameReport>> report_pub_;
  std::uint64_t reports_sent_ = 0;
  mutable std::mutex mutex_;
  std::uint64_t received_ = 0, invalid_ = 0, lost_ = 0, last_seq_ = 0;
  TimeNs last_ns_ = 0;
  bool silent_ = false;
  std::string first_error_;
};

template <typename Image>
int Run(std::shared_ptr<Participant> participant, const framework::Topic& topic, const std::string& role,
        const SourceConfig& source_config) {
  framework::Executor executor;
  FrameChecker<Image>* checker = nullptr;
  if (role == "source" || role == "both") {
    executor.Add(std::make_unique<PatternSource<Image>>(participant, topic, source_config));
  }
  if (role == "check" || role == "both") {
    auto c = std::make_unique<FrameChecker<Image>>(participant, topic, source_config.frames);
    checker = c.get();
    executor.Add(std::move(c));
  }
  if (Status s = executor.Start(); !s) {
    std::fprintf(stderr, "hpt_frame_check: %s\n", s.error().ToString().c_str());
    return 1;
  }
  const auto& stop = framework::InstallStopSignalHandlers();
  Status spun = executor.Spin(stop);
  executor.Stop();
  if (!spun) {
    std::fprintf(stderr, "hpt_frame_check: %s\n", spun.error().ToString().c_str());
    return 1;
  }
  if (checker != nullptr) {
    checker->Report();
    return checker->ok() ? 0 : 1;
  }
  std::printf("frame_check: source sent %d frames on %s\n", source_config.frames, topic.name.c_str());
  return 0;
}

int Main(int argc, char** argv) {
  hpt::cli::App app{"Synthetic complex-image source and frame checker over DDS"};
  std::string role = "both";
  std::string participant_file;
  std::string transport;
  int domain = -1;
  int resolution = 640;
  SourceConfig source;
  std::string topic_suffix;
  app.add_option("--role", role, "source, check or both")->check(hpt::cli::IsMember({"source", "check", "both"}));
  app.add_option("--participant", participant_file, "participant config YAML (default: shm profile, domain 0)");
  app.add_option("--transport", transport, "override the transport profile: shm, loopback or lan");
  app.add_option("--domain", domain, "override the DDS domain id")
      ->check(hpt::cli::Range(0, 232));
  app.add_option("--width", resolution, "640 (640x480) or 1280 (1280x1024)")->check(hpt::cli::IsMember({640, 1280}));
  app.add_option("--frames", source.frames, "frames to send / expect")->check(hpt::cli::Positive());
  app.add_option("--rate", source.rate_hz, "frame rate, Hz")->check(hpt::cli::Range(0.1, 1000.0));
  app.add_option("--corrupt-every", source.corrupt_every, "declare a wrong size on every N-th frame (tests)");
  app.add_option("--topic-suffix", topic_suffix, "appended to the image topic name (tests)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  framework::ParticipantConfig pc;
  if (!participant_file.empty()) {
    auto loaded = framework::LoadParticipantConfig(participant_file);
    if (!loaded) {
      std::fprintf(stderr, "hpt_frame_check: %s\n", loaded.error().ToString().c_str());
      return 2;
    }
    pc = *loaded;
  }
  if (!transport.empty()) {
    auto t = LoadConfigFromString<framework::ParticipantConfig>("transport: " + transport, "--transport");
    if (!t) {
      std::fprintf(stderr, "hpt_frame_check: %s\n", t.error().ToString().c_str());
      return 2;
    }
    pc.transport = t->transport;
  }
  if (domain >= 0) pc.domain_id = domain;
  pc.name = "hpt_frame_check_" + role;
  auto participant = Participant::Create(pc);
  if (!participant) {
    std::fprintf(stderr, "hpt_frame_check: %s\n", participant.error().ToString().c_str());
    return 2;
  }
  if (resolution == 640) {
    return Run<msg::ComplexImageVga>(*participant, framework::topics::kComplexImageVga.WithSuffix(topic_suffix), role, source);
  }
  return Run<msg::ComplexImageSxga>(*participant, framework::topics::kComplexImageSxga.WithSuffix(topic_suffix), role, source);
}

}  // namespace
}  // namespace hpt::apps

int main(int argc, char** argv) { return hpt::apps::Main(argc, argv); }
