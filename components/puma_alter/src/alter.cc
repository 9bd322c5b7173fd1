#include "hpt/puma_alter/alter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hpt::puma_alter {
namespace {

constexpr std::uint16_t kModeTool = 1u << 0;
constexpr std::uint16_t kModeCumulative = 1u << 1;
constexpr std::uint16_t kModeEnter = 1u << 14;
constexpr std::uint16_t kModeLeave = 1u << 15;
constexpr std::uint16_t kModeKnown = kModeTool | kModeCumulative | kModeEnter | kModeLeave;

void PutU16(std::uint16_t v, std::vector<std::uint8_t>* out) {
  out->push_back(static_cast<std::uint8_t>(v & 0xFFu));
  out->push_back(static_cast<std::uint8_t>(v >> 8));
}

// Rounds value / unit to the nearest int32, saturating.
void PutScaled(double value, double unit, std::vector<std::uint8_t>* out) {
  double q = std::round(value / unit);
  if (!(q == q)) q = 0.0;  // NaN sends zero (the last line of defence: commands are checked first)
  q = std::clamp(q, static_cast<double>(std::numeric_limits<std::int32_t>::min()),
                 static_cast<double>(std::numeric_limits<std::int32_t>::max()));
  const auto u = static_cast<std::uint32_t>(static_cast<std::int32_t>(q));
  for (int k = 0; k < 4; ++k) out->push_back(static_cast<std::uint8_t>((u >> (8 * k)) & 0xFFu));
}

std::uint16_t GetU16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}

double GetScaled(std::span<const std::uint8_t> b, std::size_t at, double unit) {
  std::uint32_t u = 0;
  for (std::size_t k = 0; k < 4; ++k) u |= static_cast<std::uint32_t>(b[at + k]) << (8 * k);
  return static_cast<double>(static_cast<std::int32_t>(u)) * unit;
}

constexpr double kMdeg = 0.001;
constexpr double kCmm = 0.01;

}  // namespace

std::uint16_t AlterStatusFlags::Pack() const {
  return static_cast<std::uint16_t>((in_alter ? 1u : 0u) | (arm_power ? 2u : 0u) | (error ? 4u : 0u) |
                                    (limit_hit ? 8u : 0u) | (static_cast<unsigned>(missed) << 8));
}

AlterStatusFlags AlterStatusFlags::Unpack(std::uint16_t w) {
  AlterStatusFlags f;
  f.in_alter = (w & 1u) != 0;
  f.arm_power = (w & 2u) != 0;
  f.error = (w & 4u) != 0;
  f.limit_hit = (w & 8u) != 0;
  f.missed = static_cast<std::uint8_t>(w >> 8);
  return f;
}

std::uint16_t AlterCorrection::ModeWord() const {
  return static_cast<std::uint16_t>((tool_frame ? kModeTool : 0u) | (cumulative ? kModeCumulative : 0u) |
                                    (enter ? kModeEnter : 0u) | (leave ? kModeLeave : 0u));
}

void EncodeStatus(const AlterStatus& s, std::vector<std::uint8_t>* out) {
  PutU16(s.cycle, out);
  PutU16(s.flags.Pack(), out);
  for (double j : s.joints_deg) PutScaled(j, kMdeg, out);
  PutScaled(s.w_f.x_mm, kCmm, out);
  PutScaled(s.w_f.y_mm, kCmm, out);
  PutScaled(s.w_f.z_mm, kCmm, out);
  PutScaled(s.w_f.yaw_deg, kMdeg, out);
  PutScaled(s.w_f.pitch_deg, kMdeg, out);
  PutScaled(s.w_f.roll_deg, kMdeg, out);
}

Expected<AlterStatus> DecodeStatus(std::span<const std::uint8_t> b) {
  if (b.size() != kAlterStatusBytes) {
    return MakeError(ErrorCode::kProtocolError, "ALTER STATUS payload has " + std::to_string(b.size()) + " bytes, expected 52");
  }
  AlterStatus s;
  s.cycle = GetU16(b, 0);
  s.flags = AlterStatusFlags::Unpack(GetU16(b, 2));
  for (std::size_t i = 0; i < 6; ++i) s.joints_deg[i] = GetScaled(b, 4 + 4 * i, kMdeg);
  s.w_f.x_mm = GetScaled(b, 28, kCmm);
  s.w_f.y_mm = GetScaled(b, 32, kCmm);
  s.w_f.z_mm = GetScaled(b, 36, kCmm);
  s.w_f.yaw_deg = GetScaled(b, 40, kMdeg);
  s.w_f.pitch_deg = GetScaled(b, 44, kMdeg);
  s.w_f.roll_deg = GetScaled(b, 48, kMdeg);
  return s;
}

