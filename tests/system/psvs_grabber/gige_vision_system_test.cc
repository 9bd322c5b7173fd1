// The GigE Vision source (Aravis) against Aravis's simulated GigE Vision camera,
// arv-fake-gv-camera-0.8, on 127.0.0.1: frames and their size, the software trigger's pacing,
// stamps mapped onto this host's clock, lost packets and frames counted, a camera that vanishes
// and comes back, settings the camera refuses; and the grabber component publishing the camera's
// frames over DDS. The simulator paces frames by the wall clock: the assertions are on counts,
// order and stamp bounds (a stamp between the trigger and the frame's arrival), never on speed.

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hpt/psvs_grabber/gige_vision_source.h"
#include "hpt/psvs_grabber/psvs_grabber_component.h"
#include "hpt/testing/component_harness.h"
#include "hpt/testing/process.h"

namespace hpt::psvs_grabber {
namespace {

using ::testing::HasSubstr;

using namespace std::chrono_literals;

constexpr const char* kSerial = "HPTSIM";

// Whether a UDP socket is bound to 127.0.0.1:3956 (the simulator's GVCP port), from /proc.
bool GvcpPortBound() {
  std::ifstream in("/proc/net/udp");
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string slot, local;
    f >> slot >> local;
    if (local == "0100007F:0F74" || local == "00000000:0F74") return true;
  }
  return false;
}

bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

// The simulated camera, started under `timeout` (it ends within 90 s whatever happens to this
// process) and stopped by SIGTERM, which `timeout` passes on. One per machine at a time: the
// lock file serialises the tests of every build tree that use 127.0.0.1:3956.
class Simulator {
 public:
  Simulator() {
    lock_fd_ = ::open("/tmp/hpt_arv_fake_gv_camera_127.0.0.1.lock", O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (lock_fd_ >= 0) ::flock(lock_fd_, LOCK_EX);
  }
  ~Simulator() {
    Stop();
    if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
  }
  // Starts it; `lost_per_thousand` GVSP packets are dropped on purpose. A failure to start
  // (the port taken by another program) is a test failure naming the simulator's output.
  ::testing::AssertionResult Start(int lost_per_thousand = 0) {
    if (!WaitFor([] { return !GvcpPortBound(); }, 5s)) {
      return ::testing::AssertionFailure() << "127.0.0.1:3956 is taken by another program";
    }
    std::vector<std::string> argv = {HPT_TIMEOUT_PROGRAM, "--kill-after=2", "90", HPT_ARV_FAKE_GV_CAMERA,
                                     "-i", "127.0.0.1", "-s", kSerial};
    if (lost_per_thousand > 0) {
      argv.push_back("-r");
      argv.push_back(std::to_string(lost_per_thousand));
    }
    process_.emplace(testing::Process::Start(argv));
    if (!WaitFor(GvcpPortBound, 10s)) {
      const auto r = process_->Wait(1s);
      process_.reset();
      return ::testing::AssertionFailure() << "the simulator did not bind 127.0.0.1:3956: " << r.output;
    }
    return ::testing::AssertionSuccess();
  }
  void Stop() {
    if (!process_) return;
    process_->Signal(SIGTERM);
    process_->Wait(5s);
    process_.reset();
    WaitFor([] { return !GvcpPortBound(); }, 5s);
  }

 private:
  int lock_fd_ = -1;
  std::optional<testing::Process> process_;
};

std::string StatsText(const GigeVisionStats& s) {
  std::ostringstream os;
  os << "frames " << s.frames << ", completed " << s.completed_buffers << ", failures " << s.failures
     << ", incomplete " << s.incomplete_frames << ", id gaps " << s.frame_id_gaps << ", missing packets "
     << s.missing_packets << ", resend requests " << s.resend_requests << ", underruns " << s.underruns
     << ", wait timeouts " << s.wait_timeouts << ", vanished " << s.vanished << ", reconnects " << s.reconnects;
  return os.str();
}

GigeVisionConfig SimConfig(GigeTrigger trigger) {
  GigeVisionConfig c;
  c.address = "127.0.0.1";
  c.device_id = kSerial;
  c.trigger = trigger;
  c.frame_rate_hz = 50.0;
  c.exposure_us = 2000.0;
  c.frame_timeout_ms = 500;
  c.reconnect_interval_ms = 200;
  return c;
}

TEST(GigeVisionSystemTest, FreeRunningFramesArriveWithTheirSizeAndMonotonicMappedStamps) {
  Simulator sim;
  ASSERT_TRUE(sim.Start());
  auto cam = OpenGigeVisionCamera(SimConfig(GigeTrigger::kFreeRunning));
  ASSERT_TRUE(cam) << cam.error().ToString();
  EXPECT_THAT((*cam)->Describe(), HasSubstr(kSerial)) << (*cam)->Describe();
  TimeNs last_stamp = 0, last_device = 0;
  std::uint64_t last_id = 0;
  std::vector<double> lead_us;  // reception - mapped stamp
  for (int i = 0; i < 20; ++i) {
    auto f = (*cam)->Next();
    ASSERT_TRUE(f) << f.error().ToString();
    ASSERT_TRUE(f->has_value());
    const Frame& fr = **f;
    const TimeNs taken = MonotonicNowNs();
    EXPECT_TRUE(CheckComplexImage(fr.image, 640, 480, fr.origin));
    EXPECT_EQ(fr.index, i);
    EXPECT_DOUBLE_EQ(fr.exposure_us, 2000.0);
    // The mapped stamp is on this host's monotonic clock: not after the leader's reception,
    // which is not after the frame was taken, and less than a second before it.
    EXPECT_LE(fr.stamp_ns, fr.received_ns) << "frame " << i;
    EXPECT_LE(fr.received_ns, taken) << "frame " << i;
    EXPECT_LT(taken - fr.stamp_ns, kNsPerSecond) << "frame " << i;
    if (i > 0) {
      EXPECT_GT(fr.stamp_ns, last_stamp) << "frame " << i;
      EXPECT_GT(fr.device_stamp_ns, last_device) << "frame " << i;
      EXPECT_NE(fr.device_frame_id, last_id) << "frame " << i;
    }
    last_stamp = fr.stamp_ns;
    last_device = fr.device_stamp_ns;
    last_id = fr.device_frame_id;
    lead_us.push_back(static_cast<double>(fr.received_ns - fr.stamp_ns) * 1e-3);
  }
  std::sort(lead_us.begin(), lead_us.end());
  std::printf("leader reception - mapped stamp over 20 frames: min %.0f us, median %.0f us, max %.0f us\n",
              lead_us.front(), lead_us[lead_us.size() / 2], lead_us.back());
  const GigeVisionStats s = (*cam)->stats();
  EXPECT_EQ(s.frames, 20u);
  EXPECT_GE(s.completed_buffers, 20u);
  EXPECT_GT(s.received_packets, 20u * 200u);  // 307200 bytes in packets of under 1500
  EXPECT_EQ(s.vanished, 0u);
  EXPECT_EQ(s.lost_frames, s.incomplete_frames + s.frame_id_gaps);
}

TEST(GigeVisionSystemTest, SoftwareTriggerPacesFramesOnePerTrigger) {
  Simulator sim;
  ASSERT_TRUE(sim.Start());
  auto cam = OpenGigeVisionCamera(SimConfig(GigeTrigger::kSoftware));
  ASSERT_TRUE(cam) << cam.error().ToString();
  // Untriggered, nothing comes: a timeout that says why.
  auto none = (*cam)->Next();
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kTimeout);
  EXPECT_THAT(none.error().message, HasSubstr("no frame within 500 ms")) << none.error().message;
  EXPECT_THAT(none.error().message, HasSubstr("trigger: software")) << none.error().message;
  constexpr int kTriggers = 8;
  TimeNs last_stamp = 0;
  for (int i = 0; i < kTriggers; ++i) {
    const TimeNs before = MonotonicNowNs();
    ASSERT_TRUE((*cam)->SoftwareTrigger());
    auto f = (*cam)->Next();
    ASSERT_TRUE(f) << "trigger " << i << ": " << f.error().ToString() << "; " << StatsText((*cam)->stats());
    const TimeNs after = MonotonicNowNs();
    // The exposure the trigger started, on this host's clock: after the trigger was sent (the
    // simulator's clock is this machine's wall clock, read to the microsecond) and before the
    // frame was taken.
    EXPECT_GE((*f)->stamp_ns, before - 1000 * 1000) << "trigger " << i;  // 1 ms for the us clocks
    EXPECT_LE((*f)->stamp_ns, after) << "trigger " << i;
    EXPECT_GT((*f)->stamp_ns, last_stamp);
    last_stamp = (*f)->stamp_ns;
  }
  // No trigger, no frame.
  auto extra = (*cam)->Next();
  ASSERT_FALSE(extra);
  EXPECT_EQ(extra.error().code, ErrorCode::kTimeout);
  const GigeVisionStats s = (*cam)->stats();
  EXPECT_EQ(s.frames, static_cast<std::uint64_t>(kTriggers));
  EXPECT_EQ(s.wait_timeouts, 2u);
  EXPECT_EQ(s.frame_id_gaps, 0u);
  EXPECT_EQ(s.warmup_frames, 1u);  // the frame taken at open, before the first trigger counted
  // Software triggers are for trigger: software only.
  auto free_running = SimConfig(GigeTrigger::kFreeRunning);
  cam->reset();
  auto cam2 = OpenGigeVisionCamera(free_running);
  ASSERT_TRUE(cam2) << cam2.error().ToString();
  const Status refused = (*cam2)->SoftwareTrigger();
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  EXPECT_THAT(refused.error().message, HasSubstr("free_running")) << refused.error().message;
}

TEST(GigeVisionSystemTest, LostPacketsAreCountedResentOrTheFrameCountedLost) {
  Simulator sim;
  ASSERT_TRUE(sim.Start(20));  // 2 % of the GVSP packets dropped by the simulator
  {
    auto cam = OpenGigeVisionCamera(SimConfig(GigeTrigger::kFreeRunning));
    ASSERT_TRUE(cam) << cam.error().ToString();
    int frames = 0;
    for (int i = 0; i < 6; ++i) {
      auto f = (*cam)->Next();
      if (f) ++frames;
    }
    const GigeVisionStats s = (*cam)->stats();
    std::printf("resend on: frames %d, missing packets %llu, resend requests %llu, resent %llu, incomplete %llu, "
                "failures %llu\n",
                frames, static_cast<unsigned long long>(s.missing_packets),
                static_cast<unsigned long long>(s.resend_requests), static_cast<unsigned long long>(s.resent_packets),
                static_cast<unsigned long long>(s.incomplete_frames), static_cast<unsigned long long>(s.failures));
    // The simulator drops packets but does not answer resend requests: the requests are
    // counted, and the frames that stay incomplete are counted lost.
    EXPECT_GT(s.missing_packets, 0u);
    EXPECT_GT(s.resend_requests, 0u);
    EXPECT_EQ(s.frames, static_cast<std::uint64_t>(frames));
    EXPECT_EQ(s.lost_frames, s.incomplete_frames + s.frame_id_gaps);
    EXPECT_GE(s.failures, s.incomplete_frames);
  }
  {
    auto c = SimConfig(GigeTrigger::kFreeRunning);
    c.packet_resend = false;
    auto cam = OpenGigeVisionCamera(c);
    ASSERT_TRUE(cam) << cam.error().ToString();
    for (int i = 0; i < 3; ++i) (void)(*cam)->Next();
    const GigeVisionStats s = (*cam)->stats();
    std::printf("resend off: frames %llu, missing packets %llu, incomplete %llu, failures %llu, lost %llu\n",
                static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.missing_packets),
                static_cast<unsigned long long>(s.incomplete_frames), static_cast<unsigned long long>(s.failures),
                static_cast<unsigned long long>(s.lost_frames));
    // 228 packets a frame at 2 %: nearly every frame misses one, and none is asked again.
    EXPECT_EQ(s.resend_requests, 0u);
    EXPECT_GT(s.incomplete_frames, 0u);
    EXPECT_GE(s.lost_frames, s.incomplete_frames);
    EXPECT_GT(s.failures, 0u);
  }
}

