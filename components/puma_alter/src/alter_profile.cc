#include "hpt/puma_alter/alter_profile.h"

#include "hpt/puma_alter/serial_port.h"

namespace hpt::puma_alter {

Status AlterProfileConfig::Validate() const {
  ConfigProblems p;
  p.Check(cycle_ms > 0, "cycle_ms", ValueToString(cycle_ms) + " must be > 0");
  p.Check(correction_deadline_ms > 0, "correction_deadline_ms", ValueToString(correction_deadline_ms) + " must be > 0");
  p.Check(max_translation_mm_s > 0, "max_translation_mm_s", ValueToString(max_translation_mm_s) + " must be > 0");
  p.Check(max_rotation_deg_s > 0, "max_rotation_deg_s", ValueToString(max_rotation_deg_s) + " must be > 0");
  p.Check(max_consecutive_misses >= 1, "max_consecutive_misses", ValueToString(max_consecutive_misses) + " must be >= 1");
  p.Check(static_cast<bool>(CheckBaudRate(baud_bps)), "baud_bps", ValueToString(baud_bps) + " is not 19200 or 38400");
  return p.ToStatus("ALTER profile");
}

}  // namespace hpt::puma_alter
