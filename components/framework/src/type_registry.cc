// The registry of wire types: the one list that ties each idl/ type to its generated
// PubSubType. Adding a wire type means adding its line here and its topic in topics.h.
#include <algorithm>
#include <typeindex>
#include <unordered_map>

#include "internal.h"

#include "hpt/msg/commonTypeObject.h"
#include "hpt/msg/robotPubSubTypes.h"
#include "hpt/msg/robotTypeObject.h"
#include "hpt/msg/settingsPubSubTypes.h"
#include "hpt/msg/settingsTypeObject.h"
#include "hpt/msg/simPubSubTypes.h"
#include "hpt/msg/simTypeObject.h"
#include "hpt/msg/systemPubSubTypes.h"
#include "hpt/msg/systemTypeObject.h"
#include "hpt/msg/teachPubSubTypes.h"
#include "hpt/msg/teachTypeObject.h"
#include "hpt/msg/visionPubSubTypes.h"
#include "hpt/msg/visionTypeObject.h"

namespace hpt::framework {
namespace internal {

namespace {

struct Registry {
  std::unordered_map<std::type_index, TypeEntry> by_type;
  std::unordered_map<std::string, const TypeEntry*> by_name;

  template <typename T, typename PubSub>
  void Add() {
    PubSub probe;
    TypeEntry e;
    e.name = probe.getName();
    e.make = [] { return new PubSub(); };
    e.plain = probe.is_plain() && probe.is_bounded();
    auto [it, inserted] = by_type.emplace(std::type_index(typeid(T)), std::move(e));
    HPT_DEMAND(inserted, "wire type registered twice");
    by_name[it->second.name] = &it->second;
  }

  Registry() {
    Add<msg::ComplexImageVga, msg::ComplexImageVgaPubSubType>();
    Add<msg::ComplexImageSxga, msg::ComplexImageSxgaPubSubType>();
    Add<msg::BlobSet, msg::BlobSetPubSubType>();
    Add<msg::StereoPoints, msg::StereoPointsPubSubType>();
    Add<msg::TobState, msg::TobStatePubSubType>();
    Add<msg::RobotState, msg::RobotStatePubSubType>();
    Add<msg::FlangeScrew, msg::FlangeScrewPubSubType>();
    Add<msg::PathSetPoint, msg::PathSetPointPubSubType>();
    Add<msg::CorrectionReport, msg::CorrectionReportPubSubType>();
    Add<msg::PathPoint, msg::PathPointPubSubType>();
    Add<msg::PathBreak, msg::PathBreakPubSubType>();
    Add<msg::ControllerStatus, msg::ControllerStatusPubSubType>();
    Add<msg::ControllerSettings, msg::ControllerSettingsPubSubType>();
    Add<msg::SimTruth, msg::SimTruthPubSubType>();
    Add<msg::RecorderCommand, msg::RecorderCommandPubSubType>();
    Add<msg::SessionCommand, msg::SessionCommandPubSubType>();
    Add<msg::FrameReport, msg::FrameReportPubSubType>();
    Add<msg::ClockRequest, msg::ClockRequestPubSubType>();
    Add<msg::ClockReply, msg::ClockReplyPubSubType>();
    Add<msg::ExtractorSettings, msg::ExtractorSettingsPubSubType>();
  }
};

const Registry& TheRegistry() {
  static const Registry registry;
  return registry;
}

}  // namespace

const TypeEntry& LookupType(std::type_index type) {
  const auto& r = TheRegistry();
  auto it = r.by_type.find(type);
  HPT_DEMAND(it != r.by_type.end(), std::string("type ") + type.name() + " is not a registered wire type");
  return it->second;
}

const TypeEntry* FindTypeByName(const std::string& name) {
  const auto& r = TheRegistry();
  auto it = r.by_name.find(name);
  return it == r.by_name.end() ? nullptr : it->second;
}

void RegisterAllTypeObjects() {
  registercommonTypes();
  registervisionTypes();
  registerrobotTypes();
  registerteachTypes();
  registersimTypes();
  registersystemTypes();
  registersettingsTypes();
}

}  // namespace internal

std::vector<std::string> RegisteredTypeNames() {
  std::vector<std::string> names;
  for (const auto& [name, entry] : internal::TheRegistry().by_name) names.push_back(name);
  std::sort(names.begin(), names.end());
  return names;
}

const std::vector<TopicInfo>& AllTopics() {
  static const std::vector<TopicInfo> all = {
      {topics::kComplexImageVga, "hpt::msg::ComplexImageVga"},
      {topics::kComplexImageSxga, "hpt::msg::ComplexImageSxga"},
      {topics::kBlobs, "hpt::msg::BlobSet"},
      {topics::kStereoPoints, "hpt::msg::StereoPoints"},
      {topics::kTobState, "hpt::msg::TobState"},
      {topics::kExtractorSettings, "hpt::msg::ExtractorSettings"},
      {topics::kExtractorSettingsApplied, "hpt::msg::ExtractorSettings"},
      {topics::kRobotState, "hpt::msg::RobotState"},
      {topics::kFlangeScrew, "hpt::msg::FlangeScrew"},
      {topics::kPathSetPoint, "hpt::msg::PathSetPoint"},
      {topics::kRobotCorrection, "hpt::msg::CorrectionReport"},
      {topics::kPathPoint, "hpt::msg::PathPoint"},
      {topics::kPathBreak, "hpt::msg::PathBreak"},
      {topics::kControllerStatus, "hpt::msg::ControllerStatus"},
      {topics::kControllerSettings, "hpt::msg::ControllerSettings"},
      {topics::kControllerSettingsApplied, "hpt::msg::ControllerSettings"},
      {topics::kSimTruth, "hpt::msg::SimTruth"},
      {topics::kSimFlange, "hpt::msg::SimTruth"},
      {topics::kRecorderCommand, "hpt::msg::RecorderCommand"},
      {topics::kSessionCommand, "hpt::msg::SessionCommand"},
      {topics::kFrameReport, "hpt::msg::FrameReport"},
      {topics::kClockRequest, "hpt::msg::ClockRequest"},
      {topics::kClockReply, "hpt::msg::ClockReply"},
  };
  return all;
}

}  // namespace hpt::framework
