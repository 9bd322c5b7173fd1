#pragma once
/// @file
/// The OMG IDL schema text that recordings store for each HumanPT type (MCAP schema encoding
/// "omgidl": the Schema `name` is the fully qualified type, e.g. "hpt::msg::TobState", and `data`
/// is IDL text defining it and every type it depends on).
///
/// The project's idl/*.idl files are embedded into the library at build time. The text for a type
/// is the .idl file that defines it, with each `#include "x.idl"` line replaced by the (recursively
/// resolved) text of x.idl, each file inlined once, in dependency order. Modules (`module hpt {
/// module msg { ... }; };`) are kept, so names stay scoped exactly as fastddsgen saw them.

#include <string>
#include <string_view>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::recorder {

/// MCAP schema encoding for OMG IDL text.
inline constexpr std::string_view kSchemaEncodingOmgIdl = "omgidl";
/// MCAP message encoding for CDR payloads (with their 4-byte encapsulation header).
inline constexpr std::string_view kMessageEncodingCdr = "cdr";

/// The self-contained IDL text for `type_name` ("hpt::msg::TobState" or "hpt::msg::Header").
/// Errors: kNotFound naming the type when no embedded .idl file defines it (a topic whose type is
/// not a HumanPT type: record it without schema).
Expected<std::string> IdlSchemaFor(std::string_view type_name);

/// Every struct the embedded IDL files define, fully qualified ("hpt::msg::BlobSet", ...).
std::vector<std::string> KnownIdlTypes();

/// The embedded files' names ("common.idl", ...), for listing in session metadata.
std::vector<std::string> EmbeddedIdlFiles();

}  // namespace hpt::recorder
