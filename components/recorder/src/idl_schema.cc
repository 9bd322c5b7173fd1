#include "hpt/recorder/idl_schema.h"

#include <algorithm>
#include <cctype>
#include <set>
#include <sstream>

#include "idl_sources.h"

namespace hpt::recorder {
namespace {

using internal::EmbeddedIdlSources;
using internal::IdlSource;

// The fully qualified structs a file defines: a small scan of `module X {`, `struct Y {` and braces
// (comments removed first), enough for the project's IDL.
std::vector<std::string> StructsIn(const std::string& text) {
  std::string code;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "//") == 0) {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (text.compare(i, 2, "/*") == 0) {
      const size_t end = text.find("*/", i + 2);
      i = end == std::string::npos ? text.size() : end + 1;
    } else if (text[i] == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else {
      code += text[i];
    }
  }
  std::vector<std::string> tokens;
  std::string cur;
  for (char ch : code) {
    if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_') {
      cur += ch;
    } else {
      if (!cur.empty()) tokens.push_back(cur), cur.clear();
      if (ch == '{' || ch == '}' || ch == ';') tokens.emplace_back(1, ch);
    }
  }
  std::vector<std::string> scopes;  // "" for a brace that is not a module
  std::vector<std::string> structs;
  std::string pending;              // name of the module or struct whose '{' comes next
  bool pending_module = false;
  for (size_t i = 0; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if ((t == "module" || t == "struct") && i + 1 < tokens.size()) {
      pending = tokens[i + 1];
      pending_module = t == "module";
      if (!pending_module && i + 2 < tokens.size() && tokens[i + 2] == "{") {
        std::string q;
        for (const auto& s : scopes) {
          if (!s.empty()) q += s + "::";
        }
        structs.push_back(q + pending);
      }
      ++i;
    } else if (t == "{") {
      scopes.push_back(pending_module ? pending : std::string());
      pending.clear();
      pending_module = false;
    } else if (t == "}") {
      if (!scopes.empty()) scopes.pop_back();
    }
  }
  return structs;
}

const IdlSource* FindFile(std::string_view name) {
  for (const IdlSource& s : EmbeddedIdlSources()) {
    if (s.file == name) return &s;
  }
  return nullptr;
}

// Appends `file`'s text to `out` after its includes, each file once.
Status Inline(const IdlSource& file, std::set<std::string>* done, std::string* out, int depth) {
  if (depth > 16) return MakeError(ErrorCode::kInvalidArgument, "IDL includes nest deeper than 16 at " + file.file);
  if (!done->insert(file.file).second) return Ok();
  std::istringstream in(file.text);
  std::string line;
  std::string body;
  while (std::getline(in, line)) {
    const size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line.compare(first, 8, "#include") == 0) {
      const size_t a = line.find('"');
      const size_t b = a == std::string::npos ? a : line.find('"', a + 1);
      if (b == std::string::npos) {
        return MakeError(ErrorCode::kInvalidArgument, file.file + ": cannot parse include line '" + line + "'");
      }
      const std::string dep = line.substr(a + 1, b - a - 1);
      const IdlSource* d = FindFile(dep);
      if (d == nullptr) return MakeError(ErrorCode::kNotFound, file.file + " includes " + dep + ", which is not embedded");
      HPT_TRY(Inline(*d, done, out, depth + 1));
      continue;
    }
    body += line;
    body += '\n';
  }
  *out += "// ---- " + file.file + "\n" + body;
  return Ok();
}

}  // namespace

Expected<std::string> IdlSchemaFor(std::string_view type_name) {
  for (const IdlSource& s : EmbeddedIdlSources()) {
    const auto structs = StructsIn(s.text);
    if (std::find(structs.begin(), structs.end(), type_name) == structs.end()) continue;
    std::set<std::string> done;
    std::string out;
    HPT_TRY(Inline(s, &done, &out, 0));
    return out;
  }
  return MakeError(ErrorCode::kNotFound, "type '" + std::string(type_name) + "' is defined by no embedded IDL file");
}

std::vector<std::string> KnownIdlTypes() {
  std::vector<std::string> all;
  for (const IdlSource& s : EmbeddedIdlSources()) {
    for (auto& t : StructsIn(s.text)) all.push_back(std::move(t));
  }
  return all;
}

std::vector<std::string> EmbeddedIdlFiles() {
  std::vector<std::string> names;
  for (const IdlSource& s : EmbeddedIdlSources()) names.push_back(s.file);
  return names;
}

}  // namespace hpt::recorder
