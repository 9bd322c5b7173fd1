#pragma once
/// @file
/// The participant an app's command line names, for the apps that take the three options
/// `--participant FILE`, `--domain N` and `--transport shm|loopback|lan`.

#include <string>

#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"

namespace hpt::framework {

/// What the three options hold as parsed: an empty `profile_path`, a negative `domain` and an
/// empty `transport` each mean "not given".
struct ParticipantOptions {
  std::string profile_path;  ///< a ParticipantConfig YAML file (config/participant_*.yaml)
  int domain = -1;           ///< replaces the profile's domain id when >= 0
  std::string transport;     ///< replaces the profile's transport when not empty
};

/// The configuration the options give: the profile file when one is named (else the defaults,
/// shared memory on domain 0, with `name` as the participant's name), then the domain and the
/// transport given on the command line. Errors: the file's own (naming the file and field), or
/// kInvalidArgument naming `--transport` and its value when it is not shm, loopback or lan.
Expected<ParticipantConfig> ParticipantFromOptions(const ParticipantOptions& options, const std::string& name);

}  // namespace hpt::framework
