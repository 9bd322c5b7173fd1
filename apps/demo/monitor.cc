#include "monitor.h"

#include <cmath>

#include "hpt/framework/msg_conversions.h"
#include "hpt/framework/topics.h"

namespace hpt::demo {

using framework::PoseFromMsg;

Expected<std::unique_ptr<SessionMonitor>> SessionMonitor::Create(std::shared_ptr<framework::Participant> participant) {
  std::unique_ptr<SessionMonitor> m(new SessionMonitor());
  m->participant_ = participant;
  SessionMonitor* self = m.get();
  namespace t = framework::topics;
  using framework::SampleMeta;
  HPT_ASSIGN_OR_RETURN(m->robot_, participant->CreateSubscriber<msg::RobotState>(
                                      t::kRobotState, [self](const msg::RobotState& s, const SampleMeta&) {
                                        std::lock_guard<std::mutex> lock(self->mu_);
                                        self->data_.robot.push_back({s.header().stamp_ns(), s.cycle(), s.flags(), PoseFromMsg(s.w_f())});
                                      }));
  // The truth's history too: the monitor may match the world after the session began.
  const framework::EndpointOptions history = framework::LateReaderHistory(t::kSimTruthHistory);
  HPT_ASSIGN_OR_RETURN(m->truth_, participant->CreateSubscriber<msg::SimTruth>(
                                      t::kSimTruth, [self](const msg::SimTruth& s, const SampleMeta&) {
                                        std::lock_guard<std::mutex> lock(self->mu_);
                                        self->data_.truth.push_back({s.header().stamp_ns(), PoseFromMsg(s.w_g()), PoseFromMsg(s.w_p()), s.done()});
                                      }, history));
  HPT_ASSIGN_OR_RETURN(m->tob_, participant->CreateSubscriber<msg::TobState>(
                                    t::kTobState, [self](const msg::TobState& s, const SampleMeta&) {
                                      const TimeNs rx = MonotonicNowNs();
                                      std::lock_guard<std::mutex> lock(self->mu_);
                                      self->data_.tob.push_back({s.header().stamp_ns(), rx, s.status(), s.sources_seen()});
                                    }));
  HPT_ASSIGN_OR_RETURN(m->screw_, participant->CreateSubscriber<msg::FlangeScrew>(
                                      t::kFlangeScrew, [self](const msg::FlangeScrew& s, const SampleMeta&) {
                                        const TimeNs rx = MonotonicNowNs();
                                        std::lock_guard<std::mutex> lock(self->mu_);
                                        self->data_.screws.push_back({s.header().stamp_ns(), rx});
                                      }));
  HPT_ASSIGN_OR_RETURN(m->corrections_, participant->CreateSubscriber<msg::CorrectionReport>(
                                            t::kRobotCorrection, [self](const msg::CorrectionReport& c, const SampleMeta&) {
                                              std::lock_guard<std::mutex> lock(self->mu_);
                                              self->data_.corrections.push_back({c.header().stamp_ns(), c.status_stamp_ns(),
                                                                                 c.command_stamp_ns(), c.wait_ns(), c.kind(),
                                                                                 c.same_cycle()});
                                            }));
  HPT_ASSIGN_OR_RETURN(m->status_, participant->CreateSubscriber<msg::ControllerStatus>(
                                       t::kControllerStatus, [self](const msg::ControllerStatus& s, const SampleMeta&) {
                                         const auto& e = s.error_f();
                                         StatusSample x;
                                         x.stamp_ns = s.header().stamp_ns();
                                         x.mode = s.mode();
                                         x.position_error_mm = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
                                         x.rotation_error_deg = std::sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]);
                                         std::lock_guard<std::mutex> lock(self->mu_);
                                         self->data_.status.push_back(x);
                                       }));
  HPT_ASSIGN_OR_RETURN(m->points_, participant->CreateSubscriber<msg::PathPoint>(
                                       t::kPathPoint, [self](const msg::PathPoint& s, const SampleMeta&) {
                                         std::lock_guard<std::mutex> lock(self->mu_);
                                         self->data_.points.push_back({s.index(), s.header().stamp_ns(), s.sources_seen(), s.frames_used(),
                                                                        {s.kept_stamps_ns().begin(), s.kept_stamps_ns().end()}});
                                       }));
  HPT_ASSIGN_OR_RETURN(m->set_points_, participant->CreateSubscriber<msg::PathSetPoint>(
                                           t::kPathSetPoint, [self](const msg::PathSetPoint& s, const SampleMeta&) {
                                             const TimeNs rx = MonotonicNowNs();
                                             std::lock_guard<std::mutex> lock(self->mu_);
                                             self->data_.set_points.push_back({rx, s.index(), s.move()});
                                           }));
  // The robot host's clock. Optional: a participant whose role may not ask (a secured viewer)
  // reports the stamps as they are.
  framework::ClockSyncClientConfig cc;
  cc.period_ms = 100;
  cc.server_id = framework::kAdapterClockServerId;
  if (auto c = framework::ClockSyncClient::Create(participant, cc)) m->clock_ = std::move(*c);
  return m;
}

MonitorData SessionMonitor::Snapshot() const {
  std::optional<ClockOffset> o;
  if (clock_) o = clock_->Estimate();
  std::lock_guard<std::mutex> lock(mu_);
  MonitorData d = data_;
  d.robot_clock = o;
  if (!o) return d;
  // The robot side's stamps on this host's clock.
  for (auto& r : d.robot) r.stamp_ns = o->RemoteToLocal(r.stamp_ns);
  for (auto& c : d.corrections) {
    c.sent_ns = o->RemoteToLocal(c.sent_ns);
    c.status_ns = o->RemoteToLocal(c.status_ns);
    if (c.command_stamp_ns != 0) c.command_stamp_ns = o->RemoteToLocal(c.command_stamp_ns);
  }
  for (auto& s : d.screws) s.capture_ns = o->RemoteToLocal(s.capture_ns);
  return d;
}

SessionMonitor::Progress SessionMonitor::Now() const {
  std::lock_guard<std::mutex> lock(mu_);
  Progress p;
  p.robot_states = data_.robot.size();
  p.points = data_.points.size();
  p.set_points = data_.set_points.size();
  p.tob_states = data_.tob.size();
  if (!data_.robot.empty()) {
    p.cycle = data_.robot.back().cycle;
    p.flags = data_.robot.back().flags;
  }
  if (!data_.tob.empty()) p.sources = data_.tob.back().sources;
  if (!data_.status.empty()) {
    p.mode = data_.status.back().mode;
    p.position_error_mm = data_.status.back().position_error_mm;
  }
  if (!data_.truth.empty()) p.truth_done = data_.truth.back().done;
  return p;
}

}  // namespace hpt::demo
