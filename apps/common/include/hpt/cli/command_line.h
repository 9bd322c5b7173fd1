#pragma once
/// @file
/// The command-line conventions every app keeps: a bad command line (an unknown option, a
/// missing or malformed value, a value a validator rejects) prints CLI11's message naming the
/// option and the value on stderr and exits 2; --help and --version print on stdout and exit 0.

#include <optional>

#include <CLI/CLI.hpp>

namespace hpt::cli {

/// The exit code of a bad command line, the same in every app.
inline constexpr int kBadCommandLine = 2;

/// Parses `argv` into `app`. Returns the code the app must exit with at once (0 after --help or
/// --version, kBadCommandLine after a parse error, whose message is printed on stderr), or
/// nullopt when the command line was parsed and the app goes on.
std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv);

/// A validator for a duration, a period, a wait or a count: a finite number >= 0. A rejected
/// value fails the parse with "<option>: <value> must be a number >= 0".
CLI::Validator NonNegative();

/// A validator for a rate or a speed: a finite number > 0. A rejected value fails the parse with
/// "<option>: <value> must be a number > 0".
CLI::Validator Positive();

}  // namespace hpt::cli
