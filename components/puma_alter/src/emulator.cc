#include "hpt/puma_alter/emulator.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
#include <sys/timerfd.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <deque>
#include <filesystem>
#include <limits>
#include <random>

#include "hpt/core/realtime.h"
#include "hpt/puma_alter/serial_port.h"

namespace hpt::puma_alter {
namespace {
constexpr TimeNs kStopCheckNs = 5 * kNsPerMs;
}  // namespace

std::span<const EnumName<FaultKind>> EnumNames(FaultKind) {
  static constexpr EnumName<FaultKind> kNames[] = {
      {FaultKind::kBadCrc, "bad_crc"},         {FaultKind::kDropStatus, "drop_status"},
      {FaultKind::kDelayStatus, "delay_status"}, {FaultKind::kGarbage, "garbage"},
      {FaultKind::kDropCorrection, "drop_correction"}, {FaultKind::kHangUp, "hang_up"}};
  return kNames;
}

std::span<const EnumName<LineWrites>> EnumNames(LineWrites) {
  static constexpr EnumName<LineWrites> kNames[] = {{LineWrites::kPerByte, "per_byte"},
                                                    {LineWrites::kPerMessage, "per_message"}};
  return kNames;
}

std::span<const EnumName<PtyInput>> EnumNames(PtyInput) {
  static constexpr EnumName<PtyInput> kNames[] = {{PtyInput::kInject, "inject"}, {PtyInput::kMaster, "master"}};
  return kNames;
}

std::span<const EnumName<AlterEntry>> EnumNames(AlterEntry) {
  static constexpr EnumName<AlterEntry> kNames[] = {{AlterEntry::kLinkUp, "link_up"}, {AlterEntry::kHost, "host"}};
  return kNames;
}

std::span<const EnumName<ApplyAt>> EnumNames(ApplyAt) {
  static constexpr EnumName<ApplyAt> kNames[] = {{ApplyAt::kDeadline, "deadline"}, {ApplyAt::kArrival, "arrival"}};
  return kNames;
}

Status FaultSpec::Validate() const {
  ConfigProblems p;
  p.Check(cycle >= 0, "cycle", ValueToString(cycle) + " must be >= 0");
  p.Check(count >= 1, "count", ValueToString(count) + " must be >= 1");
  p.Check(delay_ms >= 0, "delay_ms", ValueToString(delay_ms) + " must be >= 0");
  p.Check(garbage_bytes >= 1, "garbage_bytes", ValueToString(garbage_bytes) + " must be >= 1");
  p.Check(duration_ms >= 0, "duration_ms", ValueToString(duration_ms) + " must be >= 0");
  return p.ToStatus("fault");
}

Status EmulatorConfig::Validate() const {
  ConfigProblems p;
  p.Merge("controller", controller.Validate());
  p.Merge("ddcmp", ddcmp.Validate());
  p.Check(realtime_priority >= 0 && realtime_priority <= 99, "realtime_priority", ValueToString(realtime_priority) + " is outside 0..99");
  p.Check(max_status_delay_ms >= 0, "max_status_delay_ms", ValueToString(max_status_delay_ms) + " must be >= 0");
  p.Check(spin_us >= 0 && spin_us <= 5000, "spin_us", ValueToString(spin_us) + " is outside 0..5000");
  p.Check(cpu >= -1, "cpu", ValueToString(cpu) + " must be -1 (any) or a CPU number >= 0");
  p.Check(sample_lead_ms >= 0 && sample_lead_ms <= 14, "sample_lead_ms", ValueToString(sample_lead_ms) + " is outside 0..14");
  for (std::size_t i = 0; i < faults.size(); ++i) p.Merge("faults[" + std::to_string(i) + "]", faults[i].Validate());
  return p.ToStatus("PUMA emulator");
}

struct PumaEmulator::Impl {
  struct OutByte {
    std::uint8_t b;
    TimeNs due;
    bool last;                  // last byte of its message
    std::int64_t status_cycle;  // the STATUS this byte ends, -1 otherwise
  };
  struct Arrived {
    AlterCorrection c;
    TimeNs arrival;  // last byte in, by the line model
    TimeNs read_ns;  // when the emulator read the first bytes of its batch
  };

