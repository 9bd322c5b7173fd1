#include "hpt/puma_alter/ddcmp.h"

#include <cstdio>
#include <sstream>

namespace hpt::puma_alter {
namespace {

// Table for CRC-16/ARC, built once: entry i is the CRC register after shifting byte i through
// eight LSB-first steps of the reflected polynomial 0xA001.
struct CrcTable {
  std::uint16_t v[256];
  CrcTable() {
    for (int i = 0; i < 256; ++i) {
      auto c = static_cast<std::uint16_t>(i);
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? static_cast<std::uint16_t>((c >> 1) ^ 0xA001u) : static_cast<std::uint16_t>(c >> 1);
      v[i] = c;
    }
  }
};
const CrcTable kCrcTable;

bool KnownControlType(std::uint8_t t) { return t == 1 || t == 2 || t == 3 || t == 6 || t == 7; }

std::string Hex(std::uint8_t b) {
  char buf[8];
  std::snprintf(buf, sizeof(buf), "0x%02X", b);
  return buf;
}

void PutCrc(std::uint16_t crc, std::vector<std::uint8_t>* out) {
  out->push_back(static_cast<std::uint8_t>(crc & 0xFFu));
  out->push_back(static_cast<std::uint8_t>(crc >> 8));
}

ControlMessage ControlFromHeader(std::span<const std::uint8_t> h) {
  ControlMessage m;
  m.type = static_cast<ControlType>(h[1]);
  m.subtype = static_cast<std::uint8_t>(h[2] & 0x3Fu);
  m.flags = static_cast<std::uint8_t>(h[2] & 0xC0u);
  m.resp = h[3];
  m.num = h[4];
  m.addr = h[5];
  return m;
}

}  // namespace

std::uint16_t Crc16Arc(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes) crc = static_cast<std::uint16_t>((crc >> 8) ^ kCrcTable.v[(crc ^ b) & 0xFFu]);
  return crc;
}

const char* ToString(ControlType type) {
  switch (type) {
    case ControlType::kAck: return "ACK";
    case ControlType::kNak: return "NAK";
    case ControlType::kRep: return "REP";
    case ControlType::kStrt: return "STRT";
    case ControlType::kStack: return "STACK";
  }
  return "unknown control type";
}

const char* ToString(NakReason reason) {
  switch (reason) {
    case NakReason::kHeaderCrc: return "header CRC";
    case NakReason::kDataCrc: return "data CRC";
    case NakReason::kRepResponse: return "REP response";
    case NakReason::kNoBuffer: return "no buffer";
    case NakReason::kReceiverOverrun: return "receiver overrun";
    case NakReason::kMessageTooLong: return "message too long";
    case NakReason::kHeaderFormat: return "header format";
  }
  return "unknown reason";
}

ControlMessage MakeStrt() { return ControlMessage{ControlType::kStrt, 0, kDdcmpQsync, 0, 0, 1}; }
ControlMessage MakeStack() { return ControlMessage{ControlType::kStack, 0, kDdcmpQsync, 0, 0, 1}; }
ControlMessage MakeAck(std::uint8_t resp) { return ControlMessage{ControlType::kAck, 0, kDdcmpQsync, resp, 0, 1}; }
ControlMessage MakeNak(NakReason reason, std::uint8_t resp) {
  return ControlMessage{ControlType::kNak, static_cast<std::uint8_t>(reason), kDdcmpQsync, resp, 0, 1};
}
ControlMessage MakeRep(std::uint8_t num) { return ControlMessage{ControlType::kRep, 0, kDdcmpQsync, 0, num, 1}; }

std::array<std::uint8_t, 8> EncodeControl(const ControlMessage& m) {
  std::array<std::uint8_t, 8> b{kDdcmpEnq,
                                static_cast<std::uint8_t>(m.type),
                                static_cast<std::uint8_t>((m.subtype & 0x3Fu) | (m.flags & 0xC0u)),
                                m.resp,
                                m.num,
                                m.addr,
                                0,
                                0};
  const std::uint16_t crc = Crc16Arc(std::span<const std::uint8_t>(b.data(), 6));
  b[6] = static_cast<std::uint8_t>(crc & 0xFFu);
  b[7] = static_cast<std::uint8_t>(crc >> 8);
  return b;
}

