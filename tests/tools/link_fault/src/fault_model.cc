#include "hpt/link_fault/fault_model.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace hpt::link_fault {

namespace {

constexpr double kNsPerMs = 1e6;
constexpr double kPi = 3.14159265358979323846;

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// SplitMix64's finaliser: decorrelates the seeds of the generators derived from one run seed.
uint64_t Mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

uint64_t DeriveSeed(uint64_t seed, int direction_index, int fault_index) {
  return Mix(Mix(seed) ^ (static_cast<uint64_t>(direction_index) << 8) ^ static_cast<uint64_t>(fault_index));
}

bool ParseNumber(const std::string& text, double* out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return false;
  *out = v;
  return true;
}

void CheckProbability(double v, const std::string& name, std::vector<std::string>* problems) {
  if (!(v >= 0.0 && v <= 1.0)) problems->push_back(name + ": " + Num(v) + " is not a probability in [0, 1]");
}

void CheckNonNegative(double v, const std::string& name, std::vector<std::string>* problems) {
  if (!(v >= 0.0 && std::isfinite(v))) problems->push_back(name + ": " + Num(v) + " must be a finite number >= 0");
}

}  // namespace

Expected<Outage> ParseOutage(const std::string& text) {
  const auto fail = [&] {
    return MakeError(ErrorCode::kInvalidArgument,
                     "'" + text + "' is not START_MS:DURATION_MS (e.g. 2000:500), START_MS: or START_MS:inf "
                     "(down for good from START_MS), with START_MS >= 0 and DURATION_MS > 0");
  };
  const auto colon = text.find(':');
  if (colon == std::string::npos) return fail();
  Outage o;
  if (!ParseNumber(text.substr(0, colon), &o.start_ms) || !std::isfinite(o.start_ms) || o.start_ms < 0.0) {
    return fail();
  }
  const std::string rest = text.substr(colon + 1);
  if (rest.empty() || rest == "inf") {
    o.duration_ms = std::numeric_limits<double>::infinity();
    return o;
  }
  if (!ParseNumber(rest, &o.duration_ms) || !std::isfinite(o.duration_ms) || o.duration_ms <= 0.0) return fail();
  return o;
}

std::vector<std::string> DirectionConfig::Problems(const std::string& prefix) const {
  std::vector<std::string> p;
  CheckNonNegative(delay_ms, prefix + "delay_ms", &p);
  CheckNonNegative(jitter_ms, prefix + "jitter_ms", &p);
  CheckProbability(loss_probability, prefix + "loss_probability", &p);
  CheckProbability(duplicate_probability, prefix + "duplicate_probability", &p);
  CheckProbability(reorder_probability, prefix + "reorder_probability", &p);
  if (!(reorder_hold_ms > 0.0 && std::isfinite(reorder_hold_ms))) {
    p.push_back(prefix + "reorder_hold_ms: " + Num(reorder_hold_ms) + " must be a finite number > 0");
  }
  CheckNonNegative(rate_bps, prefix + "rate_bps", &p);
  if (queue_frames < 1) p.push_back(prefix + "queue_frames: " + std::to_string(queue_frames) + " must be >= 1");
  for (std::size_t i = 0; i < outages.size(); ++i) {
    const auto& o = outages[i];
    const std::string name = prefix + "outages[" + std::to_string(i) + "]";
    if (!(o.start_ms >= 0.0 && std::isfinite(o.start_ms))) {
      p.push_back(name + ".start_ms: " + Num(o.start_ms) + " must be a finite number >= 0");
    }
    if (!(o.duration_ms > 0.0)) p.push_back(name + ".duration_ms: " + Num(o.duration_ms) + " must be > 0");
  }
  return p;
}

uint64_t DirectionModel::Rng::Next() {
  state += 0x9e3779b97f4a7c15ull;
  return Mix(state);
}

double DirectionModel::Rng::Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

DirectionModel::DirectionModel(const DirectionConfig& config, uint64_t seed, int direction_index)
    : config_(config),
      loss_rng_{DeriveSeed(seed, direction_index, 1)},
      jitter_rng_{DeriveSeed(seed, direction_index, 2)},
      reorder_rng_{DeriveSeed(seed, direction_index, 3)},
      duplicate_rng_{DeriveSeed(seed, direction_index, 4)} {
  const auto problems = config.Problems();
  HPT_DEMAND(problems.empty(), "DirectionModel built from an invalid config: " + problems.front());
}

