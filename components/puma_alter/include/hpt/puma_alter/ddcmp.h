#pragma once
/// @file
/// DDCMP framing (`docs/alter-link.md` section 1: DEC's Digital Data Communications Message
/// Protocol as Adept V+ runs it on a serial line). Pure functions on bytes and an incremental
/// stream decoder; the link state machine is in ddcmp_link.h.
///
/// Wire layout (all multi-byte fields low byte first):
///  - data message: 0x81 (SOH), COUNT low 8 bits, COUNT high 6 bits | flags (0x40 QSYNC,
///    0x80 SELECT), RESP, NUM, ADDR, header CRC (2), then COUNT data bytes, then data CRC (2);
///  - control message, 8 bytes: 0x05 (ENQ), TYPE, SUBTYPE (low 6 bits) | flags, RESP, NUM, ADDR,
///    CRC (2). Types ACK 1, NAK 2 (reason in SUBTYPE), REP 3, STRT 6, STACK 7;
///  - between frames the sender may put fill bytes 0xFF.
/// CRC-16/ARC: polynomial x^16 + x^15 + x^2 + 1 reflected (0xA001), initial 0, LSB first, no final
/// xor, sent low byte first; a block followed by its CRC checks to 0.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::puma_alter {

constexpr std::uint8_t kDdcmpSoh = 0x81;     ///< first byte of a data message
constexpr std::uint8_t kDdcmpEnq = 0x05;     ///< first byte of a control message
constexpr std::uint8_t kDdcmpFill = 0xFF;    ///< idle fill between frames
constexpr std::uint8_t kDdcmpQsync = 0x40;   ///< flag: a sync sequence follows (kept, unused on async lines)
constexpr std::uint8_t kDdcmpSelect = 0x80;  ///< flag: the sender gives up the line (half duplex)
constexpr std::size_t kDdcmpHeaderBytes = 8;  ///< header including its CRC
constexpr std::size_t kDdcmpMaxCount = 0x3FFF; ///< largest COUNT the 14-bit field holds

/// CRC-16/ARC of `bytes`, continuing from `crc` (0 to start).
std::uint16_t Crc16Arc(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0);

/// Control message types.
enum class ControlType : std::uint8_t { kAck = 1, kNak = 2, kRep = 3, kStrt = 6, kStack = 7 };

/// NAK reasons (the low 6 bits of byte 2 of a NAK).
enum class NakReason : std::uint8_t {
  kHeaderCrc = 1,
  kDataCrc = 2,
  kRepResponse = 3,
  kNoBuffer = 8,
  kReceiverOverrun = 9,
  kMessageTooLong = 16,
  kHeaderFormat = 17,
};

/// "ACK", "NAK", ...
const char* ToString(ControlType type);
/// "header CRC", "data CRC", ...
const char* ToString(NakReason reason);

/// A data message; `data` is the payload (at most kDdcmpMaxCount bytes).
struct DataMessage {
  std::uint8_t flags = kDdcmpQsync | kDdcmpSelect;  ///< bits 6-7 of byte 2
  std::uint8_t resp = 0;   ///< last good message number received by the sender
  std::uint8_t num = 0;    ///< this message's number, mod 256
  std::uint8_t addr = 1;   ///< station address, 1 on a point-to-point link
  std::vector<std::uint8_t> data;
  bool operator==(const DataMessage&) const = default;
};

/// A control message.
struct ControlMessage {
  ControlType type = ControlType::kAck;
  std::uint8_t subtype = 0;  ///< low 6 bits of byte 2 (the NAK reason)
  std::uint8_t flags = kDdcmpQsync;  ///< bits 6-7 of byte 2
  std::uint8_t resp = 0;     ///< ACK/NAK: last good message received
  std::uint8_t num = 0;      ///< REP: number of the last message sent
  std::uint8_t addr = 1;
  bool operator==(const ControlMessage&) const = default;
};

/// Either kind of message.
using DdcmpMessage = std::variant<DataMessage, ControlMessage>;

