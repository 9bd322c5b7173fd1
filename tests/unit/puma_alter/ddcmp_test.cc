#include "hpt/puma_alter/ddcmp.h"

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "hpt/testing/env.h"

namespace hpt::puma_alter {
namespace {

// CRC-16/ARC the slow way, one bit at a time, as the reference states it: reflected polynomial
// 0xA001, initial 0, least significant bit first.
std::uint16_t CrcByHand(const std::vector<std::uint8_t>& bytes) {
  std::uint16_t crc = 0;
  for (std::uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc & 1) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001) : static_cast<std::uint16_t>(crc >> 1);
  }
  return crc;
}

TEST(DdcmpCrcTest, CheckValueOf123456789IsBB3D) {
  const std::string s = "123456789";
  const std::vector<std::uint8_t> b(s.begin(), s.end());
  EXPECT_EQ(CrcByHand(b), 0xBB3D);
  EXPECT_EQ(Crc16Arc(b), 0xBB3D);
}

TEST(DdcmpCrcTest, StrtExampleOfTheReferenceHasCrc555C) {
  const std::vector<std::uint8_t> strt{0x05, 0x06, 0x40, 0x00, 0x00, 0x01};
  EXPECT_EQ(CrcByHand(strt), 0x555C);
  EXPECT_EQ(Crc16Arc(strt), 0x555C);
  const auto wire = EncodeControl(MakeStrt());
  EXPECT_EQ(std::vector<std::uint8_t>(wire.begin(), wire.end()),
            (std::vector<std::uint8_t>{0x05, 0x06, 0x40, 0x00, 0x00, 0x01, 0x5C, 0x55}));
}

TEST(DdcmpCrcTest, BlockFollowedByItsCrcChecksToZero) {
  std::mt19937 rng(3);
  for (int n = 0; n < 100; ++n) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(rng() % 64));
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    const std::uint16_t c = Crc16Arc(b);
    EXPECT_EQ(c, CrcByHand(b));
    b.push_back(static_cast<std::uint8_t>(c & 0xFF));
    b.push_back(static_cast<std::uint8_t>(c >> 8));
    EXPECT_EQ(Crc16Arc(b), 0);
  }
}

TEST(DdcmpCodecTest, DataMessageRoundTrips) {
  DataMessage m;
  m.resp = 7;
  m.num = 8;
  m.data = {1, 2, 3, 0x81, 0x05, 0xFF};
  const auto bytes = Encode(m);
  ASSERT_EQ(bytes.size(), 8u + 6u + 2u);
  EXPECT_EQ(bytes[0], kDdcmpSoh);
  EXPECT_EQ(bytes[1], 6);
  EXPECT_EQ(bytes[2], 0xC0);
  auto back = DecodeFrame(bytes);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(std::get<DataMessage>(*back), m);
}

TEST(DdcmpCodecTest, CountUsesFourteenBitsAndTooLongIsRefused) {
  DataMessage m;
  m.data.assign(300, 0xAB);
  const auto bytes = Encode(m);
  EXPECT_EQ(bytes[1], 300 & 0xFF);
  EXPECT_EQ(bytes[2] & 0x3F, 300 >> 8);
  m.data.assign(kDdcmpMaxCount + 1, 0);
  std::vector<std::uint8_t> out;
  Status s = EncodeDataTo(m, &out);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("16384"), std::string::npos);
}

TEST(DdcmpCodecTest, ControlMessagesRoundTripWithReasons) {
  for (const ControlMessage& c : {MakeStrt(), MakeStack(), MakeAck(200), MakeNak(NakReason::kDataCrc, 9), MakeRep(77),
                                  MakeNak(NakReason::kHeaderFormat, 1)}) {
    const auto b = EncodeControl(c);
    auto back = DecodeFrame(b);
    ASSERT_TRUE(back);
    EXPECT_EQ(std::get<ControlMessage>(*back), c);
  }
  EXPECT_EQ(EncodeControl(MakeNak(NakReason::kMessageTooLong, 0))[2], 0x40 | 16);
}

TEST(DdcmpCodecTest, DecodeErrorsNameTheOffendingBytes) {
  auto b = Encode(DataMessage{.data = {1, 2, 3}});
  b[0] = 0x42;
  auto e = DecodeFrame(b);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("byte 0 is 0x42"), std::string::npos) << e.error().message;
  b = Encode(DataMessage{.data = {1, 2, 3}});
  b[9] ^= 1;
  e = DecodeFrame(b);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("data CRC at bytes 11-12"), std::string::npos) << e.error().message;
  auto c = EncodeControl(MakeAck(1));
  c[1] = 9;
  const std::uint16_t crc = Crc16Arc(std::span<const std::uint8_t>(c.data(), 6));
  c[6] = static_cast<std::uint8_t>(crc & 0xFF);
  c[7] = static_cast<std::uint8_t>(crc >> 8);
  e = DecodeFrame(c);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("type) is 0x09"), std::string::npos) << e.error().message;
}

