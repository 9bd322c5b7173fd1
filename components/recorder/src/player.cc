#include "hpt/recorder/player.h"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "hpt/core/realtime.h"
#include "hpt/core/time.h"

namespace hpt::recorder {

namespace {

constexpr EnumName<Pacing> kPacingNames[] = {{Pacing::kSleep, "sleep"}, {Pacing::kSpin, "spin"}};
constexpr size_t kLatenessBuckets = 50'001;  // 1 us each up to 50 ms; the last one holds the rest
// With wake_ahead_ms, how long an awake window lasts after a due time: for the subscribers'
// reception (a VGA frame's delivery took p50 0.1 / p99 0.3 ms in recorder_bench).
constexpr TimeNs kAwakeAfterDueNs = 1'000'000;

// The playing thread's timer slack and scheduling policy for the duration of Run(), restored at
// the end. What is refused is described in `notes`.
class ThreadSettings {
 public:
  ThreadSettings(const PlayerConfig& config, bool* realtime, std::string* notes) {
    if (config.timer_slack_ns > 0) {
      const int old = ::prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
      if (old >= 0 && ::prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(config.timer_slack_ns), 0, 0, 0) == 0) {
        old_slack_ = old;
      } else {
        Note(notes, "timer slack " + std::to_string(config.timer_slack_ns) + " ns refused (" +
                        std::strerror(errno) + ")");
      }
    }
    if (config.realtime_priority > 0) {
      const pthread_t self = ::pthread_self();
      if (::pthread_getschedparam(self, &old_policy_, &old_param_) == 0) {
        sched_param p{};
        p.sched_priority = config.realtime_priority;
        const int e = ::pthread_setschedparam(self, SCHED_FIFO, &p);
        if (e == 0) {
          restore_policy_ = true;
          *realtime = true;
        } else {
          Note(notes, "SCHED_FIFO priority " + std::to_string(config.realtime_priority) + " refused (" +
                          std::strerror(e) + "; it needs CAP_SYS_NICE or RLIMIT_RTPRIO): playing at the normal priority");
        }
      }
    }
  }
  ~ThreadSettings() {
    if (restore_policy_) ::pthread_setschedparam(::pthread_self(), old_policy_, &old_param_);
    if (old_slack_ >= 0) ::prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(old_slack_), 0, 0, 0);
  }
  ThreadSettings(const ThreadSettings&) = delete;
  ThreadSettings& operator=(const ThreadSettings&) = delete;

 private:
  static void Note(std::string* notes, const std::string& what) {
    if (!notes->empty()) *notes += "; ";
    *notes += what;
  }
  int old_slack_ = -1;
  bool restore_policy_ = false;
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
};

}  // namespace

std::span<const EnumName<Pacing>> EnumNames(Pacing) { return kPacingNames; }

Status PlayerConfig::Validate() const {
  ConfigProblems p;
  p.Check(rate > 0.0 && rate <= 1000.0, "rate", ValueToString(rate) + " must be in (0, 1000]");
  p.Check(start_s >= 0.0, "start_s", ValueToString(start_s) + " must be >= 0");
  p.Check(end_s == 0.0 || end_s > start_s, "end_s", ValueToString(end_s) + " must be 0 (to the end) or > start_s");
  p.Check(spin_ms >= 0.0 && spin_ms <= 50.0, "spin_ms", ValueToString(spin_ms) + " must be in [0, 50]");
  p.Check(timer_slack_ns >= 0 && timer_slack_ns <= 1'000'000'000, "timer_slack_ns",
          ValueToString(timer_slack_ns) + " must be in [0, 1e9]");
  p.Check(realtime_priority >= 0 && realtime_priority <= 99, "realtime_priority",
          ValueToString(realtime_priority) + " must be in [0, 99]");
  p.Check(wake_ahead_ms >= 0.0 && wake_ahead_ms <= 50.0, "wake_ahead_ms",
          ValueToString(wake_ahead_ms) + " must be in [0, 50]");
  p.Check(read_ahead_mib >= 0.0 && read_ahead_mib <= 4096.0, "read_ahead_mib",
          ValueToString(read_ahead_mib) + " must be in [0, 4096]");
  return p.ToStatus("PlayerConfig");
}

// One message read ahead, owning what its MessageView points to.
struct Player::Queued {
  std::shared_ptr<const Channel> channel;
  std::shared_ptr<const Schema> schema;  // null when the channel has none
  uint32_t sequence = 0;
  uint64_t log_time = 0;
  uint64_t publish_time = 0;
  uint64_t record_offset = 0;
  std::vector<uint8_t> data;
  bool end_of_pass = false;  // a marker: the pass ended with `status`
  Status status = Ok();
};

// Reads passes of the window into a queue bounded by bytes (at least one message is always let
// in), on its own thread at the normal priority. Pop() never waits for long: with an empty queue
// the reader can always push, so it either delivers its next item or finishes.
class Player::ReadAhead {
 public:
  ReadAhead(McapReader* reader, ReadFilter window, const TopicFilter* filter, size_t capacity_bytes, bool loop)
      : reader_(reader), window_(std::move(window)), filter_(filter), capacity_bytes_(capacity_bytes), loop_(loop),
        thread_([this] { Read(); }) {}
  ~ReadAhead() {
    Stop();
    thread_.join();
  }
  ReadAhead(const ReadAhead&) = delete;
  ReadAhead& operator=(const ReadAhead&) = delete;