Status EncodeDataTo(const DataMessage& m, std::vector<std::uint8_t>* out) {
  if (m.data.size() > kDdcmpMaxCount) {
    return MakeError(ErrorCode::kInvalidArgument, "DDCMP data message of " + std::to_string(m.data.size()) +
                                                      " bytes exceeds the 14-bit COUNT (max 16383)");
  }
  const std::size_t start = out->size();
  const auto count = static_cast<std::uint16_t>(m.data.size());
  out->push_back(kDdcmpSoh);
  out->push_back(static_cast<std::uint8_t>(count & 0xFFu));
  out->push_back(static_cast<std::uint8_t>(((count >> 8) & 0x3Fu) | (m.flags & 0xC0u)));
  out->push_back(m.resp);
  out->push_back(m.num);
  out->push_back(m.addr);
  PutCrc(Crc16Arc(std::span<const std::uint8_t>(out->data() + start, 6)), out);
  out->insert(out->end(), m.data.begin(), m.data.end());
  PutCrc(Crc16Arc(m.data), out);
  return Ok();
}

std::vector<std::uint8_t> Encode(const DdcmpMessage& m) {
  std::vector<std::uint8_t> out;
  if (const auto* d = std::get_if<DataMessage>(&m)) {
    Status s = EncodeDataTo(*d, &out);
    HPT_DEMAND(s.has_value(), "DDCMP payload too long for Encode()");
  } else {
    const auto b = EncodeControl(std::get<ControlMessage>(m));
    out.assign(b.begin(), b.end());
  }
  return out;
}

Expected<DdcmpMessage> DecodeFrame(std::span<const std::uint8_t> f) {
  if (f.size() < kDdcmpHeaderBytes) {
    return MakeError(ErrorCode::kProtocolError, "DDCMP frame of " + std::to_string(f.size()) + " bytes is shorter than the 8-byte header");
  }
  if (f[0] != kDdcmpSoh && f[0] != kDdcmpEnq) {
    return MakeError(ErrorCode::kProtocolError, "DDCMP frame: byte 0 is " + Hex(f[0]) + ", not SOH 0x81 or ENQ 0x05");
  }
  if (Crc16Arc(f.first(8)) != 0) {
    return MakeError(ErrorCode::kProtocolError, "DDCMP frame: header CRC at bytes 6-7 (" + Hex(f[6]) + " " + Hex(f[7]) + ") does not match");
  }
  if (f[0] == kDdcmpEnq) {
    if (!KnownControlType(f[1])) {
      return MakeError(ErrorCode::kProtocolError, "DDCMP control message: byte 1 (type) is " + Hex(f[1]) + ", not 1, 2, 3, 6 or 7");
    }
    if (f.size() != kDdcmpHeaderBytes) {
      return MakeError(ErrorCode::kProtocolError, "DDCMP control message: " + std::to_string(f.size()) + " bytes, expected 8");
    }
    return DdcmpMessage(ControlFromHeader(f));
  }
  const std::size_t count = f[1] | (static_cast<std::size_t>(f[2] & 0x3Fu) << 8);
  if (f.size() != kDdcmpHeaderBytes + count + 2) {
    return MakeError(ErrorCode::kProtocolError, "DDCMP data message: COUNT " + std::to_string(count) + " needs " +
                                                    std::to_string(kDdcmpHeaderBytes + count + 2) + " bytes, frame has " +
                                                    std::to_string(f.size()));
  }
  if (Crc16Arc(f.subspan(8)) != 0) {
    return MakeError(ErrorCode::kProtocolError, "DDCMP data message NUM " + std::to_string(f[4]) + ": data CRC at bytes " +
                                                    std::to_string(8 + count) + "-" + std::to_string(9 + count) + " does not match");
  }
  DataMessage m;
  m.flags = static_cast<std::uint8_t>(f[2] & 0xC0u);
  m.resp = f[3];
  m.num = f[4];
  m.addr = f[5];
  m.data.assign(f.begin() + 8, f.begin() + static_cast<std::ptrdiff_t>(8 + count));
  return DdcmpMessage(std::move(m));
}

bool DecodeEvent::NakReasonFor(NakReason* reason) const {
  switch (kind) {
    case DecodeEventKind::kMessage: return false;
    case DecodeEventKind::kHeaderCrcError: *reason = NakReason::kHeaderCrc; return true;
    case DecodeEventKind::kHeaderFormat: *reason = NakReason::kHeaderFormat; return true;
    case DecodeEventKind::kTooLong: *reason = NakReason::kMessageTooLong; return true;
    case DecodeEventKind::kDataCrcError: *reason = NakReason::kDataCrc; return true;
  }
  return false;
}

