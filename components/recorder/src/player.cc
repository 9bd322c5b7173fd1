#include "hpt/recorder/player.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <thread>

namespace hpt::recorder {

Status PlayerConfig::Validate() const {
  ConfigProblems p;
  p.Check(rate > 0.0 && rate <= 1000.0, "rate", ValueToString(rate) + " must be in (0, 1000]");
  p.Check(start_s >= 0.0, "start_s", ValueToString(start_s) + " must be >= 0");
  p.Check(end_s == 0.0 || end_s > start_s, "end_s", ValueToString(end_s) + " must be 0 (to the end) or > start_s");
  return p.ToStatus("PlayerConfig");
}

Player::Player(McapReader* reader, PlayerConfig config, const Clock& clock, Sink sink)
    : reader_(reader), config_(std::move(config)), filter_{config_.allow, config_.deny}, clock_(clock),
      sink_(std::move(sink)) {}

Expected<std::unique_ptr<Player>> Player::Create(McapReader* reader, const PlayerConfig& config, const Clock& clock,
                                                 Sink sink) {
  HPT_TRY(config.Validate());
  HPT_DEMAND(reader != nullptr, "Player needs a reader");
  return std::unique_ptr<Player>(new Player(reader, config, clock, std::move(sink)));
}

void Player::Pause() {
  std::lock_guard lock(mutex_);
  if (!paused_) {
    paused_ = true;
    paused_at_ = clock_.NowNs();
  }
}

void Player::Resume() {
  {
    std::lock_guard lock(mutex_);
    if (paused_) {
      paused_ = false;
      pause_total_ += clock_.NowNs() - paused_at_;
    }
  }
  cv_.notify_all();
}

void Player::Step(uint64_t n) {
  {
    std::lock_guard lock(mutex_);
    steps_ += n;
  }
  cv_.notify_all();
}

void Player::Stop() {
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  cv_.notify_all();
}

PlayerStats Player::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

bool Player::WaitForStep() {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [&] { return stopped_ || steps_ > 0; });
  if (stopped_) return false;
  --steps_;
  return true;
}

bool Player::WaitUntilDue(TimeNs due_ns) {
  std::unique_lock lock(mutex_);
  for (;;) {
    if (stopped_) return false;
    if (paused_) {
      cv_.wait(lock, [&] { return stopped_ || !paused_; });
      continue;
    }
    const TimeNs now = clock_.NowNs() - pause_total_;  // time that ran while playing
    if (now >= due_ns) {
      stats_.max_lateness_ns = std::max(stats_.max_lateness_ns, now - due_ns);
      return true;
    }
    // Sleep until shortly before the due time, then yield until it: a condition-variable wake-up
    // alone comes up to a scheduler tick late.
    constexpr TimeNs kSpinNs = 300'000;
    if (due_ns - now > kSpinNs) {
      cv_.wait_for(lock, std::chrono::nanoseconds(due_ns - now - kSpinNs));
    } else {
      lock.unlock();
      std::this_thread::yield();
      lock.lock();
    }
  }
}

Status Player::Run() {
  // The recording's first log time anchors the window.
  uint64_t t_first = 0;
  auto summary = reader_->ReadSummary();
  if (summary && summary->statistics) {
    t_first = summary->statistics->message_start_time;
  } else {
    bool found = false;
    auto scan = reader_->ReadLinear({}, [&](const MessageView& m) {
      t_first = found ? std::min(t_first, m.log_time) : m.log_time;
      found = true;
      return true;
    });
    HPT_TRY(scan);
  }
  ReadFilter window;
  window.start_ns = t_first + static_cast<uint64_t>(config_.start_s * 1e9);
  window.end_ns = config_.end_s > 0.0 ? t_first + static_cast<uint64_t>(config_.end_s * 1e9)
                                      : std::numeric_limits<uint64_t>::max();
  do {
    TimeNs w0 = 0;
    std::optional<uint64_t> t0;
    Status sink_status = Ok();
    bool stopped = false;
    const Status read = reader_->ReadMessages(window, [&](const MessageView& m) {
      if (!filter_.Accepts(m.channel->topic)) return true;
      if (!t0) {
        // The clock starts with the first message, so that opening and indexing the file do not
        // make the first messages late.
        t0 = m.log_time;
        std::lock_guard lock(mutex_);
        w0 = clock_.NowNs() - pause_total_;
      }
      if (config_.step) {
        if (!WaitForStep()) return stopped = true, false;
      } else {
        const double offset_ns = static_cast<double>(m.log_time - std::min(m.log_time, *t0)) / config_.rate;
        if (!WaitUntilDue(w0 + static_cast<TimeNs>(offset_ns))) return stopped = true, false;
      }
      sink_status = sink_(m);
      if (!sink_status) return false;
      std::lock_guard lock(mutex_);
      ++stats_.sent;
      return true;
    });
    HPT_TRY(sink_status);
    HPT_TRY(read);
    if (stopped) break;
    std::lock_guard lock(mutex_);
    ++stats_.loops;
    if (stopped_) break;
  } while (config_.loop);
  return Ok();
}

}  // namespace hpt::recorder