TEST(GigeVisionSystemTest, AVanishedCameraIsAClearErrorAndIsReconnectedWhenBack) {
  Simulator sim;
  ASSERT_TRUE(sim.Start());
  auto c = SimConfig(GigeTrigger::kFreeRunning);
  c.frame_rate_hz = 20.0;
  auto cam = OpenGigeVisionCamera(c);
  ASSERT_TRUE(cam) << cam.error().ToString();
  TimeNs last_stamp = 0;
  for (int i = 0; i < 3; ++i) {
    auto f = (*cam)->Next();
    ASSERT_TRUE(f) << f.error().ToString();
    last_stamp = (*f)->stamp_ns;
  }
  sim.Stop();
  const TimeNs stopped = MonotonicNowNs();
  // Frames already received may still come; then the vanish, naming the camera.
  std::optional<Error> vanished;
  for (int i = 0; i < 20 && !vanished; ++i) {
    auto f = (*cam)->Next();
    if (f) {
      last_stamp = (*f)->stamp_ns;
      continue;
    }
    vanished = f.error();
  }
  ASSERT_TRUE(vanished);
  std::printf("vanish reported %.2f s after the simulator stopped\n", NsToSeconds(MonotonicNowNs() - stopped));
  EXPECT_EQ(vanished->code, ErrorCode::kUnavailable) << vanished->ToString();
  EXPECT_THAT(vanished->message, HasSubstr("GigE Vision camera 'HPTSIM' at 127.0.0.1 vanished")) << vanished->message;
  EXPECT_FALSE((*cam)->connected());
  const Status trigger_away = (*cam)->SoftwareTrigger();
  EXPECT_FALSE(trigger_away);
  // While it is away each call tries once more and says so.
  auto away = (*cam)->Next();
  ASSERT_FALSE(away);
  EXPECT_EQ(away.error().code, ErrorCode::kUnavailable);
  EXPECT_THAT(away.error().message, HasSubstr("reconnect attempt 1")) << away.error().message;
  EXPECT_THAT(away.error().message, HasSubstr("127.0.0.1")) << away.error().message;
  // Back: frames again, on the same clock.
  ASSERT_TRUE(sim.Start());
  const TimeNs restarted = MonotonicNowNs();
  std::optional<Frame> back;
  std::string errors;
  for (int i = 0; i < 30 && !back; ++i) {
    auto f = (*cam)->Next();
    if (f) back = **f;
    else errors += f.error().message + "\n";
  }
  ASSERT_TRUE(back) << errors;
  std::printf("first frame %.2f s after the simulator restarted\n", NsToSeconds(MonotonicNowNs() - restarted));
  EXPECT_TRUE((*cam)->connected());
  EXPECT_GT(back->stamp_ns, last_stamp);
  EXPECT_TRUE(CheckComplexImage(back->image, 640, 480, back->origin));
  const GigeVisionStats s = (*cam)->stats();
  EXPECT_EQ(s.vanished, 1u);
  EXPECT_EQ(s.reconnects, 1u);
  auto next = (*cam)->Next();
  ASSERT_TRUE(next) << next.error().ToString();
  EXPECT_GT((*next)->stamp_ns, back->stamp_ns);
}