void EncodeCorrection(const AlterCorrection& c, std::vector<std::uint8_t>* out) {
  PutU16(c.cycle, out);
  PutU16(c.ModeWord(), out);
  for (int i = 0; i < 3; ++i) PutScaled(c.d_mm[i], kCmm, out);
  for (int i = 0; i < 3; ++i) PutScaled(c.r_deg[i], kMdeg, out);
}

Expected<AlterCorrection> DecodeCorrection(std::span<const std::uint8_t> b) {
  if (b.size() != kAlterCorrectionBytes) {
    return MakeError(ErrorCode::kProtocolError, "ALTER CORRECTION payload has " + std::to_string(b.size()) + " bytes, expected 28");
  }
  AlterCorrection c;
  c.cycle = GetU16(b, 0);
  const std::uint16_t mode = GetU16(b, 2);
  if ((mode & ~kModeKnown) != 0) {
    return MakeError(ErrorCode::kProtocolError, "ALTER CORRECTION: mode word at bytes 2-3 is " + std::to_string(mode) +
                                                    ", which sets bits outside 0, 1, 14, 15");
  }
  c.tool_frame = (mode & kModeTool) != 0;
  c.cumulative = (mode & kModeCumulative) != 0;
  c.enter = (mode & kModeEnter) != 0;
  c.leave = (mode & kModeLeave) != 0;
  for (std::size_t i = 0; i < 3; ++i) c.d_mm[static_cast<Eigen::Index>(i)] = GetScaled(b, 4 + 4 * i, kCmm);
  for (std::size_t i = 0; i < 3; ++i) c.r_deg[static_cast<Eigen::Index>(i)] = GetScaled(b, 16 + 4 * i, kMdeg);
  return c;
}

Pose CorrectionTransform(const AlterCorrection& c) {
  const Eigen::Vector3d r_rad = c.r_deg * (kPi / 180.0);
  return MakePose(RotationExp(r_rad), c.d_mm);
}

Pose ComposeCorrection(const Pose& base, const AlterCorrection& c) {
  const Pose C = CorrectionTransform(c);
  if (c.tool_frame) return base * C;
  return MakePose(C.linear() * base.linear(), base.translation() + c.d_mm);
}

AlterCorrection CorrectionBetween(const Pose& from, const Pose& to, bool tool_frame) {
  AlterCorrection c;
  c.tool_frame = tool_frame;
  if (tool_frame) {
    const Pose C = from.inverse() * to;
    c.d_mm = C.translation();
    c.r_deg = RotationLog(C.linear()) * (180.0 / kPi);
  } else {
    c.d_mm = to.translation() - from.translation();
    c.r_deg = RotationLog(to.linear() * from.linear().transpose()) * (180.0 / kPi);
  }
  return c;
}

bool ClampCorrection(AlterCorrection* c, double max_mm, double max_deg) {
  // A NaN norm compares false with everything, so the scaling below would never apply to it.
  if (!c->d_mm.allFinite() || !c->r_deg.allFinite()) {
    c->d_mm.setZero();
    c->r_deg.setZero();
    return true;
  }
  const double t = c->d_mm.norm(), r = c->r_deg.norm();
  double f = 1.0;
  if (t > max_mm) f = std::min(f, max_mm / t);
  if (r > max_deg) f = std::min(f, max_deg / r);
  if (f >= 1.0) return false;
  c->d_mm *= f;
  c->r_deg *= f;
  return true;
}

AlterCorrection QuantizeCorrection(const AlterCorrection& c) {
  std::vector<std::uint8_t> b;
  EncodeCorrection(c, &b);
  return *DecodeCorrection(b);
}

}  // namespace hpt::puma_alter