  EmulatorConfig cfg;
  AlterController ctl;
  DdcmpLink link;
  DdcmpStreamDecoder decoder;
  int master = -1;
  int held_slave = -1;
  bool peer = false;  // master is a connected stream descriptor, not a pty
  bool inject = false;  // hand output to the slave's line discipline (TIOCSTI) instead of the master
  StatusWriteObserver on_status_write;
  std::string slave_path;
  TimeNs char_ns = 0;
  TimeNs tx_free_ns = 0;  // when the output line is free (virtual)
  TimeNs rx_free_ns = 0;  // when the input line finished its last byte (virtual)
  std::deque<OutByte> out;
  std::vector<Arrived> arrived;
  TimeNs hangup_until_ns = 0;
  bool line_down = false;
  int drop_corrections = 0;
  std::mt19937_64 rng;
  std::vector<FaultSpec> faults;
  std::int64_t alter_cycle = 0;      // cycles since start
  bool was_running = false;
  // The STATUS sampled for the next cycle (sample_lead_ms before it starts).
  bool sampled = false;
  AlterStatus sampled_status;
  TimeNs sampled_ns = 0;
  std::uint64_t entered_starts = 0;  // link start-ups for which the program entered ALTER
  std::atomic<bool> enter_requested{false};
  std::atomic<bool> leave_requested{false};

  mutable std::mutex mu;  // guards snap and injected
  EmulatorSnapshot snap;
  std::vector<FaultSpec> injected;

  Impl(const EmulatorConfig& c, AlterController controller)
      : cfg(c), ctl(std::move(controller)), link(c.ddcmp), decoder(static_cast<std::size_t>(c.ddcmp.max_data_bytes)), rng(c.seed), faults(c.faults) {
    char_ns = CharTimeNs(cfg.controller.profile.baud_bps);
    inject = c.pty_input == PtyInput::kInject;
    snap.joints = ctl.joints();
    snap.X_W_F = ctl.X_W_F();
    snap.in_alter = ctl.in_alter();
  }

  ~Impl() { CloseLine(); }

