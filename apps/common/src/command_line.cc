#include "hpt/cli/command_line.h"

#include <cmath>
#include <cstdlib>
#include <string>

namespace hpt::cli {

std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 gives --help and --version (CallForHelp, CallForVersion, ...) the code 0 and every
    // other error a code of its own above 100; app.exit prints the message either way.
    return app.exit(e) == 0 ? 0 : kBadCommandLine;
  }
  return std::nullopt;
}

CLI::Validator NonNegativeDuration() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || *end != '\0' || !std::isfinite(v) || v < 0.0) {
          return value + " must be >= 0 (a duration)";
        }
        return {};
      },
      "NONNEGATIVE");
}

}  // namespace hpt::cli