/// STRT as the reference writes it: 05 06 40 00 00 01 + CRC.
ControlMessage MakeStrt();
/// STACK: 05 07 40 00 00 01 + CRC.
ControlMessage MakeStack();
/// ACK of every message up to `resp`.
ControlMessage MakeAck(std::uint8_t resp);
/// NAK with a reason; `resp` is the last good message received.
ControlMessage MakeNak(NakReason reason, std::uint8_t resp);
/// REP asking whether message `num` (the last one sent) arrived.
ControlMessage MakeRep(std::uint8_t num);

/// The 8 bytes of a control message (CRC appended).
std::array<std::uint8_t, 8> EncodeControl(const ControlMessage& m);

/// Appends the bytes of a data message to `out`. Errors: kInvalidArgument when the payload is
/// longer than kDdcmpMaxCount (naming the size).
Status EncodeDataTo(const DataMessage& m, std::vector<std::uint8_t>* out);

/// The bytes of either message (a payload too long for COUNT is a bug here: use EncodeDataTo).
std::vector<std::uint8_t> Encode(const DdcmpMessage& m);

/// Decodes exactly one frame occupying all of `frame`. Errors: kProtocolError naming the byte
/// offset and value (bad start byte, header CRC, unknown control type, length, data CRC).
Expected<DdcmpMessage> DecodeFrame(std::span<const std::uint8_t> frame);

/// What the stream decoder found.
enum class DecodeEventKind {
  kMessage,        ///< a complete, CRC-correct message
  kHeaderCrcError, ///< header CRC wrong: NAK reason 1; the decoder resynchronises after the SOH/ENQ
  kHeaderFormat,   ///< an ENQ header with good CRC but an unknown type: NAK reason 17
  kTooLong,        ///< COUNT above the configured maximum: NAK reason 16, the data is skipped
  kDataCrcError,   ///< data CRC wrong: NAK reason 2 (`num` tells which message)
};

/// One decoder result.
struct DecodeEvent {
  DecodeEventKind kind = DecodeEventKind::kMessage;
  DdcmpMessage message;          ///< valid for kMessage
  std::uint8_t num = 0;          ///< for kDataCrcError / kTooLong: the header's NUM
  std::uint64_t offset = 0;      ///< stream offset of the frame's first byte
  std::uint64_t end_offset = 0;  ///< stream offset one past the frame's last byte
  /// The NAK reason the receiver should send for this event (kMessage: none, returns false).
  bool NakReasonFor(NakReason* reason) const;
  std::string ToString() const;
};

/// Incremental decoder of a DDCMP byte stream: frames split across reads, fill bytes and garbage
/// between frames, resynchronisation after a bad header CRC (the scan restarts at the byte after
/// the rejected start byte, so a frame hidden in the rejected header is still found).
/// Never throws, never allocates more than one frame; suitable for untrusted bytes.
class DdcmpStreamDecoder {
 public:
  /// `max_data_bytes`: longest payload accepted (V+ default 512).
  explicit DdcmpStreamDecoder(std::size_t max_data_bytes = 512) : max_data_bytes_(max_data_bytes) {}

  /// Consumes `bytes` and appends what completed to `events` (which is not cleared).
  void Feed(std::span<const std::uint8_t> bytes, std::vector<DecodeEvent>* events);
  /// Consumes one byte.
  void Push(std::uint8_t byte, std::vector<DecodeEvent>* events);

  /// Drops any partial frame (after a line reset).
  void Reset();

  std::uint64_t fill_bytes() const { return fill_bytes_; }      ///< 0xFF between frames
  std::uint64_t garbage_bytes() const { return garbage_bytes_; } ///< other bytes between frames
  std::uint64_t bytes_consumed() const { return offset_; }

 private:
  enum class State { kHunt, kHeader, kData, kSkip };
  void HandleHeader(std::vector<DecodeEvent>* events);
  void Resync(std::vector<DecodeEvent>* events);

  std::size_t max_data_bytes_;
  State state_ = State::kHunt;
  std::vector<std::uint8_t> frame_;
  std::size_t need_ = 0;   // bytes still wanted in kData / kSkip
  std::uint64_t frame_offset_ = 0;
  std::uint64_t offset_ = 0;
  std::uint64_t fill_bytes_ = 0;
  std::uint64_t garbage_bytes_ = 0;
  std::uint8_t skip_num_ = 0;
};

}  // namespace hpt::puma_alter