  Status OpenLine() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (master < 0) return MakeError(ErrorCode::kIoError, std::string("posix_openpt failed: ") + std::strerror(errno));
    if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
      return MakeError(ErrorCode::kIoError, std::string("grantpt/unlockpt failed: ") + std::strerror(errno));
    }
    char name[128];
    if (::ptsname_r(master, name, sizeof(name)) != 0) return MakeError(ErrorCode::kIoError, "ptsname_r failed");
    slave_path = name;
    held_slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (held_slave < 0) return MakeError(ErrorCode::kIoError, "cannot open pty slave " + slave_path + ": " + std::strerror(errno));
    termios t{};
    if (::tcgetattr(held_slave, &t) == 0) {
      ::cfmakeraw(&t);
      ::tcsetattr(held_slave, TCSANOW, &t);
    }
    if (!cfg.link_path.empty()) {
      const std::string tmp = cfg.link_path + ".tmp" + std::to_string(::getpid());
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      std::filesystem::create_symlink(slave_path, tmp, ec);
      if (!ec) std::filesystem::rename(tmp, cfg.link_path, ec);
      if (ec) return MakeError(ErrorCode::kIoError, "cannot link " + cfg.link_path + " -> " + slave_path + ": " + ec.message());
    }
    std::lock_guard<std::mutex> lock(mu);
    snap.slave_path = slave_path;
    return Ok();
  }

  void CloseLine() {
    if (held_slave >= 0) ::close(held_slave);
    if (master >= 0) ::close(master);
    held_slave = master = -1;
  }

  void Enqueue(const std::vector<std::uint8_t>& bytes, TimeNs now, TimeNs extra_delay = 0, std::int64_t status_cycle = -1) {
    if (line_down || bytes.empty()) return;
    TimeNs t = std::max(now + extra_delay, tx_free_ns);
    for (std::uint8_t b : bytes) {
      t += cfg.pace_line ? char_ns : 0;
      out.push_back(OutByte{b, t, false, -1});
    }
    out.back().last = true;
    out.back().status_cycle = status_cycle;
    tx_free_ns = t;
  }

  // When the next write is due: the front byte per_byte, the end of the front message per_message.
  TimeNs NextWriteDue() const {
    if (out.empty()) return kNever;
    if (cfg.line_writes == LineWrites::kPerByte) return out.front().due;
    for (const OutByte& o : out) {
      if (o.last) return o.due;
    }
    return out.back().due;
  }

  // Writes every byte that is due. per_byte wakes for each byte; per_message wakes for the end
  // of each message (NextWriteDue) and, being awake, sends whatever is due by then: waking
  // spin_us early sends the due head of the message in one hand-over, and the spin to the last
  // byte sends the few bytes that fall due meanwhile. Reports the STATUS whose last byte went out.
  void Flush(TimeNs now) {
    std::uint8_t buf[512];
    while (!out.empty() && out.front().due <= now) {
      std::size_t n = 0;
      StatusWrite done{-1, 0, 0, 0};
      while (n < sizeof(buf) && !out.empty() && out.front().due <= now) {
        const OutByte o = out.front();
        buf[n++] = o.b;
        out.pop_front();
        if (o.status_cycle >= 0) {
          done = StatusWrite{o.status_cycle, o.due, 0, 0};
          for (const auto& [c, at] : status_sampled_ns) {
            if (c == o.status_cycle) done.sampled_ns = at;
          }
        }
      }
      Send(buf, n);
      if (done.cycle >= 0 && on_status_write) {
        done.written_ns = MonotonicNowNs();
        on_status_write(done);
      }
    }
  }

  // Hands bytes to the host. Injected into the slave's line discipline (TIOCSTI on the held
  // slave) they are in the host's input queue when the call returns; written to the master they
  // wait for the kernel's flip-buffer worker, a normal-priority thread that a loaded machine runs
  // milliseconds late. Injection needs CAP_SYS_ADMIN; refused once, the master is used from then.
  void Send(const std::uint8_t* buf, std::size_t n) {
    std::size_t done = 0;
    if (inject && !peer && held_slave >= 0) {
      for (; done < n; ++done) {
        if (::ioctl(held_slave, TIOCSTI, &buf[done]) != 0) {
          const int err = errno;
          inject = false;
          std::fprintf(stderr,
                       "puma_sim: pty_input inject refused (TIOCSTI: %s; needs CAP_SYS_ADMIN): writing to the pty master, "
                       "whose bytes reach the host through the kernel's flip-buffer worker (set pty_input: master to "
                       "silence this)\n",
                       std::strerror(err));
          break;
        }
      }
    }
    if (done < n && master >= 0) {
      // A full tty buffer (nobody reading the slave) drops the bytes, as a UART would.
      const ssize_t w = ::write(master, buf + done, n - done);
      (void)w;
    }
  }

  void ReadInput(TimeNs now) {
    if (master < 0) return;
    std::uint8_t buf[512];
    std::vector<DecodeEvent> events;
    std::vector<std::uint8_t> tx;
    std::vector<std::vector<std::uint8_t>> delivered;
    for (;;) {
      const ssize_t n = ::read(master, buf, sizeof(buf));
      if (n <= 0) break;
      for (ssize_t i = 0; i < n; ++i) {
        rx_free_ns = std::max(now, rx_free_ns) + (cfg.pace_line ? char_ns : 0);
        events.clear();
        decoder.Push(buf[i], &events);
        for (const DecodeEvent& e : events) {
          delivered.clear();
          link.OnEvent(e, now, &tx, &delivered);
          for (const auto& payload : delivered) {
            auto c = DecodeCorrection(payload);
            if (c) arrived.push_back(Arrived{*c, rx_free_ns, now});
            // A host answering far more often than the cycle: keep the newest only.
            if (arrived.size() > 32) arrived.erase(arrived.begin());
          }
        }
      }
    }
    if (!tx.empty()) Enqueue(tx, now);
  }

  void TakeInjected() {
    std::lock_guard<std::mutex> lock(mu);
    for (FaultSpec f : injected) {
      if (f.cycle < 0) f.cycle = alter_cycle;
      faults.push_back(f);
    }
    injected.clear();
  }

  void HangUp(TimeNs now, double duration_ms) {
    CloseLine();
    line_down = true;
    out.clear();
    link.Halt();
    decoder.Reset();
    hangup_until_ns = now + static_cast<TimeNs>(duration_ms * 1e6);
    std::lock_guard<std::mutex> lock(mu);
    ++snap.hangups;
  }

  // A cycle whose CORRECTION is awaited: its echo and deadline.
  struct Pending {
    std::int64_t cycle;
    std::uint16_t echo;
    TimeNs deadline;
    TimeNs status_end;
  };
  std::deque<Pending> pending;
  std::deque<std::pair<std::int64_t, TimeNs>> status_sampled_ns;  // cycle, sampling instant

  // Ends every awaited cycle that can be ended now: with its CORRECTION once that has fully
  // arrived (by the line model) before the deadline, or as a miss once the deadline passed.
  // Returns the cycles ended, for the observer.
  // With apply_at deadline a cycle ends only at its deadline (its CORRECTION is applied then),
  // and only cycles whose deadline is at most `until` are ended.
  void EvaluateDue(TimeNs now, TimeNs until, std::vector<std::pair<std::int64_t, CycleReport>>* ended) {
    const bool at_deadline = cfg.apply_at == ApplyAt::kDeadline;
    while (!pending.empty()) {
      const Pending p = pending.front();
      if (at_deadline && (now < p.deadline || p.deadline > until)) return;
      std::optional<AlterCorrection> valid;
      bool waiting = false;
      std::uint64_t late = 0, stale = 0;
      for (auto it = arrived.begin(); it != arrived.end();) {
        const bool older = static_cast<std::int16_t>(it->c.cycle - p.echo) < 0;
        if (older) {
          ++stale;
          it = arrived.erase(it);
          continue;
        }
        if (it->c.cycle != p.echo) {
          ++it;
          continue;
        }
        if (it->arrival <= p.deadline && it->arrival > now) {
          waiting = true;  // still on the line: decide when its last byte is in
          ++it;
          continue;
        }
        const TimeNs margin = p.deadline - it->arrival;
        {
          std::lock_guard<std::mutex> lock(mu);
          if (snap.margin_count == 0 || margin < snap.min_margin_ns) snap.min_margin_ns = margin;
          snap.sum_margin_ns += static_cast<double>(margin);
          ++snap.margin_count;
          if (margin < 0) {
            snap.late_log.push_back({p.cycle, margin, it->read_ns - p.status_end});
            if (snap.late_log.size() > 32) snap.late_log.erase(snap.late_log.begin());
          }
        }
        if (margin < 0) {
          ++late;
        } else {
          valid = it->c;
        }
        it = arrived.erase(it);
      }
      {
        std::lock_guard<std::mutex> lock(mu);
        snap.corrections_late += late;
        snap.corrections_stale += stale;
      }
      if (!valid && (waiting || now < p.deadline)) return;
      pending.pop_front();
      if (valid && drop_corrections > 0) {
        --drop_corrections;
        valid.reset();
      }
      const CycleReport report = ctl.EndCycle(valid);
      std::lock_guard<std::mutex> lock(mu);
      snap.cycle = p.cycle;
      snap.joints = ctl.joints();
      snap.X_W_F = ctl.X_W_F();
      snap.in_alter = ctl.in_alter();
      snap.error = ctl.error();
      snap.consecutive_missed = ctl.consecutive_missed();
      snap.total_missed = ctl.total_missed();
      if (report.missed) ++snap.all_missed;
      if (report.moved) ++snap.moves;
      if (report.refused) {
        ++snap.refusals;
        snap.last_refusal = report.refusal;
      }
      if (report.clamped) ++snap.clamps;
      if (report.held) ++snap.holds;
      if (report.entered) ++snap.entries;
      if (valid) ++snap.corrections_valid;
      ended->emplace_back(p.cycle, report);
    }
  }

  // The program: the console's requests, and with alter_entry link_up the entry at the first
  // cycle of each link session (before its STATUS is sampled).
  void Program() {
    bool entered = false;
    if (leave_requested.exchange(false)) ctl.Leave();
    if (enter_requested.exchange(false)) entered = ctl.Enter() || entered;
    const std::uint64_t starts = link.counters().starts_completed;
    if (cfg.alter_entry == AlterEntry::kLinkUp && link.running() && !line_down && starts != entered_starts) {
      entered_starts = starts;
      entered = ctl.Enter() || entered;
    }
    std::lock_guard<std::mutex> lock(mu);
    if (entered) {
      ++snap.entries;
      ++snap.program_entries;
    }
    snap.in_alter = ctl.in_alter();
    snap.error = ctl.error();
    snap.consecutive_missed = ctl.consecutive_missed();
  }

  // Samples the arm for the next STATUS at `t` (grid time: its start less sample_lead_ms).
  void Sample(TimeNs t) {
    Program();
    sampled_status = ctl.MakeStatus(0);
    sampled_ns = t;
    sampled = true;
  }

  // Starts cycle k at the grid time t: faults, then STATUS k.
  void StartCycle(TimeNs t, TimeNs now) {
    TakeInjected();
    bool bad_crc = false, drop = false;
    TimeNs delay = 0;
    int garbage = 0;
    for (auto it = faults.begin(); it != faults.end();) {
      if (it->cycle != alter_cycle) {
        ++it;
        continue;
      }
      switch (it->kind) {
        case FaultKind::kBadCrc: bad_crc = true; break;
        case FaultKind::kDropStatus: drop = true; break;
        case FaultKind::kDelayStatus: delay = static_cast<TimeNs>(it->delay_ms * 1e6); break;
        case FaultKind::kGarbage: garbage = it->garbage_bytes; break;
        case FaultKind::kDropCorrection: drop_corrections += it->count; break;
        case FaultKind::kHangUp: HangUp(now, it->duration_ms); break;
      }
      it = faults.erase(it);
    }
    const auto echo = static_cast<std::uint16_t>(alter_cycle & 0xFFFF);
    bool sent = false, skipped = false;
    std::vector<std::uint8_t> tx;
    if (link.running() && !line_down) {
      // Two STATUS messages without an acknowledgement: one was lost (the host answers every
      // STATUS it receives), so ask now rather than after the reply timer. One unacknowledged
      // STATUS only means its CORRECTION is on its way; asking then would load a full line.
      if (link.unacked() >= 2) link.SendRep(now, &tx);
      if (!tx.empty()) {
        Enqueue(tx, t);
        tx.clear();
      }
      if (garbage > 0) {
        std::vector<std::uint8_t> g(static_cast<std::size_t>(garbage));
        for (auto& b : g) b = static_cast<std::uint8_t>(rng() & 0xFFu);
        Enqueue(g, t);
      }
      const TimeNs start = std::max(t + delay, tx_free_ns);
      if (start - t > static_cast<TimeNs>(cfg.max_status_delay_ms * 1e6)) {
        skipped = true;
      } else {
        std::vector<std::uint8_t> payload;
        if (!sampled) Sample(t);
        AlterStatus status = sampled_status;
        status.cycle = echo;
        EncodeStatus(status, &payload);
        status_sampled_ns.push_back({alter_cycle, sampled_ns});
        if (status_sampled_ns.size() > 8) status_sampled_ns.pop_front();
        if (link.SendData(payload, now, &tx)) {
          if (bad_crc) tx[8 + 5] ^= 0x5Au;  // a data byte: the data CRC fails, the header is fine
          TimeNs end = start + LineTimeNs(static_cast<int>(tx.size()), cfg.controller.profile.baud_bps);
          if (!drop) {
            Enqueue(tx, t, delay, alter_cycle);
            end = tx_free_ns;
          }
          pending.push_back(Pending{alter_cycle, echo, end + ctl.config().profile.DeadlineNs(), end});
          sent = true;
        }
      }
    }
    // No STATUS this cycle: no exchange is possible, the cycle ends (a miss in ALTER) at once.
    if (!sent) pending.push_back(Pending{alter_cycle, echo, t, t});
    sampled = false;
    ++alter_cycle;
    std::lock_guard<std::mutex> lock(mu);
    if (sent) ++snap.statuses_sent;
    if (skipped) ++snap.statuses_skipped;
  }

  void UpdateLinkSnapshot() {
    std::lock_guard<std::mutex> lock(mu);
    snap.link_running = link.running();
    snap.naks_sent = link.counters().naks_sent;
    snap.naks_received = link.counters().naks_received;
    snap.retransmissions = link.counters().retransmissions;
    snap.unacked_dropped = link.counters().dropped_unacked;
  }
};