TEST(GigeVisionSystemTest, SettingsTheCameraCannotTakeAreRefusedNamingFieldValueAndRange) {
  Simulator sim;
  ASSERT_TRUE(sim.Start());
  struct Case {
    const char* what;
    std::function<void(GigeVisionConfig*)> set;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"exposure", [](GigeVisionConfig* c) { c->exposure_us = 5.0; },
       {"'HPTSIM' at 127.0.0.1", "exposure_us 5 is outside the camera's range [10, 1e+07] us"}},
      {"frame rate", [](GigeVisionConfig* c) { c->frame_rate_hz = 0.05; },
       {"frame_rate_hz 0.05 is outside the camera's range [0.1, 1000] Hz"}},
      {"region", [](GigeVisionConfig* c) { c->width_px = 4000; }, {"width_px x height_px 4000x480 at offset_x_px 0 does not fit the camera's widths [1, 2048] px"}},
      {"trigger line", [](GigeVisionConfig* c) {
         c->trigger = GigeTrigger::kLine;
         c->trigger_line = "Line7";
       },
       {"trigger_line 'Line7' is not one of its trigger sources", "Line0"}},
      {"device id", [](GigeVisionConfig* c) { c->device_id = "OTHER42"; },
       {"device_id 'OTHER42' does not match the camera found there", "HPTSIM"}},
  };
  for (const Case& k : cases) {
    GigeVisionConfig c = SimConfig(GigeTrigger::kSoftware);
    k.set(&c);
    auto cam = OpenGigeVisionCamera(c);
    ASSERT_FALSE(cam) << k.what;
    for (const auto& part : k.parts) {
      EXPECT_THAT(cam.error().message, HasSubstr(part)) << k.what << ": missing '" << part << "' in "
                                                      << cam.error().message;
    }
  }
  // A line trigger the camera has is taken.
  GigeVisionConfig line = SimConfig(GigeTrigger::kLine);
  auto cam = OpenGigeVisionCamera(line);
  EXPECT_TRUE(cam) << cam.error().ToString();
}

