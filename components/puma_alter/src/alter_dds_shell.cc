#include "hpt/puma_alter/alter_dds_shell.h"

#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"

#include <cstdio>
#include <type_traits>

namespace hpt::puma_alter {

msg::RobotState ToMessage(const RobotStateSample& s, std::uint32_t source_id) {
  msg::RobotState m;
  m.header().stamp_ns(s.stamp_ns);
  m.header().seq(s.seq);
  m.header().source_id(source_id);
  m.header().frame_id(1);  // W
  m.cycle(s.cycle);
  m.flags(s.flags);
  m.missed_cycles(s.missed_cycles);
  m.total_missed(s.total_missed);
  for (std::size_t i = 0; i < 6; ++i) m.joints_deg()[i] = s.joints_deg[i];
  m.w_f().x_mm(s.w_f.x_mm);
  m.w_f().y_mm(s.w_f.y_mm);
  m.w_f().z_mm(s.w_f.z_mm);
  m.w_f().yaw_deg(s.w_f.yaw_deg);
  m.w_f().pitch_deg(s.w_f.pitch_deg);
  m.w_f().roll_deg(s.w_f.roll_deg);
  return m;
}

msg::CorrectionReport ToMessage(const CorrectionSample& c, std::uint32_t source_id) {
  const AdapterCycle& cyc = c.cycle_result;
  const AlterCorrection& k = cyc.correction;
  msg::CorrectionReport m;
  m.header().stamp_ns(c.sent_ns);
  m.header().seq(cyc.state.seq);
  m.header().source_id(source_id);
  m.header().frame_id(k.tool_frame ? 2 : 1);  // F or W
  m.cycle(c.cycle);
  if (k.enter) {
    m.kind(msg::kCorrectionEnter);
  } else if (k.leave) {
    m.kind(msg::kCorrectionLeave);
  } else if (cyc.stale_command) {
    m.kind(msg::kCorrectionStale);
  } else if (!cyc.command_used) {
    m.kind(msg::kCorrectionZero);
  } else {
    m.kind(cyc.set_point ? msg::kCorrectionSetPoint : msg::kCorrectionScrew);
  }
  m.same_cycle(cyc.same_cycle);
  m.status_stamp_ns(cyc.state.stamp_ns);
  m.command_stamp_ns(cyc.command_capture_ns);
  m.command_received_ns(cyc.command_received_ns);
  m.wait_ns(c.wait_ns);
  for (int i = 0; i < 3; ++i) {
    m.d_mm()[i] = k.d_mm[i];
    m.r_deg()[i] = k.r_deg[i];
  }
  return m;
}

static_assert(std::is_same_v<CommandSource, framework::WriterGuid>, "a command's source is its writer's GUID");

ScrewCommand FromMessage(const msg::FlangeScrew& m, TimeNs received_ns, const CommandSource& source) {
  ScrewCommand c;
  c.source = source;
  c.world_frame = m.frame() == msg::kScrewWorld;
  c.v_mm_s = Eigen::Vector3d(m.v_mm_s()[0], m.v_mm_s()[1], m.v_mm_s()[2]);
  c.w_deg_s = Eigen::Vector3d(m.w_deg_s()[0], m.w_deg_s()[1], m.w_deg_s()[2]);
  c.received_ns = received_ns;
  c.capture_ns = m.header().stamp_ns();
  return c;
}

SetPointCommand FromMessage(const msg::PathSetPoint& m, TimeNs received_ns, const CommandSource& source) {
  SetPointCommand c;
  c.source = source;
  c.is_tool = true;
  c.index = m.index();
  c.X_W_target = framework::PoseFromMsg(m.w_t());
  c.received_ns = received_ns;
  c.status_ns = m.header().stamp_ns();
  return c;
}

void AlterDdsShell::LogRefusal(const std::string& topic, const char* kind, const CommandProblem& problem) {
  std::string line;
  {
    std::lock_guard<std::mutex> lock(log_mutex_);
    TopicLog& t = topic == screw_topic_ ? screw_log_ : set_point_log_;
    const TimeNs now = MonotonicNowNs();
    if (t.logged && now - t.last_ns < kRefusalLogIntervalNs) {
      ++t.suppressed;
      return;
    }
    line = "alter_adapter: refused a " + std::string(kind) + " on " + topic + " from writer " + ToString(problem.writer) +
           ": " + problem.ToString();
    if (t.suppressed > 0) line += "; " + std::to_string(t.suppressed) + " more refused on this topic since the last line";
    t.logged = true;
    t.last_ns = now;
    t.suppressed = 0;
  }
  log_(line);
}

Expected<std::unique_ptr<AlterDdsShell>> AlterDdsShell::Create(std::shared_ptr<framework::Participant> participant,
                                                               AdapterLink* link, const std::string& topic_suffix,
                                                               std::uint32_t source_id, LogSink log) {
  std::unique_ptr<AlterDdsShell> shell(new AlterDdsShell());
  shell->participant_ = participant;
  shell->log_ = log ? std::move(log) : LogSink([](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  framework::EndpointOpener open(*participant, topic_suffix);
  shell->screw_topic_ = open.Name(framework::topics::kFlangeScrew).name;
  shell->set_point_topic_ = open.Name(framework::topics::kPathSetPoint).name;
  AlterDdsShell* self = shell.get();
  // A writer that stops matching a command reader (deleted, its participant gone) releases its
  // latch in the adapter.
  framework::EndpointOptions command_options;
  command_options.on_writer_lost = [link](const framework::WriterGuid& g) { link->WriterGone(g); };
  HPT_TRY(open.Writer(framework::topics::kRobotState, &shell->state_pub_));
  HPT_TRY(open.Writer(framework::topics::kRobotCorrection, &shell->correction_pub_));
  HPT_TRY(open.Reader(
      framework::topics::kFlangeScrew, &shell->screw_sub_,
      [link, self](const msg::FlangeScrew& m, const framework::SampleMeta& meta) {
        if (auto problem = link->SetScrew(FromMessage(m, MonotonicNowNs(), meta.writer_guid))) {
          self->LogRefusal(self->screw_topic_, "screw", *problem);
        }
      },
      command_options));
  HPT_TRY(open.Reader(
      framework::topics::kPathSetPoint, &shell->set_point_sub_,
      [link, self](const msg::PathSetPoint& m, const framework::SampleMeta& meta) {
        if (auto problem = link->SetSetPoint(FromMessage(m, MonotonicNowNs(), meta.writer_guid))) {
          self->LogRefusal(self->set_point_topic_, "set point", *problem);
        }
      },
      command_options));
  shell->outbox_ = std::make_unique<OffThreadSink<Outgoing, kOutboxCapacity>>([self, source_id](const Outgoing& o) {
    if (const auto* s = std::get_if<RobotStateSample>(&o)) {
      if (self->state_pub_->Publish(ToMessage(*s, source_id))) ++self->published_;
    } else {
      (void)self->correction_pub_->Publish(ToMessage(std::get<CorrectionSample>(o), source_id));
    }
  });
  shell->link_ = link;
  auto* outbox = shell->outbox_.get();
  link->SetStateCallback([outbox](const RobotStateSample& s) { (void)outbox->Post(Outgoing(s)); });
  link->SetCorrectionCallback([outbox](const CorrectionSample& c) { (void)outbox->Post(Outgoing(c)); });
  return shell;
}

AlterDdsShell::~AlterDdsShell() {
  if (link_ != nullptr) {
    link_->SetStateCallback({});
    link_->SetCorrectionCallback({});
  }
  outbox_.reset();  // publishes what was posted, before the writers go
}

void AlterDdsShell::Flush() {
  if (outbox_) outbox_->Drain();
}

std::uint64_t AlterDdsShell::dropped() const { return outbox_ ? outbox_->dropped() : 0; }

}  // namespace hpt::puma_alter
