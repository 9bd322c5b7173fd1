// The client's phase changes keep the operator's settings (apps/client/operator_settings.h): the
// real PBVS controller and path store over Fast DDS shared memory; an operator's request (as
// hpt_console sends) changes d_z, an offset and the recording delay; the settings the session
// then publishes for "recording on" and "recording off", composed from the components' reports,
// leave those values in effect. Without the reports the session file's values would come back.
#include <gtest/gtest.h>

#include "hpt/path_store/path_store_component.h"
#include "hpt/pbvs_controller/pbvs_component.h"
#include "hpt/testing/component_harness.h"
#include "operator_settings.h"

namespace hpt {
namespace {

using testing::AllMatched;
using testing::Collector;
using testing::ComponentHarness;
using testing::WaitUntil;

TEST(ClientOperatorSettingsTest, AnOperatorsValuesSurviveThePhaseChanges) {
  ComponentHarness h("client_settings");
  ASSERT_TRUE(h.ok());
  pbvs_controller::PbvsComponentConfig pc;
  pc.controller.zcamera_offset_mm = 600.0;
  auto* pbvs = h.Start<pbvs_controller::PbvsComponent>(pc);
  path_store::PathStoreComponentConfig sc;
  sc.recorder.recording_delay_cycles = 3;
  auto* store = h.Start<path_store::PathStoreComponent>(sc);
  ASSERT_NE(pbvs, nullptr);
  ASSERT_NE(store, nullptr);

  // The session's side (on the rig, as the client's own participant would be).
  client::OperatorSettings kept;
  ASSERT_TRUE(kept.Open(*h.rig, h.suffix));
  auto session_pub = h.Writer<msg::ControllerSettings>(framework::topics::kControllerSettings);
  auto operator_pub = h.Writer<msg::ControllerSettings>(framework::topics::kControllerSettings);
  ASSERT_TRUE(AllMatched(session_pub, operator_pub));
  ASSERT_TRUE(WaitUntil([&] { return kept.pbvs_report() && kept.store_report(); }))
      << "no report of the components' settings at their start";

  // The session file's values (what the client published at each phase before).
  msg::ControllerSettings file;
  file.zcamera_offset_mm(600.0);
  file.recording_delay_cycles(3);
  file.record_of(msg::kPathOfG);
  EXPECT_EQ(kept.Compose(file, false).zcamera_offset_mm(), 600.0);

  // The operator: d_z 550 mm, 4 mm along x, a delay of 5 cycles (all fields, as hpt_console composes them).
  msg::ControllerSettings op = kept.Compose(file, false);
  op.header().source_id(7);
  op.zcamera_offset_mm(550.0);
  op.offset_mm({4.0, 0.0, 0.0});
  op.recording_delay_cycles(5);
  ASSERT_TRUE((*operator_pub)->Publish(op));
  ASSERT_TRUE(WaitUntil([&] {
    return kept.pbvs_report()->zcamera_offset_mm() == 550.0 && kept.store_report()->recording_delay_cycles() == 5u;
  })) << "the components did not report the operator's values";

  // The phase changes: recording on, then off, each composed from the reports.
  for (const bool record : {true, false}) {
    const std::uint64_t pbvs_seq = kept.pbvs_report()->header().seq();
    const std::uint64_t store_seq = kept.store_report()->header().seq();
    ASSERT_TRUE((*session_pub)->Publish(kept.Compose(file, record)));
    ASSERT_TRUE(WaitUntil([&] {
      return kept.pbvs_report()->header().seq() > pbvs_seq && kept.store_report()->header().seq() > store_seq;
    })) << "no report after the phase change (record " << record << ")";
    const auto p = *kept.pbvs_report();
    const auto s = *kept.store_report();
    EXPECT_EQ(p.zcamera_offset_mm(), 550.0) << "record " << record;
    EXPECT_EQ(p.offset_mm()[0], 4.0) << "record " << record;
    EXPECT_EQ(s.recording_delay_cycles(), 5u) << "record " << record;
    EXPECT_EQ(s.record(), record);
  }
}

TEST(ClientOperatorSettingsTest, OnlyTheComponentsReportsCount) {
  client::OperatorSettings kept;
  msg::ControllerSettings file;
  file.zcamera_offset_mm(600.0);
  msg::ControllerSettings other;
  other.header().source_id(7);  // a request, not a report
  other.zcamera_offset_mm(10.0);
  kept.Take(other);
  EXPECT_EQ(kept.Compose(file, true).zcamera_offset_mm(), 600.0);
  EXPECT_TRUE(kept.Compose(file, true).record());
  msg::ControllerSettings store;
  store.header().source_id(msg::kSettingsFromPathStore);
  store.zcamera_offset_mm(0.0);  // the store's PBVS fields are 0: never taken
  store.recording_delay_cycles(9);
  kept.Take(store);
  EXPECT_EQ(kept.Compose(file, false).zcamera_offset_mm(), 600.0);
  EXPECT_EQ(kept.Compose(file, false).recording_delay_cycles(), 9u);
}

}  // namespace
}  // namespace hpt
