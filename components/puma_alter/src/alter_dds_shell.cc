#include "hpt/puma_alter/alter_dds_shell.h"

#include "hpt/framework/endpoint_opener.h"
#include "hpt/framework/msg_conversions.h"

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

ScrewCommand FromMessage(const msg::FlangeScrew& m, TimeNs received_ns) {
  ScrewCommand c;
  c.world_frame = m.frame() == msg::kScrewWorld;
  c.v_mm_s = Eigen::Vector3d(m.v_mm_s()[0], m.v_mm_s()[1], m.v_mm_s()[2]);
  c.w_deg_s = Eigen::Vector3d(m.w_deg_s()[0], m.w_deg_s()[1], m.w_deg_s()[2]);
  c.received_ns = received_ns;
  c.capture_ns = m.header().stamp_ns();
  return c;
}

SetPointCommand FromMessage(const msg::PathSetPoint& m, TimeNs received_ns) {
  SetPointCommand c;
  c.is_tool = true;
  c.index = m.index();
  c.X_W_target = framework::PoseFromMsg(m.w_t());
  c.received_ns = received_ns;
  c.status_ns = m.header().stamp_ns();
  return c;
}

Expected<std::unique_ptr<AlterDdsShell>> AlterDdsShell::Create(std::shared_ptr<framework::Participant> participant,
                                                               AdapterLink* link, const std::string& topic_suffix,
                                                               std::uint32_t source_id) {
  std::unique_ptr<AlterDdsShell> shell(new AlterDdsShell());
  shell->participant_ = participant;
  framework::EndpointOpener open(*participant, topic_suffix);
  HPT_TRY(open.Writer(framework::topics::kRobotState, &shell->state_pub_));
  HPT_TRY(open.Writer(framework::topics::kRobotCorrection, &shell->correction_pub_));
  HPT_TRY(open.Reader(framework::topics::kFlangeScrew, &shell->screw_sub_,
                      [link](const msg::FlangeScrew& m, const framework::SampleMeta&) {
                        link->SetScrew(FromMessage(m, MonotonicNowNs()));
                      }));
  HPT_TRY(open.Reader(framework::topics::kPathSetPoint, &shell->set_point_sub_,
                      [link](const msg::PathSetPoint& m, const framework::SampleMeta&) {
                        link->SetSetPoint(FromMessage(m, MonotonicNowNs()));
                      }));
  AlterDdsShell* raw = shell.get();
  link->SetStateCallback([raw, source_id](const RobotStateSample& s) {
    if (raw->state_pub_->Publish(ToMessage(s, source_id))) ++raw->published_;
  });
  link->SetCorrectionCallback([raw, source_id](const CorrectionSample& c) { (void)raw->correction_pub_->Publish(ToMessage(c, source_id)); });
  return shell;
}

}  // namespace hpt::puma_alter