PumaEmulator::PumaEmulator(const EmulatorConfig& config, AlterController controller)
    : impl_(std::make_unique<Impl>(config, std::move(controller))) {}

PumaEmulator::~PumaEmulator() = default;

Expected<std::unique_ptr<PumaEmulator>> PumaEmulator::Create(const EmulatorConfig& config) {
  HPT_TRY(config.Validate());
  HPT_ASSIGN_OR_RETURN(AlterController ctl, AlterController::Create(config.controller));
  std::unique_ptr<PumaEmulator> emu(new PumaEmulator(config, std::move(ctl)));
  HPT_TRY(emu->impl_->OpenLine());
  return emu;
}

Expected<std::unique_ptr<PumaEmulator>> PumaEmulator::CreateOnPeer(const EmulatorConfig& config, int fd) {
  if (fd < 0) return MakeError(ErrorCode::kInvalidArgument, "PUMA emulator peer: descriptor " + std::to_string(fd) + " is not open");
  HPT_TRY(config.Validate());
  ConfigProblems p;
  p.Check(config.link_path.empty(), "link_path", "'" + config.link_path + "' cannot be linked: a peer descriptor has no device");
  for (std::size_t i = 0; i < config.faults.size(); ++i) {
    p.Check(config.faults[i].kind != FaultKind::kHangUp, "faults[" + std::to_string(i) + "].kind",
            "hang_up needs a pty to reopen, not a peer descriptor");
  }
  HPT_TRY(p.ToStatus("PUMA emulator on a peer"));
  HPT_ASSIGN_OR_RETURN(AlterController ctl, AlterController::Create(config.controller));
  std::unique_ptr<PumaEmulator> emu(new PumaEmulator(config, std::move(ctl)));
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    return MakeError(ErrorCode::kInvalidArgument, "PUMA emulator peer: descriptor " + std::to_string(fd) + ": " + std::strerror(errno));
  }
  emu->impl_->master = fd;
  emu->impl_->peer = true;
  return emu;
}

