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

namespace {

// A validator of a finite number above `min` (or at least `min` when `inclusive`).
CLI::Validator LowerBound(double min, bool inclusive, const char* name) {
  const std::string bound = std::string(inclusive ? ">= " : "> ") + (min == 0.0 ? "0" : std::to_string(min));
  return CLI::Validator(
      [=](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        const bool number = end != value.c_str() && *end == '\0' && std::isfinite(v);
        if (!number || v < min || (!inclusive && v == min)) return value + " must be a number " + bound;
        return {};
      },
      name);
}

}  // namespace

CLI::Validator NonNegative() { return LowerBound(0.0, true, "NONNEGATIVE"); }

CLI::Validator Positive() { return LowerBound(0.0, false, "POSITIVE"); }

}  // namespace hpt::cli
