#pragma once
// A small JSON reader (RFC 8259) for the weld job files: a tree of values, each with the line
// it starts on, so that a file's errors can name their line. Numbers are doubles; strings are
// UTF-8 with the escapes of section 7 (\uXXXX and surrogate pairs included).

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::seam::internal {

struct JsonValue {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonValue> array;
  std::vector<std::pair<std::string, JsonValue>> object;  // in file order
  int line = 1;

  // The member `key` of an object, or nullptr.
  const JsonValue* Find(std::string_view key) const;
};

// Parses one JSON text (nothing but white space after it). Errors: kProtocolError
// "<source>:<line>:<column>: <what>".
Expected<JsonValue> ParseJson(std::string_view text, std::string_view source);

// `s` as a JSON string literal (quotes and escapes).
std::string JsonQuote(std::string_view s);

}  // namespace hpt::seam::internal