TEST(DdcmpStreamTest, FramesSplitAtEveryByteBoundaryDecode) {
  DataMessage m{.resp = 1, .num = 2, .data = {9, 8, 7, 6, 5}};
  const auto bytes = Encode(m);
  for (std::size_t cut = 1; cut < bytes.size(); ++cut) {
    DdcmpStreamDecoder d;
    std::vector<DecodeEvent> ev;
    d.Feed(std::span(bytes).first(cut), &ev);
    EXPECT_TRUE(ev.empty());
    d.Feed(std::span(bytes).subspan(cut), &ev);
    ASSERT_EQ(ev.size(), 1u) << "cut " << cut;
    EXPECT_EQ(std::get<DataMessage>(ev[0].message), m);
  }
}

TEST(DdcmpStreamTest, TooLongMessageIsReportedAndSkipped) {
  DdcmpStreamDecoder d(16);
  DataMessage big{.num = 1, .data = std::vector<std::uint8_t>(40, 0x81)};
  auto bytes = Encode(big);
  const auto ack = EncodeControl(MakeAck(3));
  bytes.insert(bytes.end(), ack.begin(), ack.end());
  std::vector<DecodeEvent> ev;
  d.Feed(bytes, &ev);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, DecodeEventKind::kTooLong);
  NakReason r{};
  ASSERT_TRUE(ev[0].NakReasonFor(&r));
  EXPECT_EQ(r, NakReason::kMessageTooLong);
  EXPECT_EQ(std::get<ControlMessage>(ev[1].message), MakeAck(3));
}

std::string Describe(const DecodeEvent& e) {
  std::ostringstream os;
  switch (e.kind) {
    case DecodeEventKind::kMessage:
      if (const auto* d = std::get_if<DataMessage>(&e.message)) {
        char first[3];
        std::snprintf(first, sizeof(first), "%02X", d->data.empty() ? 0 : d->data[0]);
        os << "data num=" << int(d->num) << " resp=" << int(d->resp) << " len=" << d->data.size() << " first=" << first;
      } else {
        const auto& c = std::get<ControlMessage>(e.message);
        os << "control " << ToString(c.type) << " resp=" << int(c.resp) << " num=" << int(c.num);
      }
      break;
    case DecodeEventKind::kHeaderCrcError: os << "header_crc"; break;
    case DecodeEventKind::kDataCrcError: os << "data_crc num=" << int(e.num); break;
    case DecodeEventKind::kHeaderFormat: os << "header_format"; break;
    case DecodeEventKind::kTooLong: os << "too_long num=" << int(e.num); break;
  }
  return os.str();
}

std::vector<std::string> ReadLines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') out.push_back(line);
  }
  return out;
}

TEST(DdcmpStreamTest, RecordedSessionLogDecodesToTheExpectedFramesAndErrors) {
  const auto dir = testing::SourceDir() / "tests" / "data" / "ddcmp";
  const auto reads = ReadLines(dir / "session.hex");
  const auto expected = ReadLines(dir / "session.expected");
  ASSERT_FALSE(reads.empty());
  ASSERT_EQ(expected.size(), 9u);
  DdcmpStreamDecoder d;
  std::vector<DecodeEvent> ev;
  for (const auto& line : reads) {
    std::istringstream is(line);
    std::vector<std::uint8_t> chunk;
    for (std::string h; is >> h;) chunk.push_back(static_cast<std::uint8_t>(std::stoul(h, nullptr, 16)));
    d.Feed(chunk, &ev);
  }
  std::vector<std::string> got;
  for (const auto& e : ev) got.push_back(Describe(e));
  EXPECT_EQ(got, expected);
  EXPECT_EQ(d.fill_bytes(), 6u);
  EXPECT_GE(d.garbage_bytes(), 11u);
  // The events that ask for a NAK, and with which reason.
  std::vector<NakReason> naks;
  for (const auto& e : ev) {
    NakReason r{};
    if (e.NakReasonFor(&r)) naks.push_back(r);
  }
  EXPECT_EQ(naks, (std::vector<NakReason>{NakReason::kDataCrc, NakReason::kHeaderCrc}));
}

TEST(DdcmpStreamTest, RandomNoiseBetweenFramesNeverHidesAGoodFrameForLong) {
  std::mt19937 rng(99);
  DdcmpStreamDecoder d;
  std::vector<DecodeEvent> ev;
  int sent = 0;
  for (int n = 0; n < 200; ++n) {
    std::vector<std::uint8_t> noise(static_cast<std::size_t>(rng() % 20));
    for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
    d.Feed(noise, &ev);
    // 8 fill bytes flush any header the noise started, as an idle line does.
    const std::vector<std::uint8_t> fill(8 + 300, 0xFF);
    d.Feed(fill, &ev);
    ev.clear();
    const auto bytes = Encode(DataMessage{.num = static_cast<std::uint8_t>(n), .data = {1, 2, 3}});
    d.Feed(bytes, &ev);
    for (const auto& e : ev) {
      if (e.kind == DecodeEventKind::kMessage) ++sent;
    }
  }
  EXPECT_EQ(sent, 200);
}

}  // namespace
}  // namespace hpt::puma_alter
