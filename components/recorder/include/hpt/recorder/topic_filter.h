#pragma once
/// @file
/// Topic selection shared by record and replay: allow and deny lists of shell-style patterns
/// (fnmatch: `*`, `?`, `[...]`; `*` also matches `/`), and a text form of a topic's QoS that
/// recordings store in each channel's "qos" metadata.

#include <string>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::recorder {

/// Accepts a topic when it matches some allow pattern (or the allow list is empty) and no deny
/// pattern. Example: allow {"hpt/*"}, deny {"hpt/vision/complex_image*"}.
struct TopicFilter {
  std::vector<std::string> allow;
  std::vector<std::string> deny;
  bool Accepts(const std::string& topic) const;
};

/// The QoS of a recorded topic, as far as replay needs it.
struct QosDescription {
  bool reliable = false;
  bool transient_local = false;
  int depth = 1;  ///< KEEP_LAST depth, >= 1
  /// "reliability=reliable;durability=transient_local;history=keep_last(8)".
  std::string ToString() const;
  /// Parses ToString()'s form. Errors: kInvalidArgument naming the bad part.
  static Expected<QosDescription> Parse(const std::string& text);
};

}  // namespace hpt::recorder