  void Stop() {
    {
      std::lock_guard lock(mutex_);
      stopped_ = true;
    }
    cv_.notify_all();
  }
  // Waits until the queue holds half its capacity, or the reader has finished or was stopped: the
  // first messages' due times then never wait on a cold read of the file.
  void WaitPrimed() {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return stopped_ || finished_ || 2 * bytes_ >= capacity_bytes_; });
  }
  // The next message or end-of-pass marker; nullopt when stopped or when the reader has finished.
  std::optional<Queued> Pop() {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return stopped_ || finished_ || !queue_.empty(); });
    if (stopped_ || queue_.empty()) return std::nullopt;
    Queued q = std::move(queue_.front());
    queue_.pop_front();
    bytes_ -= q.data.size();
    lock.unlock();
    cv_.notify_all();
    return q;
  }

 private:
  bool Push(Queued q) {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [&] { return stopped_ || queue_.empty() || bytes_ + q.data.size() <= capacity_bytes_; });
    if (stopped_) return false;
    bytes_ += q.data.size();
    queue_.push_back(std::move(q));
    lock.unlock();
    cv_.notify_all();
    return true;
  }
  void Read() {
    Finish finish{this};
    // Normal priority whatever the creating thread's (a process under SCHED_FIFO): the queue
    // absorbs its delays, and a chunk's decompression must not take a CPU from the subscribers.
    sched_param normal{};
    (void)::pthread_setschedparam(::pthread_self(), SCHED_OTHER, &normal);
    std::map<uint16_t, std::shared_ptr<const Channel>> channels;
    std::map<uint16_t, std::shared_ptr<const Schema>> schemas;
    for (;;) {
      bool stopped = false;
      const Status s = reader_->ReadMessages(window_, [&](const MessageView& m) {
        if (!filter_->Accepts(m.channel->topic)) return true;
        Queued q;
        auto& ch = channels[m.channel->id];
        if (!ch || ch->topic != m.channel->topic) ch = std::make_shared<const Channel>(*m.channel);
        q.channel = ch;
        if (m.schema != nullptr) {
          auto& sc = schemas[m.schema->id];
          if (!sc || sc->name != m.schema->name) sc = std::make_shared<const Schema>(*m.schema);
          q.schema = sc;
        }
        q.sequence = m.sequence;
        q.log_time = m.log_time;
        q.publish_time = m.publish_time;
        q.record_offset = m.record_offset;
        q.data.assign(m.data.begin(), m.data.end());
        if (!Push(std::move(q))) return stopped = true, false;
        return true;
      });
      if (stopped) return;
      Queued end;
      end.end_of_pass = true;
      end.status = s;
      if (!Push(std::move(end)) || !s || !loop_) return;
    }
  }

  struct Finish {
    ReadAhead* r;
    ~Finish() {
      {
        std::lock_guard lock(r->mutex_);
        r->finished_ = true;
      }
      r->cv_.notify_all();
    }
  };

  McapReader* reader_;
  ReadFilter window_;
  const TopicFilter* filter_;
  size_t capacity_bytes_;
  bool loop_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Queued> queue_;
  size_t bytes_ = 0;
  bool stopped_ = false;
  bool finished_ = false;
  std::thread thread_;  // last: started once the members above exist
};

// The state of one pass through the window.
struct Player::Pass {
  std::optional<uint64_t> t0;  // log time of the pass's first message
  TimeNs w0 = 0;               // player time at which it was sent
  Status sink_status = Ok();
  bool stopped = false;
};

Player::Player(McapReader* reader, PlayerConfig config, const Clock& clock, Sink sink)
    : reader_(reader), config_(std::move(config)), filter_{config_.allow, config_.deny}, clock_(clock),
      sink_(std::move(sink)), lateness_us_(kLatenessBuckets, 0) {}

Player::~Player() = default;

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
    interrupt_ = true;
    paused_at_ = clock_.NowNs();
  }
}

