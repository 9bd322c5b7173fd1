// The GigE Vision source's config and its validation: built with or without Aravis.
#include <arpa/inet.h>

#include <cmath>

#include "hpt/psvs_grabber/gige_vision_source.h"

namespace hpt::psvs_grabber {

namespace {

bool IsDottedIpv4(const std::string& s) {
  in_addr a{};
  return ::inet_pton(AF_INET, s.c_str(), &a) == 1;
}

}  // namespace

std::span<const EnumName<GigeTrigger>> EnumNames(GigeTrigger) {
  static constexpr EnumName<GigeTrigger> kNames[] = {{GigeTrigger::kFreeRunning, "free_running"},
                                                     {GigeTrigger::kSoftware, "software"},
                                                     {GigeTrigger::kLine, "line"}};
  return kNames;
}

Status GigeVisionConfig::Validate() const {
  ConfigProblems p;
  p.Check(address.empty() || IsDottedIpv4(address), "address",
          "'" + address + "' is not a dotted IPv4 address (empty: discovery)");
  p.Check(interface_address.empty() || IsDottedIpv4(interface_address), "interface_address",
          "'" + interface_address + "' is not a dotted IPv4 address (empty: from the routing table)");
  p.Check(width_px >= 1 && width_px <= 16384, "width_px", ValueToString(width_px) + " is not in [1, 16384] px");
  p.Check(height_px >= 1 && height_px <= 16384, "height_px", ValueToString(height_px) + " is not in [1, 16384] px");
  p.Check(offset_x_px >= 0 && offset_x_px <= 16384, "offset_x_px",
          ValueToString(offset_x_px) + " is not in [0, 16384] px");
  p.Check(offset_y_px >= 0 && offset_y_px <= 16384, "offset_y_px",
          ValueToString(offset_y_px) + " is not in [0, 16384] px");
  p.Check(trigger != GigeTrigger::kLine || !trigger_line.empty(), "trigger_line",
          "is empty; trigger: line needs a TriggerSource such as Line0");
  p.Check(std::isfinite(exposure_us) && exposure_us > 0.0 && exposure_us <= 1e7, "exposure_us",
          ValueToString(exposure_us) + " is not in (0, 1e7] us");
  p.Check(std::isfinite(frame_rate_hz) && frame_rate_hz > 0.0 && frame_rate_hz <= 1000.0, "frame_rate_hz",
          ValueToString(frame_rate_hz) + " is not in (0, 1000] Hz");
  p.Check(std::isfinite(stamp_offset_us) && std::abs(stamp_offset_us) <= 1e6, "stamp_offset_us",
          ValueToString(stamp_offset_us) + " is not in [-1e6, 1e6] us");
  p.Check(n_buffers >= 2 && n_buffers <= 256, "n_buffers", ValueToString(n_buffers) + " is not in [2, 256]");
  p.Check(frame_timeout_ms >= 10 && frame_timeout_ms <= 60000, "frame_timeout_ms",
          ValueToString(frame_timeout_ms) + " is not in [10, 60000] ms");
  p.Check(reconnect_interval_ms >= 10 && reconnect_interval_ms <= 60000, "reconnect_interval_ms",
          ValueToString(reconnect_interval_ms) + " is not in [10, 60000] ms");
  p.Merge("clock", clock.Validate());
  return p.ToStatus("GigE Vision camera config");
}

}  // namespace hpt::psvs_grabber
