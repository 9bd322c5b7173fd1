#include "hpt/cli/command_line.h"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdlib>
#include <string>

namespace hpt::cli {

namespace {

// A validator of a finite number above `min` (or at least `min` when `inclusive`).
Validator LowerBound(double min, bool inclusive, const char* name) {
  const std::string bound = std::string(inclusive ? ">= " : "> ") + (min == 0.0 ? "0" : std::to_string(min));
  return Validator(std::make_shared<CLI::Validator>(
      [=](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        const bool number = end != value.c_str() && *end == '\0' && std::isfinite(v);
        if (!number || v < min || (!inclusive && v == min)) return value + " must be a number " + bound;
        return {};
      },
      name));
}

}  // namespace

Validator Range(double min, double max) { return Validator(std::make_shared<CLI::Range>(min, max)); }
Validator NonNegative() { return LowerBound(0.0, true, "NONNEGATIVE"); }
Validator Positive() { return LowerBound(0.0, false, "POSITIVE"); }
Validator PositiveNumber() { return Validator(std::make_shared<CLI::Validator>(CLI::PositiveNumber)); }

Validator IsMember(std::initializer_list<const char*> words) {
  return Validator(std::make_shared<CLI::IsMember>(std::vector<std::string>(words.begin(), words.end())));
}

Validator IsMember(std::initializer_list<long long> values) {
  return Validator(std::make_shared<CLI::IsMember>(std::vector<long long>(values)));
}

Option* Option::check(const Validator& v) {
  impl_->check(v.impl());
  return this;
}

Option* Option::required(bool value) {
  impl_->required(value);
  return this;
}

Option* Option::expected(int n) {
  impl_->expected(n);
  return this;
}

App::App(const std::string& description) : owned_(std::make_unique<CLI::App>(description)), impl_(owned_.get()) {}
App::App(CLI::App* impl) : impl_(impl) {}
App::~App() = default;

template <typename T>
Option* App::add_option(const std::string& name, T& value, const std::string& description) {
  return &options_.emplace_back(impl_->add_option(name, value, description)->capture_default_str());
}

template Option* App::add_option(const std::string&, bool&, const std::string&);
template Option* App::add_option(const std::string&, int&, const std::string&);
template Option* App::add_option(const std::string&, unsigned&, const std::string&);
template Option* App::add_option(const std::string&, long&, const std::string&);
template Option* App::add_option(const std::string&, unsigned long&, const std::string&);
template Option* App::add_option(const std::string&, long long&, const std::string&);
template Option* App::add_option(const std::string&, unsigned long long&, const std::string&);
template Option* App::add_option(const std::string&, double&, const std::string&);
template Option* App::add_option(const std::string&, std::string&, const std::string&);
template Option* App::add_option(const std::string&, std::vector<int>&, const std::string&);
template Option* App::add_option(const std::string&, std::vector<double>&, const std::string&);
template Option* App::add_option(const std::string&, std::vector<std::string>&, const std::string&);

Option* App::add_flag(const std::string& name, bool& value, const std::string& description) {
  return &options_.emplace_back(impl_->add_flag(name, value, description));
}

App* App::add_subcommand(const std::string& name, const std::string& description) {
  return subcommands_.emplace_back(new App(impl_->add_subcommand(name, description))).get();
}

void App::require_subcommand(int n) { impl_->require_subcommand(n); }

std::size_t App::count(const std::string& name) const { return impl_->count(name); }

App::operator bool() const { return static_cast<bool>(*impl_); }

std::optional<int> App::Parse(int argc, char** argv) {
  try {
    impl_->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 gives --help (CallForHelp, CallForAllHelp) the code 0 and every other error a code of
    // its own above 100; exit() prints the message either way.
    return impl_->exit(e) == 0 ? 0 : kBadCommandLine;
  }
  return std::nullopt;
}

}  // namespace hpt::cli