void Player::Resume() {
  {
    std::lock_guard lock(mutex_);
    if (paused_) {
      paused_ = false;
      if (!stopped_) interrupt_ = false;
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
    interrupt_ = true;
  }
  cv_.notify_all();
}

void Player::SetAwakeWindowHook(AwakeWindowHook hook) {
  std::lock_guard lock(mutex_);
  awake_window_ = std::move(hook);
}

PlayerStats Player::stats() const {
  std::lock_guard lock(mutex_);
  PlayerStats s = stats_;
  uint64_t total = 0;
  for (uint32_t c : lateness_us_) total += c;
  if (total > 0) {
    const auto at = [&](uint64_t rank) {
      uint64_t seen = 0;
      for (size_t b = 0; b < lateness_us_.size(); ++b) {
        seen += lateness_us_[b];
        if (seen > rank) return static_cast<int64_t>(b) * 1000;
      }
      return static_cast<int64_t>(lateness_us_.size() - 1) * 1000;
    };
    s.lateness_p50_ns = at(total / 2);
    s.lateness_p99_ns = at(total * 99 / 100);
  }
  return s;
}

void Player::RecordLateness(TimeNs lateness_ns) {
  stats_.max_lateness_ns = std::max(stats_.max_lateness_ns, lateness_ns);
  const auto bucket = std::min<TimeNs>(lateness_ns / 1000, static_cast<TimeNs>(kLatenessBuckets - 1));
  uint32_t& c = lateness_us_[static_cast<size_t>(bucket)];
  if (c < std::numeric_limits<uint32_t>::max()) ++c;
}

bool Player::WaitForStep() {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [&] { return stopped_ || steps_ > 0; });
  if (stopped_) return false;
  --steps_;
  return true;
}

bool Player::WaitUntilDue(TimeNs due_ns) {
  const TimeNs spin_ns = config_.pacing == Pacing::kSpin ? static_cast<TimeNs>(config_.spin_ms * 1e6) : 0;
  std::unique_lock lock(mutex_);
  if (awake_window_ && config_.wake_ahead_ms > 0.0) {
    const TimeNs due_mono = MonotonicNowNs() + (due_ns - (clock_.NowNs() - pause_total_));
    awake_window_(due_mono - static_cast<TimeNs>(config_.wake_ahead_ms * 1e6), due_mono + kAwakeAfterDueNs);
  }
  for (;;) {
    if (stopped_) return false;
    if (paused_) {
      cv_.wait(lock, [&] { return stopped_ || !paused_; });
      continue;
    }
    const TimeNs now = clock_.NowNs() - pause_total_;  // time that ran while playing
    if (now >= due_ns) {
      RecordLateness(now - due_ns);
      return true;
    }
    const TimeNs left = due_ns - now;
    if (left > spin_ns) {
      // A condition-variable wake-up ends a timer slack plus a scheduler wake-up late: the
      // spin (kSpin) takes the rest.
      cv_.wait_for(lock, std::chrono::nanoseconds(left - spin_ns));
      continue;
    }
    // Poll the clock without the lock; Pause() and Stop() raise interrupt_ to end it at once.
    const TimeNs offset = pause_total_;
    lock.unlock();
    while (!interrupt_.load(std::memory_order_relaxed) && clock_.NowNs() - offset < due_ns) CpuRelax();
    lock.lock();
  }
}

bool Player::Play(const MessageView& m, Pass* pass) {
  if (!pass->t0) {
    // The clock starts with the first message, so that opening and indexing the file do not make
    // the first messages late.
    pass->t0 = m.log_time;
    std::lock_guard lock(mutex_);
    pass->w0 = clock_.NowNs() - pause_total_;
  }
  if (config_.step) {
    if (!WaitForStep()) return pass->stopped = true, false;
  } else {
    const double offset_ns = static_cast<double>(m.log_time - std::min(m.log_time, *pass->t0)) / config_.rate;
    if (!WaitUntilDue(pass->w0 + static_cast<TimeNs>(offset_ns))) return pass->stopped = true, false;
  }
  pass->sink_status = sink_(m);
  if (!pass->sink_status) return false;
  std::lock_guard lock(mutex_);
  ++stats_.sent;
  return true;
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

  // The read-ahead thread runs at normal priority (ReadAhead::Read).
  std::unique_ptr<ReadAhead> read_ahead;
  if (config_.read_ahead_mib > 0.0) {
    read_ahead = std::make_unique<ReadAhead>(reader_, window, &filter_,
                                             static_cast<size_t>(config_.read_ahead_mib * 1024.0 * 1024.0), config_.loop);
    read_ahead->WaitPrimed();
  }
  bool realtime = false;
  std::string notes;
  const ThreadSettings settings(config_, &realtime, &notes);
  {
    std::lock_guard lock(mutex_);
    stats_.realtime = realtime;
    stats_.notes = notes;
  }

  for (;;) {
    Pass pass;
    Status read = Ok();
    if (read_ahead) {
      for (;;) {
        std::optional<Queued> q = read_ahead->Pop();
        if (!q) {
          pass.stopped = true;
          break;
        }
        if (q->end_of_pass) {
          read = q->status;
          break;
        }
        const MessageView v{q->channel.get(), q->schema.get(), q->sequence, q->log_time, q->publish_time,
                            q->data, q->record_offset};
        if (!Play(v, &pass)) break;
      }
    } else {
      read = reader_->ReadMessages(window, [&](const MessageView& m) {
        if (!filter_.Accepts(m.channel->topic)) return true;
        return Play(m, &pass);
      });
    }
    HPT_TRY(pass.sink_status);
    HPT_TRY(read);
    if (pass.stopped) break;
    std::lock_guard lock(mutex_);
    ++stats_.loops;
    if (stopped_ || !config_.loop) break;
  }
  return Ok();
}

}  // namespace hpt::recorder
