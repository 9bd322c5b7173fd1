// The GigE Vision source of a build without Aravis: the config is checked, the camera is not.
#include "hpt/psvs_grabber/gige_vision_source.h"

namespace hpt::psvs_grabber {

bool GigeVisionSupported() { return false; }

Expected<std::unique_ptr<GigeVisionSource>> OpenGigeVisionCamera(const GigeVisionConfig& config) {
  HPT_TRY(config.Validate());
  return MakeError(ErrorCode::kUnavailable,
                   "GigE Vision camera " + (config.address.empty() ? config.device_id : config.address) +
                       ": this build has no Aravis (install libaravis-dev and configure again)");
}

}  // namespace hpt::psvs_grabber
