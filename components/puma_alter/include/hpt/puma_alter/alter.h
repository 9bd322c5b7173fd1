#pragma once
/// @file
/// The ALTER payloads of this project's profile (`docs/alter-link.md` section 2; an
/// assumption, not the VAL II layout, which is not public) and the composition of a correction
/// with the current location. All fields little endian.
///
/// STATUS (52 bytes): cycle (uint16), flags (uint16), J1..J6 (6 x int32, 0.001 deg),
///   x, y, z of X_W_F (3 x int32, 0.01 mm), yaw, pitch, roll of X_W_F (3 x int32, 0.001 deg;
///   R = Rz(yaw) Ry(pitch) Rx(roll)).
///   Flags: bit 0 in ALTER, bit 1 arm power, bit 2 error, bit 3 limit hit (this cycle's
///   correction was clamped or refused), bits 4-7 zero, bits 8-15 consecutive missed corrections
///   (saturating at 255). The bit positions are the project's choice.
/// CORRECTION (28 bytes): echoed cycle (uint16), mode (uint16), dx, dy, dz (3 x int32, 0.01 mm),
///   drx, dry, drz (3 x int32, 0.001 deg): the rotation vector (axis times angle) of the
///   correction's rotation, R_c = exp([dr]x).
///   Mode: bit 0 world (0) / tool (1), bit 1 incremental (0) / cumulative (1), and two bits this
///   project adds to the profile: bit 14 ENTER (enter ALTER now: the stand-in for the VAL program's
///   ALTER instruction and the operator's acknowledgement of a previous hold), bit 15 LEAVE (leave
///   ALTER after this correction). Other bits must be zero.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"

namespace hpt::puma_alter {

constexpr std::size_t kAlterStatusBytes = 52;      ///< STATUS payload size
constexpr std::size_t kAlterCorrectionBytes = 28;  ///< CORRECTION payload size

/// The STATUS flags word, unpacked.
struct AlterStatusFlags {
  bool in_alter = false;
  bool arm_power = false;
  bool error = false;
  bool limit_hit = false;
  std::uint8_t missed = 0;  ///< consecutive missed corrections, saturating at 255
  std::uint16_t Pack() const;
  static AlterStatusFlags Unpack(std::uint16_t word);
  bool operator==(const AlterStatusFlags&) const = default;
};

/// A STATUS in physical units. Encoding rounds to the wire resolution (0.001 deg, 0.01 mm).
struct AlterStatus {
  std::uint16_t cycle = 0;
  AlterStatusFlags flags;
  std::array<double, 6> joints_deg{};  ///< VAL joints, deg
  StateVector w_f;                     ///< X_W_F, mm and deg
};

/// A CORRECTION in physical units.
struct AlterCorrection {
  std::uint16_t cycle = 0;        ///< the STATUS cycle it answers
  bool tool_frame = false;        ///< mode bit 0: false world, true tool (flange) frame
  bool cumulative = false;        ///< mode bit 1: false incremental, true cumulative
  bool enter = false;             ///< mode bit 14
  bool leave = false;             ///< mode bit 15
  Eigen::Vector3d d_mm = Eigen::Vector3d::Zero();   ///< translation, mm
  Eigen::Vector3d r_deg = Eigen::Vector3d::Zero();  ///< rotation vector, deg
  std::uint16_t ModeWord() const;
  /// True for a zero offset (no motion).
  bool IsZero() const { return d_mm.isZero(0.0) && r_deg.isZero(0.0); }
};

/// Appends the 52 STATUS bytes. Values beyond the int32 range of their unit saturate.
void EncodeStatus(const AlterStatus& s, std::vector<std::uint8_t>* out);
/// Errors: kProtocolError when the payload is not 52 bytes (naming the size).
Expected<AlterStatus> DecodeStatus(std::span<const std::uint8_t> payload);

/// Appends the 28 CORRECTION bytes.
void EncodeCorrection(const AlterCorrection& c, std::vector<std::uint8_t>* out);
/// Errors: kProtocolError for a size other than 28 or unknown mode bits (naming the byte offset
/// and value).
Expected<AlterCorrection> DecodeCorrection(std::span<const std::uint8_t> payload);

/// The correction as a transform C: rotation exp([r]x), translation d (mm).
Pose CorrectionTransform(const AlterCorrection& c);

/// Composes a correction with a location (after the Brooks/Adept real-time path modification
/// rules of the reference): world mode rotates about the world axes through the location's
/// origin and adds d in world coordinates (R' = R_c R, p' = p + d); tool mode post-multiplies in
/// the tool frame (X' = X C). `base` is the current location for an incremental correction and the
/// nominal location (where ALTER was entered) for a cumulative one.
Pose ComposeCorrection(const Pose& base, const AlterCorrection& c);

/// The correction, in the given mode, that takes `from` to `to` exactly (inverse of
/// ComposeCorrection): world: d = p_to - p_from, r = log(R_to R_from^T); tool: C = from^-1 to.
AlterCorrection CorrectionBetween(const Pose& from, const Pose& to, bool tool_frame);

/// Scales a correction so that |d| <= max_mm and |r| <= max_deg (one factor for both, so the
/// direction of the screw is kept). A correction with a NaN or infinite component becomes zero
/// (no motion: no direction is left to keep), so nothing non-finite reaches the line from here.
/// Returns true when it had to scale or zero it.
bool ClampCorrection(AlterCorrection* c, double max_mm, double max_deg);

/// Rounds a correction to the wire resolution (what the other end will see).
AlterCorrection QuantizeCorrection(const AlterCorrection& c);

}  // namespace hpt::puma_alter
