#include "hpt/framework/participant_options.h"

namespace hpt::framework {

Expected<ParticipantConfig> ParticipantFromOptions(const ParticipantOptions& options, const std::string& name) {
  ParticipantConfig config;
  config.name = name;
  if (!options.profile_path.empty()) {
    auto loaded = LoadParticipantConfig(options.profile_path);
    if (!loaded) return loaded.error();
    config = *loaded;
  }
  if (options.domain >= 0) config.domain_id = options.domain;
  if (options.transport.empty()) return config;
  for (const auto& e : EnumNames(TransportProfile{})) {
    if (options.transport == e.name) {
      config.transport = e.value;
      return config;
    }
  }
  return MakeError(ErrorCode::kInvalidArgument,
                   "--transport '" + options.transport + "' is not one of shm, loopback, lan");
}

}  // namespace hpt::framework
