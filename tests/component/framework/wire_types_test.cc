// Every wire type crosses Fast DDS shared memory between two participants and arrives equal,
// field by field, to what was published.
#include <gtest/gtest.h>

#include <random>

#include "hpt/msg/robot.h"
#include "hpt/msg/sim.h"
#include "hpt/msg/system.h"
#include "hpt/msg/teach.h"
#include "hpt/msg/vision.h"
#include "hpt/framework/raw.h"
#include "hpt/testing/dds.h"

namespace hpt {
namespace {

using testing::Collector;
using testing::kMatchTimeoutNs;

// Seeded fillers: every field gets a value that differs from its default.
class Filler {
 public:
  explicit Filler(std::uint64_t seed) : rng_(seed) {}
  double D() { return std::uniform_real_distribution<double>(-1e4, 1e4)(rng_); }
  std::uint32_t U() { return std::uniform_int_distribution<std::uint32_t>(1, 0xFFFFFFF0u)(rng_); }
  std::uint64_t U64() { return (std::uint64_t{U()} << 32) | U(); }
  bool B() { return true; }

  void Fill(msg::Header& h) {
    h.stamp_ns() = static_cast<std::int64_t>(U64() >> 1);
    h.seq() = U64();
    h.source_id() = U();
    h.frame_id() = U();
  }
  void Fill(msg::StateVector& s) {
    s.x_mm() = D(); s.y_mm() = D(); s.z_mm() = D();
    s.yaw_deg() = D(); s.pitch_deg() = D(); s.roll_deg() = D();
  }
  template <std::size_t N>
  void Fill(std::array<double, N>& a) { for (auto& x : a) x = D(); }
  template <std::size_t N>
  void Fill(std::array<std::uint8_t, N>& a) { for (auto& x : a) x = static_cast<std::uint8_t>(U()); }

  void Fill(msg::ComplexImageVga& m) { Fill(m.header()); m.width() = 640; m.height() = 480; m.encoding() = 1; m.exposure_us() = U(); Fill(m.data()); }
  void Fill(msg::ComplexImageSxga& m) { Fill(m.header()); m.width() = 1280; m.height() = 1024; m.encoding() = 1; m.exposure_us() = U(); Fill(m.data()); }
  void Fill(msg::Blob& b) {
    b.u_px() = D(); b.v_px() = D(); b.u_grey_px() = D(); b.v_grey_px() = D();
    b.area_px() = U(); b.peak_dn() = U(); b.tracked() = U();
    b.flags() = U(); b.mu20_px2() = D(); b.mu11_px2() = D(); b.mu02_px2() = D();
  }
  void Fill(msg::BlobSet& m) {
    Fill(m.header()); m.width() = U(); m.height() = U(); m.overflow() = B();
    m.blobs().resize(16);
    for (auto& b : m.blobs()) Fill(b);
  }
  void Fill(msg::StereoPoint& p) {
    p.x_mm() = D(); p.y_mm() = D(); p.z_mm() = D(); Fill(p.cov_mm2());
    p.u_right_px() = D(); p.v_right_px() = D(); p.u_left_px() = D(); p.v_left_px() = D();
    p.sigma_scale() = D();
  }
  void Fill(msg::StereoPoints& m) {
    Fill(m.header()); m.unpaired_blobs() = U();
    m.points().resize(3);
    for (auto& p : m.points()) Fill(p);
  }
  void Fill(msg::TobState& m) {
    Fill(m.header()); m.status() = U(); m.sources_seen() = U(); m.source_mask() = U();
    Fill(m.c_g()); Fill(m.w_g()); Fill(m.w_p()); Fill(m.w_f()); Fill(m.position_sigma_mm());
    Fill(m.cov_g_w());
  }
  void Fill(msg::RobotState& m) {
    Fill(m.header()); m.cycle() = U(); m.flags() = U(); m.missed_cycles() = U(); m.total_missed() = U();
    Fill(m.joints_deg()); Fill(m.w_f());
  }
  void Fill(msg::FlangeScrew& m) { Fill(m.header()); m.frame() = U(); Fill(m.v_mm_s()); Fill(m.w_deg_s()); }
  void Fill(msg::PathSetPoint& m) { Fill(m.header()); m.index() = U(); Fill(m.w_t()); m.segment() = U(); m.move() = U(); }
  void Fill(msg::CorrectionReport& m) {
    Fill(m.header()); m.cycle() = U(); m.kind() = U(); m.same_cycle() = B();
    m.status_stamp_ns() = static_cast<std::int64_t>(U64() >> 1); m.command_stamp_ns() = static_cast<std::int64_t>(U64() >> 1);
    m.command_received_ns() = static_cast<std::int64_t>(U64() >> 1); m.wait_ns() = static_cast<std::int64_t>(U64() >> 1);
    Fill(m.d_mm()); Fill(m.r_deg());
  }
  void Fill(msg::PathPoint& m) {
    Fill(m.header()); m.index() = U(); m.of() = U(); m.sources_seen() = U(); m.frames_used() = U(); Fill(m.w());
    m.segment() = U(); Fill(m.cov_w());
  }
  void Fill(msg::PathBreak& m) {
    Fill(m.header()); m.number() = U(); m.before_index() = U(); m.reason() = U(); m.open() = B();
    m.origin_ns() = static_cast<std::int64_t>(U64() >> 1); m.start_time_s() = D(); m.end_time_s() = D();
  }
  void Fill(msg::ControllerStatus& m) {
    Fill(m.header()); m.mode() = U(); Fill(m.error_f()); Fill(m.screw_f()); m.saturated() = B();
  }
  void Fill(msg::ControllerSettings& m) {
    Fill(m.header()); m.zcamera_offset_mm() = D(); Fill(m.offset_mm()); Fill(m.offset_deg());
    m.stop_on_current_location() = B(); m.record() = B(); m.record_of() = U(); m.recording_delay_cycles() = U();
  }
  void Fill(msg::SimTruth& m) { Fill(m.header()); Fill(m.w_g()); Fill(m.w_p()); Fill(m.w_f()); m.segment() = U(); m.done() = B(); }
  void Fill(msg::RecorderCommand& m) { Fill(m.header()); m.command() = U(); m.argument("session_" + std::to_string(U()) + ".mcap"); }
  void Fill(msg::FrameReport& m) { Fill(m.header()); m.frames_received() = U64(); m.frames_invalid() = U64(); m.frames_lost() = U64(); }

