#pragma once
// The project's IDL files, embedded at build time (internal to hpt::recorder).

#include <string>
#include <vector>

namespace hpt::recorder::internal {

struct IdlSource {
  std::string file;  // "vision.idl"
  std::string text;  // its content, as in idl/
};

// Every file of idl/, in the order CMake lists them.
const std::vector<IdlSource>& EmbeddedIdlSources();

}  // namespace hpt::recorder::internal
