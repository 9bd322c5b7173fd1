// The link fault injector's model on made-up arrival times (no sockets, no clock).
#include "hpt/link_fault/fault_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hpt::link_fault {
namespace {

constexpr int64_t kMs = 1'000'000;  // ns
constexpr std::size_t kFrameBytes = 1000;
constexpr uint64_t kSeed = 7;

// Admits `n` frames of kFrameBytes, one every `spacing_ns`, from time 0.
std::vector<Verdict> AdmitMany(DirectionModel* model, int n, int64_t spacing_ns) {
  std::vector<Verdict> out;
  for (int i = 0; i < n; ++i) out.push_back(model->Admit(i * spacing_ns, kFrameBytes));
  return out;
}

int Count(const std::vector<Verdict>& v, Fate fate) {
  int n = 0;
  for (const auto& x : v) n += x.fate == fate ? 1 : 0;
  return n;
}

// |count - n p| <= 5 sigma of the binomial (a seeded draw; the bound keeps the test honest).
void ExpectBinomial(int count, int n, double p) {
  const double sigma = std::sqrt(n * p * (1.0 - p));
  EXPECT_NEAR(count, n * p, 5.0 * sigma) << count << " of " << n << " at p = " << p;
}

TEST(LinkFaultModelTest, DefaultsForwardEveryFrameAtItsArrival) {
  DirectionModel model(DirectionConfig{}, kSeed, 0);
  const auto v = AdmitMany(&model, 100, kMs);
  for (std::size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(v[i].fate, Fate::kForward);
    EXPECT_EQ(v[i].release_ns, static_cast<int64_t>(i) * kMs);
    EXPECT_FALSE(v[i].duplicate);
    EXPECT_FALSE(v[i].reordered);
  }
}

TEST(LinkFaultModelTest, OutageDropsFramesArrivingInsideItsWindowOnly) {
  DirectionConfig c;
  c.outages = {{100.0, 50.0}};
  DirectionModel model(c, kSeed, 0);
  EXPECT_EQ(model.Admit(99 * kMs, kFrameBytes).fate, Fate::kForward);
  EXPECT_EQ(model.Admit(100 * kMs, kFrameBytes).fate, Fate::kDropOutage);  // start inclusive
  EXPECT_EQ(model.Admit(149 * kMs, kFrameBytes).fate, Fate::kDropOutage);
  EXPECT_EQ(model.Admit(150 * kMs, kFrameBytes).fate, Fate::kForward);     // end exclusive
}

TEST(LinkFaultModelTest, DownForGoodDropsEveryFrameFromItsStart) {
  DirectionConfig c;
  c.outages = {*ParseOutage("500:")};
  DirectionModel model(c, kSeed, 0);
  EXPECT_EQ(model.Admit(499 * kMs, kFrameBytes).fate, Fate::kForward);
  EXPECT_EQ(model.Admit(500 * kMs, kFrameBytes).fate, Fate::kDropOutage);
  EXPECT_EQ(model.Admit(3600'000 * kMs, kFrameBytes).fate, Fate::kDropOutage);
}

TEST(LinkFaultModelTest, OutageTextsParseAndBadOnesNameTheText) {
  EXPECT_EQ(ParseOutage("2000:500")->start_ms, 2000.0);
  EXPECT_EQ(ParseOutage("2000:500")->duration_ms, 500.0);
  EXPECT_TRUE(std::isinf(ParseOutage("2000:inf")->duration_ms));
  EXPECT_TRUE(std::isinf(ParseOutage("0:")->duration_ms));
  for (const char* bad : {"2000", "2000:0", "-1:5", "x:5", "5:y", ":5", "2000:500:1"}) {
    const auto r = ParseOutage(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find(std::string("'") + bad + "'"), std::string::npos) << r.error().message;
  }
}

TEST(LinkFaultModelTest, LossDropsABinomialFraction) {
  constexpr int kFrames = 20000;
  for (const double p : {0.05, 0.2}) {
    DirectionConfig c;
    c.loss_probability = p;
    DirectionModel model(c, kSeed, 0);
    ExpectBinomial(Count(AdmitMany(&model, kFrames, kMs), Fate::kDropLoss), kFrames, p);
  }
}

TEST(LinkFaultModelTest, SameSeedGivesTheSameVerdictsAndAnotherSeedOthers) {
  DirectionConfig c;
  c.loss_probability = 0.3;
  c.duplicate_probability = 0.2;
  DirectionModel first(c, kSeed, 0);
  DirectionModel again(c, kSeed, 0);
  DirectionModel other_seed(c, kSeed + 1, 0);
  DirectionModel other_direction(c, kSeed, 1);
  int differ_seed = 0;
  int differ_direction = 0;
  for (int i = 0; i < 1000; ++i) {
    const Verdict a = first.Admit(i * kMs, kFrameBytes);
    const Verdict b = again.Admit(i * kMs, kFrameBytes);
    const Verdict s = other_seed.Admit(i * kMs, kFrameBytes);
    const Verdict d = other_direction.Admit(i * kMs, kFrameBytes);
    EXPECT_EQ(a.fate, b.fate);
    EXPECT_EQ(a.duplicate, b.duplicate);
    differ_seed += (a.fate != s.fate || a.duplicate != s.duplicate) ? 1 : 0;
    differ_direction += (a.fate != d.fate || a.duplicate != d.duplicate) ? 1 : 0;
  }
  EXPECT_GT(differ_seed, 100);
  EXPECT_GT(differ_direction, 100);
}

TEST(LinkFaultModelTest, TurningOnDuplicationLeavesTheLossDrawsAsTheyWere) {
  DirectionConfig lossy;
  lossy.loss_probability = 0.3;
  DirectionConfig lossy_and_duplicating = lossy;
  lossy_and_duplicating.duplicate_probability = 0.5;
  DirectionModel a(lossy, kSeed, 0);
  DirectionModel b(lossy_and_duplicating, kSeed, 0);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(a.Admit(i * kMs, kFrameBytes).fate, b.Admit(i * kMs, kFrameBytes).fate);
}

TEST(LinkFaultModelTest, DuplicationMarksABinomialFraction) {
  constexpr int kFrames = 20000;
  constexpr double kP = 0.1;
  DirectionConfig c;
  c.duplicate_probability = kP;
  DirectionModel model(c, kSeed, 0);
  int duplicates = 0;
  for (const auto& v : AdmitMany(&model, kFrames, kMs)) duplicates += v.duplicate ? 1 : 0;
  ExpectBinomial(duplicates, kFrames, kP);
}

TEST(LinkFaultModelTest, DelayAddsItsFixedTime) {
  DirectionConfig c;
  c.delay_ms = 20.0;
  DirectionModel model(c, kSeed, 0);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(model.Admit(i * kMs, kFrameBytes).release_ns, (i + 20) * kMs);
}

TEST(LinkFaultModelTest, JitterStaysWithinItsBoundAndKeepsOrderByDefault) {
  DirectionConfig c;
  c.delay_ms = 5.0;
  c.jitter_ms = 4.0;
  DirectionModel model(c, kSeed, 0);
  int64_t last = 0;
  int held_behind = 0;
  for (int i = 0; i < 2000; ++i) {
    const int64_t arrival = i * kMs / 4;  // closer than the jitter: order must be enforced
    const Verdict v = model.Admit(arrival, kFrameBytes);
    EXPECT_GE(v.release_ns, last) << "frame " << i << " would overtake the one before it";
    EXPECT_GE(v.release_ns, arrival + 1 * kMs);
    held_behind += v.release_ns == last ? 1 : 0;
    last = v.release_ns;
  }
  EXPECT_GT(held_behind, 0);
}

TEST(LinkFaultModelTest, JitterReordersWhenAllowedAndStaysWithinItsBound) {
  for (const auto distribution : {JitterDistribution::kUniform, JitterDistribution::kNormal}) {
    DirectionConfig c;
    c.delay_ms = 5.0;
    c.jitter_ms = 2.0;
    c.jitter_distribution = distribution;
    c.jitter_reorders = true;
    DirectionModel model(c, kSeed, 0);
    int64_t last = 0;
    int inversions = 0;
    double sum_ms = 0.0;
    double sum_sq_ms = 0.0;
    constexpr int kFrames = 4000;
    for (int i = 0; i < kFrames; ++i) {
      const int64_t arrival = i * kMs / 4;
      const Verdict v = model.Admit(arrival, kFrameBytes);
      const double jitter_ms = static_cast<double>(v.release_ns - arrival) / kMs - c.delay_ms;
      if (distribution == JitterDistribution::kUniform) {
        EXPECT_LE(std::abs(jitter_ms), c.jitter_ms + 1e-6);
      }
      sum_ms += jitter_ms;
      sum_sq_ms += jitter_ms * jitter_ms;
      inversions += v.release_ns < last ? 1 : 0;
      last = v.release_ns;
    }
    const double mean_ms = sum_ms / kFrames;
    const double sd_ms = std::sqrt(sum_sq_ms / kFrames - mean_ms * mean_ms);
    const double expected_sd_ms = distribution == JitterDistribution::kUniform ? c.jitter_ms / std::sqrt(3.0) : c.jitter_ms;
    EXPECT_NEAR(mean_ms, 0.0, 0.15);
    EXPECT_NEAR(sd_ms, expected_sd_ms, 0.1 * expected_sd_ms);
    EXPECT_GT(inversions, 100);
  }
}

TEST(LinkFaultModelTest, ReorderHoldsAFractionBackAndNoneWhenNotAsked) {
  constexpr int kFrames = 10000;
  constexpr double kP = 0.05;
  DirectionConfig c;
  c.reorder_probability = kP;
  c.reorder_hold_ms = 3.0;
  DirectionModel model(c, kSeed, 0);
  int held = 0;
  for (int i = 0; i < kFrames; ++i) {
    const Verdict v = model.Admit(i * kMs, kFrameBytes);
    EXPECT_EQ(v.release_ns, i * kMs + (v.reordered ? 3 * kMs : 0));
    held += v.reordered ? 1 : 0;
  }
  ExpectBinomial(held, kFrames, kP);

  DirectionModel plain(DirectionConfig{}, kSeed, 0);
  for (const auto& v : AdmitMany(&plain, kFrames, kMs)) EXPECT_FALSE(v.reordered);
}

TEST(LinkFaultModelTest, ReorderedFrameDoesNotHoldBackTheFramesBehindIt) {
  DirectionConfig c;
  c.reorder_probability = 1.0;
  c.reorder_hold_ms = 10.0;
  c.jitter_ms = 0.0;
  DirectionModel model(c, kSeed, 0);
  // Every frame is held 10 ms; the order-keeping rule must use the unheld times, or every frame
  // would queue behind the hold of the one before and the hold would add up.
  for (int i = 0; i < 5; ++i) EXPECT_EQ(model.Admit(i * kMs, kFrameBytes).release_ns, (i + 10) * kMs);
}

TEST(LinkFaultModelTest, RateCapSpacesFramesBySerialisationTimeAndDropsOnAFullQueue) {
  DirectionConfig c;
  c.rate_bps = 1e6;      // 1000-byte frames: 8 ms each
  c.queue_frames = 3;
  DirectionModel model(c, kSeed, 0);
  // Five frames at once: three are queued (8, 16, 24 ms), two are dropped.
  std::vector<Verdict> v;
  for (int i = 0; i < 5; ++i) v.push_back(model.Admit(0, kFrameBytes));
  EXPECT_EQ(v[0].release_ns, 8 * kMs);
  EXPECT_EQ(v[1].release_ns, 16 * kMs);
  EXPECT_EQ(v[2].release_ns, 24 * kMs);
  EXPECT_EQ(v[3].fate, Fate::kDropQueue);
  EXPECT_EQ(v[4].fate, Fate::kDropQueue);
  // At 8 ms the first has left: one place is free again, behind the third.
  EXPECT_EQ(model.Admit(8 * kMs, kFrameBytes).release_ns, 32 * kMs);
  EXPECT_EQ(model.Admit(8 * kMs, kFrameBytes).fate, Fate::kDropQueue);
  // An idle link serialises at once.
  EXPECT_EQ(model.Admit(100 * kMs, kFrameBytes).release_ns, 108 * kMs);
}

TEST(LinkFaultModelTest, RateCapBoundsTheDeliveredBitsOverAnyWindow) {
  DirectionConfig c;
  c.rate_bps = 2e6;
  c.queue_frames = 50;
  c.delay_ms = 3.0;
  DirectionModel model(c, kSeed, 0);
  // Offered: 1000-byte frames every 2 ms (4 Mbit/s) for 2 s.
  std::vector<int64_t> releases;
  int dropped = 0;
  for (int i = 0; i < 1000; ++i) {
    const Verdict v = model.Admit(i * 2 * kMs, kFrameBytes);
    if (v.fate == Fate::kForward) releases.push_back(v.release_ns);
    dropped += v.fate == Fate::kDropQueue ? 1 : 0;
  }
  EXPECT_GT(dropped, 400);
  const double window_s = static_cast<double>(releases.back() - releases.front()) / 1e9;
  const double bits = static_cast<double>(releases.size() - 1) * kFrameBytes * 8;
  EXPECT_LE(bits, c.rate_bps * window_s * 1.0001);
  EXPECT_GE(bits, c.rate_bps * window_s * 0.99);
}

TEST(LinkFaultModelTest, ProblemsNameEachBadFieldAndItsValue) {
  DirectionConfig c;
  c.loss_probability = 1.5;
  c.delay_ms = -2.0;
  c.queue_frames = 0;
  c.reorder_hold_ms = 0.0;
  c.outages = {{-1.0, 5.0}};
  const auto p = c.Problems("a_to_b.");
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[0], "a_to_b.delay_ms: -2 must be a finite number >= 0");
  EXPECT_EQ(p[1], "a_to_b.loss_probability: 1.5 is not a probability in [0, 1]");
  EXPECT_EQ(p[2], "a_to_b.reorder_hold_ms: 0 must be a finite number > 0");
  EXPECT_EQ(p[3], "a_to_b.queue_frames: 0 must be >= 1");
  EXPECT_EQ(p[4], "a_to_b.outages[0].start_ms: -1 must be a finite number >= 0");
  EXPECT_TRUE(DirectionConfig{}.Problems().empty());
}

TEST(LinkFaultModelTest, CountersAreFlatJsonFieldsWithTheirPrefix) {
  DirectionCounters c;
  c.frames_in = 12;
  c.dropped_queue = 3;
  const std::string json = CountersJsonFields(c, "b_to_a.");
  EXPECT_NE(json.find("\"b_to_a.frames_in\": 12, "), std::string::npos) << json;
  EXPECT_NE(json.find("\"b_to_a.dropped_queue\": 3, "), std::string::npos) << json;
  EXPECT_NE(json.find("\"b_to_a.kernel_drops\": 0"), std::string::npos) << json;
}

}  // namespace
}  // namespace hpt::link_fault