bool DirectionModel::InOutage(int64_t t_ns) const {
  const double t_ms = static_cast<double>(t_ns) / kNsPerMs;
  for (const auto& o : config_.outages) {
    if (t_ms >= o.start_ms && t_ms - o.start_ms < o.duration_ms) return true;
  }
  return false;
}

double DirectionModel::JitterSampleMs() {
  if (config_.jitter_distribution == JitterDistribution::kUniform) {
    return (2.0 * jitter_rng_.Uniform01() - 1.0) * config_.jitter_ms;
  }
  // Box-Muller on two uniforms (the first kept away from 0 so that the log is finite).
  const double u1 = 1.0 - jitter_rng_.Uniform01();
  const double u2 = jitter_rng_.Uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2) * config_.jitter_ms;
}

Verdict DirectionModel::Admit(int64_t arrival_ns, std::size_t frame_bytes) {
  HPT_DEMAND(arrival_ns >= last_arrival_ns_, "frame arrival times went backwards");
  last_arrival_ns_ = arrival_ns;
  Verdict v;
  if (InOutage(arrival_ns)) {
    v.fate = Fate::kDropOutage;
    return v;
  }
  // Every later fault draws once per frame that reaches it, whatever its setting, so that
  // turning one fault on does not shift another's draws within a stage.
  if (loss_rng_.Uniform01() < config_.loss_probability) {
    v.fate = Fate::kDropLoss;
    return v;
  }

  int64_t serialised_ns = arrival_ns;
  if (config_.rate_bps > 0.0) {
    while (queue_head_ < serialised_end_ns_.size() && serialised_end_ns_[queue_head_] <= arrival_ns) ++queue_head_;
    if (queue_head_ == serialised_end_ns_.size()) {
      serialised_end_ns_.clear();
      queue_head_ = 0;
    } else if (queue_head_ > 1024) {
      serialised_end_ns_.erase(serialised_end_ns_.begin(), serialised_end_ns_.begin() + static_cast<long>(queue_head_));
      queue_head_ = 0;
    }
    const std::size_t queued = serialised_end_ns_.size() - queue_head_;
    if (queued >= static_cast<std::size_t>(config_.queue_frames)) {
      v.fate = Fate::kDropQueue;
      return v;
    }
    const double serialisation_ns = static_cast<double>(frame_bytes) * 8.0 / config_.rate_bps * 1e9;
    const int64_t start_ns = std::max(arrival_ns, link_free_ns_);
    link_free_ns_ = start_ns + static_cast<int64_t>(std::ceil(serialisation_ns));
    serialised_end_ns_.push_back(link_free_ns_);
    serialised_ns = link_free_ns_;
  }

  const double jitter_ms = JitterSampleMs();
  const double delay_ms = std::max(0.0, config_.delay_ms + (config_.jitter_ms > 0.0 ? jitter_ms : 0.0));
  int64_t release_ns = serialised_ns + static_cast<int64_t>(std::llround(delay_ms * kNsPerMs));
  if (!config_.jitter_reorders) release_ns = std::max(release_ns, last_release_ns_);
  last_release_ns_ = std::max(last_release_ns_, release_ns);

  if (reorder_rng_.Uniform01() < config_.reorder_probability) {
    v.reordered = true;
    release_ns += static_cast<int64_t>(std::llround(config_.reorder_hold_ms * kNsPerMs));
  }
  v.duplicate = duplicate_rng_.Uniform01() < config_.duplicate_probability;
  v.release_ns = release_ns;
  return v;
}

std::string CountersJsonFields(const DirectionCounters& c, const std::string& prefix) {
  std::ostringstream os;
  const auto field = [&](const char* name, uint64_t value, bool last = false) {
    os << '"' << prefix << name << "\": " << value << (last ? "" : ", ");
  };
  field("frames_in", c.frames_in);
  field("bytes_in", c.bytes_in);
  field("forwarded", c.forwarded);
  field("bytes_forwarded", c.bytes_forwarded);
  field("dropped_outage", c.dropped_outage);
  field("dropped_loss", c.dropped_loss);
  field("dropped_queue", c.dropped_queue);
  field("dropped_backlog", c.dropped_backlog);
  field("duplicated", c.duplicated);
  field("reordered", c.reordered);
  field("send_errors", c.send_errors);
  field("kernel_drops", c.kernel_drops, true);
  return os.str();
}

}  // namespace hpt::link_fault
