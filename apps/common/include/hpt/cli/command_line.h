#pragma once
/// @file
/// The command line of every app: a small facade over CLI11, compiled once in hpt::cli so that an
/// app's main does not compile CLI11's header-only implementation again (about 9 s of CPU per
/// main at -O2). The facade keeps CLI11's names for what the apps use: options bound to
/// variables, flags, validators, required and fixed-count options, subcommands.
///
/// The conventions every app keeps: a bad command line (an unknown option, a missing or malformed
/// value, a value a validator rejects) prints CLI11's message naming the option and the value on
/// stderr and exits kBadCommandLine (2); --help prints on stdout and exits 0.

#include <cstdint>
#include <deque>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
class Validator;
}  // namespace CLI

namespace hpt::cli {

/// The exit code of a bad command line, the same in every app.
inline constexpr int kBadCommandLine = 2;

/// A check of an option's value (CLI11's validator). Copyable; cheap.
class Validator {
 public:
  explicit Validator(std::shared_ptr<const CLI::Validator> impl) : impl_(std::move(impl)) {}
  const CLI::Validator& impl() const { return *impl_; }

 private:
  std::shared_ptr<const CLI::Validator> impl_;
};

/// A number within [min, max]; a rejected value fails the parse naming the option and the value.
Validator Range(double min, double max);
/// A finite number >= 0 (durations, periods, waits, counts): "<option>: <value> must be a number >= 0".
Validator NonNegative();
/// A finite number > 0 (rates, speeds): "<option>: <value> must be a number > 0".
Validator Positive();
/// CLI11's PositiveNumber: a number > 0.
Validator PositiveNumber();
/// One of the listed words.
Validator IsMember(std::initializer_list<const char*> words);
/// One of the listed integers.
Validator IsMember(std::initializer_list<long long> values);

/// An option of an App, returned by App::add_option / add_flag; owned by its App. The setters
/// return `this` so they chain as in CLI11.
class Option {
 public:
  explicit Option(CLI::Option* impl) : impl_(impl) {}
  /// Adds a check of the value.
  Option* check(const Validator& v);
  /// The option must be given.
  Option* required(bool value = true);
  /// The option takes exactly `n` values (a vector option).
  Option* expected(int n);

 private:
  CLI::Option* impl_;
};

/// A command line (or one of its subcommands). Not copyable; subcommands and options live as long
/// as the root App.
class App {
 public:
  /// The root command line of a program.
  explicit App(const std::string& description);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  /// An option ("--name", "-n,--name" or a positional "name") bound to `value`, which keeps its
  /// initial value as the default. T: bool, int, unsigned, long, unsigned long, long long,
  /// unsigned long long, double, std::string, or a std::vector of int, double or std::string.
  template <typename T>
  Option* add_option(const std::string& name, T& value, const std::string& description = "");
  /// A flag: `value` becomes true when it is given.
  Option* add_flag(const std::string& name, bool& value, const std::string& description = "");
  /// A subcommand; true (operator bool) once the command line named it.
  App* add_subcommand(const std::string& name, const std::string& description);
  /// Exactly `n` subcommands must be given.
  void require_subcommand(int n);
  /// How many times the option `name` was given.
  std::size_t count(const std::string& name) const;
  /// Whether this (sub)command was named on the command line.
  explicit operator bool() const;

  /// Parses `argv`. Returns the code the app must exit with at once (0 after --help,
  /// kBadCommandLine after a parse error, whose message is printed on stderr), or nullopt when the
  /// command line was parsed and the app goes on.
  std::optional<int> Parse(int argc, char** argv);

 private:
  explicit App(CLI::App* impl);
  std::unique_ptr<CLI::App> owned_;  // the root's CLI11 app; null in a subcommand
  CLI::App* impl_;
  std::deque<Option> options_;
  std::deque<std::unique_ptr<App>> subcommands_;
};

/// `app.Parse(argc, argv)`: the one call every main makes.
inline std::optional<int> ParseCommandLine(App& app, int argc, char** argv) { return app.Parse(argc, argv); }

}  // namespace hpt::cli
