// hpt_link_fault: a userspace wire with faults between two network interfaces, for the tests of
// the two-PC deployment on one machine (whose kernel has no netem). Run it as root in the "wire"
// network namespace that holds one veth end of each host namespace:
//   ip netns exec wire hpt_link_fault --a veth-w0 --b veth-w1 --delay-ms 2 --jitter-ms 0.5
//       --loss 0.05 --dup 0.01 --reorder 0.01 --rate-bps 100000000 --outage 2000:2000 --seed 7
// The fault options apply to both directions (to one with --a-to-b-only / --b-to-a-only); each
// has per-direction overrides, --a-to-b-<option> and --b-to-a-<option>, which replace the shared
// value for their direction (a list of --a-to-b-outage replaces the --outage list for a->b). The model and the order
// of the faults are those of hpt/link_fault/fault_model.h.
// Output: one line of flat JSON with the counters of both directions on stdout when it stops
// (SIGINT, SIGTERM or --duration-s), and in --stats-file (atomically) once the sockets are bound,
// every --stats-period-s and at the end.
// Exit codes: 0 stopped cleanly, 1 runtime error (socket, permission), 2 bad command line or an
// interface that does not exist.
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cstdio>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "hpt/cli/command_line.h"
#include "hpt/link_fault/forwarder.h"

namespace {

using hpt::link_fault::DirectionConfig;

// The fault options of one direction as the command line holds them (before merging).
struct DirectionOptions {
  DirectionConfig faults;
  std::string jitter_distribution = "uniform";
  std::vector<std::string> outages;
};

// Registers one fault option three times (shared, --a-to-b-, --b-to-a-) and remembers how to merge
// them: a per-direction option given wins; otherwise the shared one applies to the directions it
// covers; otherwise the default stays.
class FaultOptions {
 public:
  explicit FaultOptions(hpt::cli::App* app) : app_(app) {}

  /// A member of DirectionOptions.
  template <typename T>
  void Add(const std::string& name, T DirectionOptions::*member, const std::string& help,
           const std::function<void(hpt::cli::Option*)>& check = {}) {
    AddWith<T>(name, [member](DirectionOptions& o) -> T& { return o.*member; }, help, check);
  }

  /// A member of the DirectionConfig inside DirectionOptions.
  template <typename T>
  void AddFault(const std::string& name, T DirectionConfig::*member, const std::string& help,
                const std::function<void(hpt::cli::Option*)>& check = {}) {
    AddWith<T>(name, [member](DirectionOptions& o) -> T& { return o.faults.*member; }, help, check);
  }

  /// The options as given: 0 the shared ones, 1 --a-to-b-*, 2 --b-to-a-*.
  const DirectionOptions& source(int i) const { return i == 0 ? shared_ : per_direction_[i - 1]; }

  void Merge(const bool* shared_applies, DirectionOptions* out) const {
    for (const auto& m : merges_) m(shared_applies, out);
  }

 private:
  template <typename T>
  void AddWith(const std::string& name, const std::function<T&(DirectionOptions&)>& get, const std::string& help,
               const std::function<void(hpt::cli::Option*)>& check) {
    const std::string names[3] = {"--" + name, "--a-to-b-" + name, "--b-to-a-" + name};
    DirectionOptions* sources[3] = {&shared_, &per_direction_[0], &per_direction_[1]};
    for (int i = 0; i < 3; ++i) {
      const std::string text = i == 0 ? help : help + (i == 1 ? " (a->b only)" : " (b->a only)");
      hpt::cli::Option* o = nullptr;
      if constexpr (std::is_same_v<T, bool>) {
        o = app_->add_flag(names[i], get(*sources[i]), text);
      } else {
        o = app_->add_option(names[i], get(*sources[i]), text);
      }
      if (check) check(o);
    }
    merges_.push_back([this, get, names](const bool* shared_applies, DirectionOptions* out) {
      for (int d = 0; d < 2; ++d) {
        if (app_->count(names[1 + d]) > 0) {
          get(out[d]) = get(per_direction_[d]);
        } else if (shared_applies[d] && app_->count(names[0]) > 0) {
          get(out[d]) = get(shared_);
        }
      }
    });
  }

  hpt::cli::App* app_;
  DirectionOptions shared_;
  DirectionOptions per_direction_[2];
  std::vector<std::function<void(const bool*, DirectionOptions*)>> merges_;
};

// The config of one direction from its merged options, whose values were checked where they were
// given (jitter distribution by the parser, outages in main): a bad value here is a bug.
DirectionConfig ToConfig(const DirectionOptions& in) {
  DirectionConfig out = in.faults;
  out.jitter_distribution = in.jitter_distribution == "normal" ? hpt::link_fault::JitterDistribution::kNormal
                                                               : hpt::link_fault::JitterDistribution::kUniform;
  out.outages.clear();
  for (const auto& text : in.outages) out.outages.push_back(hpt::link_fault::ParseOutage(text).value());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"Forward Ethernet frames between two interfaces with delay, jitter, loss, duplication, "
                    "reordering, a bandwidth cap and scripted outages"};
  hpt::link_fault::ForwarderConfig config;
  bool a_to_b_only = false;
  bool b_to_a_only = false;
  app.add_option("--a", config.interface_a, "interface of side a (in this network namespace)")->required();
  app.add_option("--b", config.interface_b, "interface of side b")->required();
  app.add_option("--seed", config.seed, "seed of every fault's generator");
  app.add_option("--duration-s", config.duration_s, "stop after this many seconds (0 = until SIGINT/SIGTERM)")
      ->check(hpt::cli::NonNegative());
  app.add_option("--stats-file", config.stats_file, "write the counters' JSON here (atomically)");
  app.add_option("--stats-period-s", config.stats_period_s, "rewrite --stats-file this often, s (0 = start and end)")
      ->check(hpt::cli::NonNegative());
  app.add_option("--max-pending-frames", config.max_pending_frames, "bound of the delay line, frames")
      ->check(hpt::cli::Range(1, 10'000'000));
  app.add_flag("--a-to-b-only", a_to_b_only, "the shared fault options apply to a->b only (b->a forwards clean)");
  app.add_flag("--b-to-a-only", b_to_a_only, "the shared fault options apply to b->a only");