 private:
  std::mt19937_64 rng_;
};

template <typename T>
struct WireCase {
  using Type = T;
};

template <typename C>
class WireTypeTest : public ::testing::Test {};

using WireTypes = ::testing::Types<msg::ComplexImageVga, msg::ComplexImageSxga, msg::BlobSet, msg::StereoPoints,
                                   msg::TobState, msg::RobotState, msg::FlangeScrew, msg::PathSetPoint, msg::CorrectionReport, msg::PathPoint, msg::PathBreak,
                                   msg::ControllerStatus, msg::ControllerSettings, msg::SimTruth, msg::RecorderCommand,
                                   msg::FrameReport>;
TYPED_TEST_SUITE(WireTypeTest, WireTypes);

TYPED_TEST(WireTypeTest, CrossesSharedMemoryUnchanged) {
  using T = TypeParam;
  constexpr int kSamples = 3;
  const framework::Topic topic{"hpt/test/wire", framework::QosKind::kEvent};
  auto pub_side = testing::MakeTestParticipant("wire_pub");
  auto sub_side = testing::MakeTestParticipant("wire_sub");
  ASSERT_TRUE(pub_side && sub_side);
  auto t = testing::TestTopic(topic);

  // Heap-held samples: the image types are megabytes.
  auto collector = std::make_unique<Collector<T>>();
  auto sub = sub_side->CreateSubscriber<T>(t, collector->Handler());
  ASSERT_TRUE(sub) << sub.error().ToString();
  auto pub = pub_side->CreatePublisher<T>(t);
  ASSERT_TRUE(pub) << pub.error().ToString();
  ASSERT_TRUE((*pub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs));

  Filler filler(42);
  std::vector<std::unique_ptr<T>> sent;
  for (int i = 0; i < kSamples; ++i) {
    sent.push_back(std::make_unique<T>());
    filler.Fill(*sent.back());
    ASSERT_TRUE((*pub)->Publish(*sent.back()));
  }
  ASSERT_TRUE(collector->WaitFor(kSamples)) << "received " << collector->samples().size() << " of " << kSamples;
  const auto got = collector->samples();
  for (int i = 0; i < kSamples; ++i) {
    EXPECT_TRUE(got[static_cast<std::size_t>(i)] == *sent[static_cast<std::size_t>(i)]) << "sample " << i << " differs";
    EXPECT_EQ(got[static_cast<std::size_t>(i)].header().seq(), sent[static_cast<std::size_t>(i)]->header().seq());
  }
}

TEST(ImageLoanTest, LoanedVgaFrameArrivesZeroCopyCapable) {
  auto pub_side = testing::MakeTestParticipant("loan_pub");
  auto sub_side = testing::MakeTestParticipant("loan_sub");
  ASSERT_TRUE(pub_side && sub_side);
  auto t = testing::TestTopic(framework::topics::kComplexImageVga);
  Collector<std::uint64_t> seqs;
  std::atomic<std::uint32_t> checksum_ok{0};
  auto sub = sub_side->CreateSubscriber<msg::ComplexImageVga>(t, [&](const msg::ComplexImageVga& img, const framework::SampleMeta&) {
    // The frame holds its sequence number in every byte: check a few spread over it.
    const auto want = static_cast<std::uint8_t>(img.header().seq());
    if (img.data()[0] == want && img.data()[153600] == want && img.data()[307199] == want) checksum_ok.fetch_add(1);
    seqs.Add(img.header().seq());
  });
  ASSERT_TRUE(sub);
  auto pub = pub_side->CreatePublisher<msg::ComplexImageVga>(t);
  ASSERT_TRUE(pub);
  EXPECT_TRUE((*pub)->zero_copy_capable());
  ASSERT_TRUE((*pub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*sub)->WaitForMatch(1, kMatchTimeoutNs));
  for (std::uint64_t i = 1; i <= 3; ++i) {
    auto loan = (*pub)->Borrow();
    ASSERT_TRUE(loan) << loan.error().ToString();
    (*loan)->header().seq() = i;
    (*loan)->width() = 640;
    (*loan)->height() = 480;
    (*loan)->data().fill(static_cast<std::uint8_t>(i));
    ASSERT_TRUE((*pub)->Publish(std::move(*loan)));
    ASSERT_TRUE(seqs.WaitFor(static_cast<std::size_t>(i)));  // best effort: pace by delivery
  }
  EXPECT_EQ(seqs.samples(), (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(checksum_ok.load(), 3u);
}

TEST(LoanTest, NonPlainTypeRefusesLoans) {
  auto p = testing::MakeTestParticipant("loan_refuse");
  ASSERT_TRUE(p);
  auto pub = p->CreatePublisher<msg::BlobSet>(testing::TestTopic(framework::topics::kBlobs));
  ASSERT_TRUE(pub);
  EXPECT_FALSE((*pub)->zero_copy_capable());
  auto loan = (*pub)->Borrow();
  ASSERT_FALSE(loan);
  EXPECT_NE(loan.error().message.find("not plain"), std::string::npos) << loan.error().message;
}

TEST(TopicTest, OneTopicNameCannotCarryTwoTypes) {
  auto p = testing::MakeTestParticipant("topic_clash");
  ASSERT_TRUE(p);
  const auto t = testing::TestTopic(framework::topics::kTobState);
  auto a = p->CreatePublisher<msg::TobState>(t);
  ASSERT_TRUE(a);
  auto b = p->CreatePublisher<msg::RobotState>(t);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("hpt::msg::TobState"), std::string::npos) << b.error().message;
}

TEST(RawEndpointTest, RawSubscriberSeesTheCdrOfATypedWriterAndRawPublisherFeedsATypedReader) {
  auto a = testing::MakeTestParticipant("raw_a");
  auto b = testing::MakeTestParticipant("raw_b");
  ASSERT_TRUE(a && b);
  const auto t = testing::TestTopic(framework::topics::kRobotState);
  const auto qos = framework::RawQos::FromKind(t.qos);

  Collector<std::vector<std::uint8_t>> raw_bytes;
  auto raw_sub = framework::RawSubscriber::Create(b, t.name, "hpt::msg::RobotState", qos,
                                                  [&](std::span<const std::uint8_t> cdr, const framework::SampleMeta&) {
                                                    raw_bytes.Add({cdr.begin(), cdr.end()});
                                                  });
  ASSERT_TRUE(raw_sub) << raw_sub.error().ToString();
  auto typed_pub = a->CreatePublisher<msg::RobotState>(t);
  ASSERT_TRUE(typed_pub);
  ASSERT_TRUE((*typed_pub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*raw_sub)->WaitForMatch(1, kMatchTimeoutNs));
  msg::RobotState state;
  Filler(7).Fill(state);
  ASSERT_TRUE((*typed_pub)->Publish(state));
  ASSERT_TRUE(raw_bytes.WaitFor(1));
  const std::vector<std::uint8_t> cdr = raw_bytes.samples()[0];
  ASSERT_GE(cdr.size(), 4u);
  EXPECT_EQ(cdr[0], 0x00);  // encapsulation: CDR, little endian
  EXPECT_EQ(cdr[1], 0x01);

  // Feed the same bytes back through a raw writer to a typed reader on another topic.
  const auto t2 = t.WithSuffix("_replayed");
  Collector<msg::RobotState> typed;
  auto typed_sub = a->CreateSubscriber<msg::RobotState>(t2, typed.Handler());
  ASSERT_TRUE(typed_sub);
  auto raw_pub = framework::RawPublisher::Create(b, t2.name, "hpt::msg::RobotState", qos);
  ASSERT_TRUE(raw_pub) << raw_pub.error().ToString();
  ASSERT_TRUE((*raw_pub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*typed_sub)->WaitForMatch(1, kMatchTimeoutNs));
  ASSERT_TRUE((*raw_pub)->Publish(cdr));
  ASSERT_TRUE(typed.WaitFor(1));
  EXPECT_TRUE(typed.samples()[0] == state);
}

TEST(RawEndpointTest, RawAndTypedEndpointsOfOneTypeInOneParticipantAreRefused) {
  auto p = testing::MakeTestParticipant("raw_clash");
  ASSERT_TRUE(p);
  const auto t = testing::TestTopic(framework::topics::kRobotState);
  auto typed = p->CreatePublisher<msg::RobotState>(t);
  ASSERT_TRUE(typed);
  auto raw = framework::RawSubscriber::Create(p, t.name + "_other", "hpt::msg::RobotState",
                                              framework::RawQos::FromKind(t.qos),
                                              [](std::span<const std::uint8_t>, const framework::SampleMeta&) {});
  ASSERT_FALSE(raw);
  EXPECT_NE(raw.error().message.find("needs a participant of its own"), std::string::npos) << raw.error().message;
}

}  // namespace
}  // namespace hpt
