#include "hpt/puma_alter/ddcmp_link.h"

#include <gtest/gtest.h>

namespace hpt::puma_alter {
namespace {

// Two link ends joined by an in-memory wire; `Deliver` moves what one end sent to the other.
struct Pair {
  Pair() = default;
  explicit Pair(const DdcmpLinkConfig& cfg) : a(cfg), b(cfg) {}
  DdcmpLink a, b;
  DdcmpStreamDecoder da{512}, db{512};  // decoders at a's and b's inputs
  std::vector<std::uint8_t> a_out, b_out;
  std::vector<std::vector<std::uint8_t>> a_got, b_got;
  TimeNs now = 0;

  static void Move(std::vector<std::uint8_t>* wire, DdcmpStreamDecoder* dec, DdcmpLink* to,
                   std::vector<std::uint8_t>* to_out, std::vector<std::vector<std::uint8_t>>* got, TimeNs now) {
    std::vector<DecodeEvent> ev;
    dec->Feed(*wire, &ev);
    wire->clear();
    for (const auto& e : ev) to->OnEvent(e, now, to_out, got);
  }
  void Exchange(int rounds = 4) {
    for (int i = 0; i < rounds; ++i) {
      Move(&a_out, &db, &b, &b_out, &b_got, now);
      Move(&b_out, &da, &a, &a_out, &a_got, now);
    }
  }
};

TEST(DdcmpLinkTest, StartUpReachesRunningOnBothEnds) {
  Pair p;
  p.a.Start(0, &p.a_out);
  EXPECT_EQ(p.a.state(), DdcmpState::kIStrt);
  EXPECT_EQ(p.a_out.size(), 8u);  // STRT
  p.Exchange();
  EXPECT_TRUE(p.a.running());
  EXPECT_TRUE(p.b.running());
}

TEST(DdcmpLinkTest, DataIsDeliveredInSequenceAndAcknowledgedByResp) {
  Pair p;
  p.a.Start(0, &p.a_out);
  p.Exchange();
  const std::vector<std::uint8_t> msg{1, 2, 3};
  ASSERT_TRUE(p.a.SendData(msg, 0, &p.a_out));
  ASSERT_TRUE(p.a.SendData(msg, 0, &p.a_out));
  EXPECT_EQ(p.a.unacked(), 2u);
  p.Exchange(1);
  EXPECT_EQ(p.b_got.size(), 2u);
  EXPECT_EQ(p.b.last_received(), 2);
  // b answers with its own data: RESP 2 acknowledges both.
  ASSERT_TRUE(p.b.SendData(msg, 0, &p.b_out));
  p.Exchange(1);
  EXPECT_EQ(p.a.unacked(), 0u);
  EXPECT_EQ(p.a.last_acked(), 2);
}

TEST(DdcmpLinkTest, DataCrcErrorIsNakedAndTheMessageRetransmitted) {
  Pair p;
  p.a.Start(0, &p.a_out);
  p.Exchange();
  ASSERT_TRUE(p.a.SendData(std::vector<std::uint8_t>{5, 6, 7}, 0, &p.a_out));
  p.a_out[9] ^= 0x01;  // damage a data byte on the wire
  p.Exchange(1);       // b NAKs (reason 2), a retransmits, ...
  EXPECT_EQ(p.b.counters().naks_sent, 1u);
  EXPECT_EQ(p.a.counters().naks_received, 1u);
  EXPECT_EQ(p.a.counters().retransmissions, 1u);
  p.Exchange(1);
  ASSERT_EQ(p.b_got.size(), 1u);
  EXPECT_EQ(p.b_got[0], (std::vector<std::uint8_t>{5, 6, 7}));
}

TEST(DdcmpLinkTest, LostMessageIsRecoveredByRepAfterTheReplyTimeout) {
  DdcmpLinkConfig cfg;
  cfg.reply_timeout_ms = 100;
  Pair p(cfg);
  p.a.Start(0, &p.a_out);
  p.Exchange();
  ASSERT_TRUE(p.a.SendData(std::vector<std::uint8_t>{1}, 0, &p.a_out));
  p.a_out.clear();  // lost on the line
  ASSERT_TRUE(p.a.SendData(std::vector<std::uint8_t>{2}, 0, &p.a_out));
  p.Exchange(1);
  EXPECT_EQ(p.b.counters().out_of_sequence, 1u);
  EXPECT_TRUE(p.b_got.empty());
  p.a.Poll(50 * kNsPerMs, &p.a_out);
  EXPECT_TRUE(p.a_out.empty());
  p.a.Poll(100 * kNsPerMs, &p.a_out);  // REP NUM 2; b answers NAK reason 3 RESP 0; a retransmits 1, 2
  EXPECT_EQ(p.a.counters().timeouts, 1u);
  p.Exchange(3);
  ASSERT_EQ(p.b_got.size(), 2u);
  EXPECT_EQ(p.b_got[0], std::vector<std::uint8_t>{1});
  EXPECT_EQ(p.b_got[1], std::vector<std::uint8_t>{2});
}

TEST(DdcmpLinkTest, TooManyTimeoutsFailTheLink) {
  DdcmpLinkConfig cfg;
  cfg.reply_timeout_ms = 10;
  cfg.max_failures = 3;
  Pair p(cfg);
  p.a.Start(0, &p.a_out);
  p.Exchange();
  ASSERT_TRUE(p.a.SendData(std::vector<std::uint8_t>{1}, 0, &p.a_out));
  for (int i = 1; i <= 3; ++i) {
    p.a_out.clear();
    p.a.Poll(i * 10 * kNsPerMs, &p.a_out);
  }
  EXPECT_EQ(p.a.state(), DdcmpState::kFailed);
}

TEST(DdcmpLinkTest, SendingBeforeStartUpIsUnavailable) {
  DdcmpLink l;
  std::vector<std::uint8_t> out;
  Status s = l.SendData(std::vector<std::uint8_t>{1}, 0, &out);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, ErrorCode::kUnavailable);
}

TEST(DdcmpLinkTest, PeerRestartIsAnsweredWithStackAndResetsNumbers) {
  Pair p;
  p.a.Start(0, &p.a_out);
  p.Exchange();
  ASSERT_TRUE(p.a.SendData(std::vector<std::uint8_t>{1}, 0, &p.a_out));
  p.Exchange();
  EXPECT_EQ(p.b.last_received(), 1);
  p.a.Start(0, &p.a_out);  // a restarts
  p.Exchange();
  EXPECT_TRUE(p.a.running());
  EXPECT_TRUE(p.b.running());
  EXPECT_EQ(p.b.last_received(), 0);
  EXPECT_EQ(p.b.counters().restarts, 1u);
}

TEST(DdcmpLinkTest, StrtIsRepeatedUntilAnswered) {
  DdcmpLink l;
  std::vector<std::uint8_t> out;
  l.Start(0, &out);
  out.clear();
  l.Poll(100 * kNsPerMs, &out);
  EXPECT_TRUE(out.empty());
  l.Poll(200 * kNsPerMs, &out);
  EXPECT_EQ(out.size(), 8u);
  EXPECT_EQ(out[1], static_cast<std::uint8_t>(ControlType::kStrt));
}

}  // namespace
}  // namespace hpt::puma_alter
