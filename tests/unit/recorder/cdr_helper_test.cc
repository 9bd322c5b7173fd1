#include "hpt/recorder_testing/cdr.h"

#include <gtest/gtest.h>

#include "hpt/msg/system.h"
#include "hpt/msg/vision.h"

namespace hpt::recorder_testing {
namespace {

TEST(CdrHelperTest, PayloadStartsWithTheLittleEndianEncapsulationHeader) {
  msg::TobState t;
  t.status(msg::kTobFull);
  const auto bytes = SerializeCdr(t);
  ASSERT_GE(bytes.size(), 4u);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);  // CDR_LE
  EXPECT_EQ(bytes[2], 0x00);
  EXPECT_EQ(bytes[3], 0x00);
}

TEST(CdrHelperTest, FieldsSitAtTheirXcdr1AlignedOffsets) {
  // Header: int64 stamp_ns at 0, uint64 seq at 8, uint32 source_id at 16, frame_id at 20; then
  // TobState.status at 24 (offsets after the 4-byte encapsulation header).
  msg::TobState t;
  t.header().stamp_ns(0x0102030405060708);
  t.header().source_id(0xA1B2C3D4u);
  t.status(msg::kTobLost);
  const auto b = SerializeCdr(t);
  EXPECT_EQ(b[4 + 0], 0x08);
  EXPECT_EQ(b[4 + 7], 0x01);
  EXPECT_EQ(b[4 + 16], 0xD4);
  EXPECT_EQ(b[4 + 24], msg::kTobLost);
}

TEST(CdrHelperTest, VgaImagePayloadIsTheFramePlusItsFixedFields) {
  msg::ComplexImageVga img;
  // 4 encapsulation + 24 header + 4 x uint32 + 307200 octets.
  EXPECT_EQ(SerializeCdr(img).size(), 4u + 24u + 16u + 307200u);
}

TEST(CdrHelperTest, SerializeThenDeserializeRoundTrips) {
  msg::RecorderCommand c;
  c.command(msg::kRecorderSplit);
  c.argument("next.mcap");
  c.header().seq(42);
  msg::RecorderCommand back;
  ASSERT_TRUE(DeserializeCdr(SerializeCdr(c), &back));
  EXPECT_EQ(back.command(), msg::kRecorderSplit);
  EXPECT_EQ(back.argument().to_string(), "next.mcap");
  EXPECT_EQ(back.header().seq(), 42u);
}

}  // namespace
}  // namespace hpt::recorder_testing