  const auto non_negative = [](hpt::cli::Option* o) { o->check(hpt::cli::NonNegative()); };
  const auto probability = [](hpt::cli::Option* o) { o->check(hpt::cli::Range(0.0, 1.0)); };
  const auto positive = [](hpt::cli::Option* o) { o->check(hpt::cli::Positive()); };
  FaultOptions faults(&app);
  faults.AddFault("delay-ms", &DirectionConfig::delay_ms, "fixed one-way delay, ms", non_negative);
  faults.AddFault("jitter-ms", &DirectionConfig::jitter_ms, "jitter: uniform half-width or normal std dev, ms",
                  non_negative);
  faults.Add("jitter-distribution", &DirectionOptions::jitter_distribution, "uniform or normal",
             [](hpt::cli::Option* o) { o->check(hpt::cli::IsMember({"uniform", "normal"})); });
  faults.AddFault("jitter-reorders", &DirectionConfig::jitter_reorders,
                  "let jitter reorder frames (by default a frame never leaves before the one ahead of it)");
  faults.AddFault("loss", &DirectionConfig::loss_probability, "probability a frame is dropped", probability);
  faults.AddFault("dup", &DirectionConfig::duplicate_probability, "probability a frame is sent twice", probability);
  faults.AddFault("reorder", &DirectionConfig::reorder_probability,
                  "probability a frame is held back --reorder-hold-ms so that later frames overtake it", probability);
  faults.AddFault("reorder-hold-ms", &DirectionConfig::reorder_hold_ms, "extra hold of a reordered frame, ms", positive);
  faults.AddFault("rate-bps", &DirectionConfig::rate_bps, "bandwidth cap on Ethernet frame bits, bit/s (0 = none)",
                  non_negative);
  faults.AddFault("queue-frames", &DirectionConfig::queue_frames, "bandwidth queue length, frames",
                  [](hpt::cli::Option* o) { o->check(hpt::cli::Range(1, 10'000'000)); });
  faults.Add("outage", &DirectionOptions::outages,
             "START_MS:DURATION_MS from the start during which frames are dropped; START_MS: for down for good "
             "(repeatable)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (a_to_b_only && b_to_a_only) {
    std::fprintf(stderr, "hpt_link_fault: --a-to-b-only and --b-to-a-only exclude each other\n");
    return hpt::cli::kBadCommandLine;
  }

  // Outages are checked where they were written, so that the message names the option given.
  const char* const prefixes[3] = {"", "a-to-b-", "b-to-a-"};
  for (int i = 0; i < 3; ++i) {
    for (const auto& text : faults.source(i).outages) {
      if (auto outage = hpt::link_fault::ParseOutage(text); !outage) {
        std::fprintf(stderr, "hpt_link_fault: --%soutage: %s\n", prefixes[i], outage.error().message.c_str());
        return hpt::cli::kBadCommandLine;
      }
    }
  }

  bool shared_applies[2] = {!b_to_a_only, !a_to_b_only};
  DirectionOptions merged[2];
  faults.Merge(shared_applies, merged);
  config.a_to_b = ToConfig(merged[0]);
  config.b_to_a = ToConfig(merged[1]);

  // SIGINT and SIGTERM are read from a signalfd, so the loop sees them between two polls.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  if (sigprocmask(SIG_BLOCK, &stop_signals, nullptr) != 0) {
    std::perror("hpt_link_fault: sigprocmask");
    return 1;
  }
  const int stop_fd = signalfd(-1, &stop_signals, SFD_CLOEXEC | SFD_NONBLOCK);
  if (stop_fd < 0) {
    std::perror("hpt_link_fault: signalfd");
    return 1;
  }

  auto forwarder = hpt::link_fault::Forwarder::Create(config);
  if (!forwarder) {
    std::fprintf(stderr, "hpt_link_fault: %s\n", forwarder.error().ToString().c_str());
    const auto code = forwarder.error().code;
    return code == hpt::ErrorCode::kNotFound || code == hpt::ErrorCode::kInvalidConfig ? hpt::cli::kBadCommandLine : 1;
  }
  auto stats = (*forwarder)->Run(stop_fd);
  ::close(stop_fd);
  if (!stats) {
    std::fprintf(stderr, "hpt_link_fault: %s\n", stats.error().ToString().c_str());
    std::printf("%s\n", (*forwarder)->stats().ToJson().c_str());
    return 1;
  }
  std::printf("%s\n", stats->ToJson().c_str());
  return 0;
}