void PumaEmulator::SetStatusWriteObserver(StatusWriteObserver observer) { impl_->on_status_write = std::move(observer); }

std::string PumaEmulator::device_path() const {
  return impl_->cfg.link_path.empty() ? impl_->slave_path : impl_->cfg.link_path;
}

void PumaEmulator::InjectFault(FaultSpec fault) {
  if (impl_->peer && fault.kind == FaultKind::kHangUp) {
    std::fprintf(stderr, "puma_sim: hang_up ignored: a peer descriptor cannot be reopened\n");
    return;
  }
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->injected.push_back(fault);
}

void PumaEmulator::RequestEnter() { impl_->enter_requested = true; }
void PumaEmulator::RequestLeave() { impl_->leave_requested = true; }

EmulatorSnapshot PumaEmulator::Snapshot() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->snap;
}

void PumaEmulator::Run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  EnterRealtime("puma_sim", m.cfg.realtime_priority, m.cfg.lock_memory, m.cfg.cpu);
  // The absolute timer of every wait: an event at t wakes the loop at t - spin on the grid of
  // CLOCK_MONOTONIC (no relative sleep computed from a clock read that may itself be late).
  const int timer = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (timer < 0) std::fprintf(stderr, "puma_sim: timerfd_create failed (%s), waiting with relative timeouts\n", std::strerror(errno));
  const TimeNs spin_ns = static_cast<TimeNs>(m.cfg.spin_us * 1e3);
  const TimeNs cycle_ns = m.ctl.config().profile.CycleNs();
  const TimeNs lead_ns = static_cast<TimeNs>(m.cfg.sample_lead_ms * 1e6);
  TimeNs next_cycle = MonotonicNowNs() + cycle_ns;
  std::uint64_t restarts = 0;
  std::vector<std::pair<std::int64_t, CycleReport>> ended;
  while (!stop.load(std::memory_order_relaxed)) {
    TimeNs now = MonotonicNowNs();
    if (m.line_down && now >= m.hangup_until_ns) {
      m.line_down = false;
      if (Status s = m.OpenLine(); !s) {
        std::fprintf(stderr, "puma_sim: %s\n", s.error().message.c_str());
        m.line_down = true;
        m.hangup_until_ns = now + 100 * kNsPerMs;
      }
    }
    // Input first, so that a CORRECTION read now is judged in the cycle it belongs to.
    m.ReadInput(now);
    ended.clear();
    if (m.cfg.apply_at == ApplyAt::kDeadline) {
      // The events due by now in their order on the grid (a loop woken late still samples,
      // starts and applies in the controller's order): sampling, cycle start, deadlines.
      for (;;) {
        const TimeNs t_sample = m.sampled ? kNever : next_cycle - lead_ns;
        const TimeNs t_apply = m.pending.empty() ? kNever : m.pending.front().deadline;
        const TimeNs t = std::min({t_sample, next_cycle, t_apply});
        if (t > now) break;
        if (t == t_apply) {
          m.EvaluateDue(now, t_apply, &ended);
        } else if (t == t_sample) {
          m.Sample(t_sample);
        } else {
          m.StartCycle(next_cycle, now);
          next_cycle += cycle_ns;
          if (now - next_cycle > 10 * cycle_ns) next_cycle = now + cycle_ns;  // suspended: resume the grid
        }
      }
    } else {
      m.EvaluateDue(now, now, &ended);
      if (!m.sampled && now >= next_cycle - lead_ns) m.Sample(next_cycle - lead_ns);
      if (now >= next_cycle) {
        m.StartCycle(next_cycle, now);
        next_cycle += cycle_ns;
        if (now - next_cycle > 10 * cycle_ns) next_cycle = now + cycle_ns;  // suspended: resume the grid
      }
    }
    if (observer_ && !ended.empty()) {
      const EmulatorSnapshot snap = Snapshot();
      for (const auto& [cycle, report] : ended) observer_(cycle, report, snap);
    }
    std::vector<std::uint8_t> tx;
    m.link.Poll(now, &tx);
    if (!tx.empty()) m.Enqueue(tx, now);
    m.Flush(now);
    if (m.link.running() && !m.was_running) ++restarts;
    m.was_running = m.link.running();
    if (!m.link.running()) m.tx_free_ns = std::max(m.tx_free_ns, TimeNs{0});
    m.UpdateLinkSnapshot();
    {
      std::lock_guard<std::mutex> lock(m.mu);
      m.snap.link_restarts = restarts;
    }
    // Sleep until the next absolute event: cycle tick, write due, link timer, deadline, or the
    // stop check. Only writes are time-critical (the host sees them; everything else is computed
    // on the grid or the line model, so waking late there changes nothing): the loop wakes
    // spin_us before a write and spins to it, since waking from a sleep can itself be late by
    // hundreds of microseconds on a loaded machine.
    const TimeNs write_due = m.NextWriteDue();
    TimeNs wake = std::min(m.sampled ? next_cycle : next_cycle - lead_ns, now + kStopCheckNs);
    wake = std::min(wake, m.link.NextTimerNs());
    if (m.line_down) wake = std::min(wake, m.hangup_until_ns);
    if (!m.pending.empty()) wake = std::min(wake, m.pending.front().deadline);
    // A CORRECTION still on the line is decided when its last byte is in (one already in waits
    // for its cycle and needs no wake-up).
    for (const auto& a : m.arrived) {
      if (a.arrival > now) wake = std::min(wake, a.arrival);
    }
    now = MonotonicNowNs();
    if (wake <= now || write_due - now <= spin_ns) continue;  // due now, or spinning to a write
    const TimeNs at = std::min(wake, write_due - spin_ns);
    pollfd p[2] = {{m.master, POLLIN, 0}, {timer, POLLIN, 0}};
    const nfds_t nfds = m.master >= 0 ? 2 : 1;
    pollfd* first = m.master >= 0 ? &p[0] : &p[1];
    if (timer >= 0) {
      itimerspec its{};
      its.it_value.tv_sec = static_cast<time_t>(at / kNsPerSecond);
      its.it_value.tv_nsec = static_cast<long>(at % kNsPerSecond);
      ::timerfd_settime(timer, TFD_TIMER_ABSTIME, &its, nullptr);
      ::ppoll(first, nfds, nullptr, nullptr);
      std::uint64_t expirations = 0;
      const ssize_t r = ::read(timer, &expirations, sizeof(expirations));
      (void)r;
    } else {
      const TimeNs left = at - now;
      timespec ts{static_cast<time_t>(left / kNsPerSecond), static_cast<long>(left % kNsPerSecond)};
      ::ppoll(first, nfds - 1, &ts, nullptr);
    }
  }
  if (timer >= 0) ::close(timer);
}

}  // namespace hpt::puma_alter