TEST(GigeVisionSystemTest, NoCameraAtTheAddressIsAClearError) {
  Simulator sim;  // holds the lock: no simulator runs
  auto cam = OpenGigeVisionCamera(SimConfig(GigeTrigger::kSoftware));
  ASSERT_FALSE(cam);
  EXPECT_EQ(cam.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(cam.error().message, HasSubstr("GigE Vision camera 'HPTSIM' at 127.0.0.1: does not answer"))
      << cam.error().message;
}

TEST(GigeVisionSystemTest, GrabberPublishesTheCamerasFramesWithTheirStampsOverDds) {
  Simulator sim;
  ASSERT_TRUE(sim.Start());
  testing::ComponentHarness h("gige");
  ASSERT_TRUE(h.ok());
  PsvsGrabberComponentConfig cfg;
  cfg.source = GrabberSource::kGige;
  cfg.gige = SimConfig(GigeTrigger::kSoftware);
  cfg.source_id = 3;
  auto* comp = h.Start<PsvsGrabberComponent>(cfg);
  ASSERT_NE(comp, nullptr);
  auto got = std::make_shared<testing::Collector<std::shared_ptr<msg::ComplexImageVga>>>();
  auto sub = h.rig->CreateSubscriber<msg::ComplexImageVga>(
      h.T(framework::topics::kComplexImageVga),
      [got](const msg::ComplexImageVga& m, const framework::SampleMeta&) { got->Add(std::make_shared<msg::ComplexImageVga>(m)); });
  ASSERT_TRUE(testing::AllMatched(sub));
  const TimeNs before = MonotonicNowNs();
  ASSERT_TRUE(testing::SendUntil([&] { return static_cast<bool>(comp->TriggerCamera()); },
                                 [&] { return got->size() >= 1; }));
  const std::size_t first = got->size();
  ASSERT_TRUE(testing::SendUntil([&] { return static_cast<bool>(comp->TriggerCamera()); },
                                 [&] { return got->size() > first; }));
  const auto images = got->samples();
  ASSERT_GE(images.size(), 2u);
  for (const auto& img : images) {
    EXPECT_EQ(img->width(), 640u);
    EXPECT_EQ(img->height(), 480u);
    EXPECT_EQ(img->encoding(), msg::kEncodingMono8);
    EXPECT_EQ(img->exposure_us(), 2000u);
    EXPECT_EQ(img->header().source_id(), 3u);
    EXPECT_GE(img->header().stamp_ns(), before - kNsPerMs);
    EXPECT_LE(img->header().stamp_ns(), MonotonicNowNs());
  }
  EXPECT_GT(images[1]->header().stamp_ns(), images[0]->header().stamp_ns());
  const auto stats = comp->camera_stats();
  ASSERT_TRUE(stats);
  EXPECT_GE(stats->frames, images.size());
  h.ShutdownComponents();
}

}  // namespace
}  // namespace hpt::psvs_grabber