std::string DecodeEvent::ToString() const {
  std::ostringstream os;
  os << "at byte " << offset << ": ";
  switch (kind) {
    case DecodeEventKind::kMessage:
      if (const auto* d = std::get_if<DataMessage>(&message)) {
        os << "data NUM " << int(d->num) << " RESP " << int(d->resp) << " " << d->data.size() << " bytes";
      } else {
        const auto& c = std::get<ControlMessage>(message);
        os << hpt::puma_alter::ToString(c.type) << " RESP " << int(c.resp) << " NUM " << int(c.num);
      }
      break;
    case DecodeEventKind::kHeaderCrcError: os << "header CRC error"; break;
    case DecodeEventKind::kHeaderFormat: os << "header format error"; break;
    case DecodeEventKind::kTooLong: os << "message NUM " << int(num) << " too long"; break;
    case DecodeEventKind::kDataCrcError: os << "data CRC error in NUM " << int(num); break;
  }
  return os.str();
}

void DdcmpStreamDecoder::Reset() {
  state_ = State::kHunt;
  frame_.clear();
  need_ = 0;
}

void DdcmpStreamDecoder::Feed(std::span<const std::uint8_t> bytes, std::vector<DecodeEvent>* events) {
  for (std::uint8_t b : bytes) Push(b, events);
}

void DdcmpStreamDecoder::Push(std::uint8_t b, std::vector<DecodeEvent>* events) {
  const std::uint64_t at = offset_++;
  switch (state_) {
    case State::kHunt:
      if (b == kDdcmpSoh || b == kDdcmpEnq) {
        frame_.clear();
        frame_.push_back(b);
        frame_offset_ = at;
        state_ = State::kHeader;
      } else if (b == kDdcmpFill) {
        ++fill_bytes_;
      } else {
        ++garbage_bytes_;
      }
      return;
    case State::kHeader:
      frame_.push_back(b);
      if (frame_.size() == kDdcmpHeaderBytes) HandleHeader(events);
      return;
    case State::kData:
      frame_.push_back(b);
      if (--need_ == 0) {
        DecodeEvent e;
        e.offset = frame_offset_;
        e.end_offset = offset_;
        auto m = DecodeFrame(frame_);
        if (m) {
          e.message = std::move(*m);
        } else {
          e.kind = DecodeEventKind::kDataCrcError;
          e.num = frame_[4];
        }
        events->push_back(std::move(e));
        frame_.clear();
        state_ = State::kHunt;
      }
      return;
    case State::kSkip:
      if (--need_ == 0) state_ = State::kHunt;
      return;
  }
}

void DdcmpStreamDecoder::HandleHeader(std::vector<DecodeEvent>* events) {
  DecodeEvent e;
  e.offset = frame_offset_;
  e.end_offset = offset_;
  if (Crc16Arc(frame_) != 0) {
    e.kind = DecodeEventKind::kHeaderCrcError;
    events->push_back(e);
    Resync(events);
    return;
  }
  if (frame_[0] == kDdcmpEnq) {
    if (!KnownControlType(frame_[1])) {
      e.kind = DecodeEventKind::kHeaderFormat;
      events->push_back(e);
    } else {
      e.message = ControlFromHeader(frame_);
      events->push_back(e);
    }
    frame_.clear();
    state_ = State::kHunt;
    return;
  }
  const std::size_t count = frame_[1] | (static_cast<std::size_t>(frame_[2] & 0x3Fu) << 8);
  if (count > max_data_bytes_) {
    e.kind = DecodeEventKind::kTooLong;
    e.num = frame_[4];
    events->push_back(e);
    need_ = count + 2;
    state_ = State::kSkip;
    frame_.clear();
    return;
  }
  need_ = count + 2;
  state_ = State::kData;
}

void DdcmpStreamDecoder::Resync(std::vector<DecodeEvent>* events) {
  // The header failed its CRC, so its start byte was not a frame start (or the header was hit by
  // noise): rescan the seven bytes after it as if they had just arrived.
  std::vector<std::uint8_t> rest(frame_.begin() + 1, frame_.end());
  const std::uint64_t resume = frame_offset_ + 1;
  const std::uint64_t saved_offset = offset_;
  frame_.clear();
  state_ = State::kHunt;
  offset_ = resume;
  for (std::uint8_t b : rest) Push(b, events);
  HPT_DEMAND(offset_ == saved_offset, "DDCMP resync lost its byte offset");
}

}  // namespace hpt::puma_alter
