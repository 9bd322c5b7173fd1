#pragma once
/// @file
/// The operator's latest controller settings, as the components report them: the session's own
/// ControllerSettings (published at its phase changes: recording on, recording off) are composed
/// from these, so that what an operator set meanwhile (hpt_console, a GUI) survives a phase change
/// instead of being overwritten by the session file's values.
///
/// Input: msg::ControllerSettings on topics::kControllerSettingsApplied (read back, never the
/// request topic: a refused request changes nothing): the PBVS controller's report (header
/// source_id msg::kSettingsFromPbvs: zcamera offset d_z in mm, offsets in mm and deg, the lost
/// policy) and the path store's (msg::kSettingsFromPathStore: record_of, recording_delay_cycles).
/// Reports from any other source are ignored. Thread-safe: the reader's handler runs on a Fast
/// DDS listener thread, Compose() on the session's.

#include <mutex>
#include <optional>
#include <string>

#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/settings.h"

namespace hpt::client {

class OperatorSettings {
 public:
  /// Opens the reader (topic + `topic_suffix`). Errors: the participant refusing the reader.
  Status Open(framework::Participant& participant, const std::string& topic_suffix = "") {
    HPT_ASSIGN_OR_RETURN(
        reader_, participant.CreateSubscriber<msg::ControllerSettings>(
                     framework::topics::kControllerSettingsApplied.WithSuffix(topic_suffix),
                     [this](const msg::ControllerSettings& s, const framework::SampleMeta&) { Take(s); }));
    return Ok();
  }

  /// `defaults` (the session file's values) with every field a component reported replaced by
  /// its report, and `record` set: the PBVS fields from the PBVS's latest report, record_of and
  /// recording_delay_cycles from the path store's. The header is `defaults`'.
  msg::ControllerSettings Compose(const msg::ControllerSettings& defaults, bool record) const {
    msg::ControllerSettings s = defaults;
    std::lock_guard<std::mutex> lock(mutex_);
    if (pbvs_) {
      s.zcamera_offset_mm(pbvs_->zcamera_offset_mm());
      s.offset_mm(pbvs_->offset_mm());
      s.offset_deg(pbvs_->offset_deg());
      s.stop_on_current_location(pbvs_->stop_on_current_location());
    }
    if (store_) {
      s.record_of(store_->record_of());
      s.recording_delay_cycles(store_->recording_delay_cycles());
    }
    s.record(record);
    return s;
  }

  /// The latest reports (nullopt before the first).
  std::optional<msg::ControllerSettings> pbvs_report() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pbvs_;
  }
  std::optional<msg::ControllerSettings> store_report() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return store_;
  }

  /// Takes one report (what the reader does with each sample).
  void Take(const msg::ControllerSettings& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (s.header().source_id() == msg::kSettingsFromPbvs) pbvs_ = s;
    if (s.header().source_id() == msg::kSettingsFromPathStore) store_ = s;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<msg::ControllerSettings> pbvs_;
  std::optional<msg::ControllerSettings> store_;
  std::unique_ptr<framework::Subscriber<msg::ControllerSettings>> reader_;  // last: goes first
};

}  // namespace hpt::client
