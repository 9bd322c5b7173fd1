#include "hpt/recorder/topic_filter.h"

#include <fnmatch.h>

#include <sstream>

namespace hpt::recorder {

bool TopicFilter::Accepts(const std::string& topic) const {
  auto matches = [&](const std::vector<std::string>& patterns) {
    for (const auto& p : patterns) {
      if (::fnmatch(p.c_str(), topic.c_str(), 0) == 0) return true;
    }
    return false;
  };
  return (allow.empty() || matches(allow)) && !matches(deny);
}

std::string QosDescription::ToString() const {
  return std::string("reliability=") + (reliable ? "reliable" : "best_effort") +
         ";durability=" + (transient_local ? "transient_local" : "volatile") + ";history=keep_last(" +
         std::to_string(depth) + ")";
}

Expected<QosDescription> QosDescription::Parse(const std::string& text) {
  QosDescription q;
  std::istringstream in(text);
  std::string part;
  while (std::getline(in, part, ';')) {
    const size_t eq = part.find('=');
    const std::string key = part.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : part.substr(eq + 1);
    if (key == "reliability" && (value == "reliable" || value == "best_effort")) {
      q.reliable = value == "reliable";
    } else if (key == "durability" && (value == "transient_local" || value == "volatile")) {
      q.transient_local = value == "transient_local";
    } else if (key == "history" && value.rfind("keep_last(", 0) == 0 && value.back() == ')') {
      try {
        q.depth = std::stoi(value.substr(10, value.size() - 11));
      } catch (...) {
        q.depth = 0;
      }
      if (q.depth < 1) return MakeError(ErrorCode::kInvalidArgument, "QoS '" + text + "': bad history '" + value + "'");
    } else {
      return MakeError(ErrorCode::kInvalidArgument, "QoS '" + text + "': cannot parse '" + part + "'");
    }
  }
  return q;
}

}  // namespace hpt::recorder
