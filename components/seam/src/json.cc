#include "json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace hpt::seam::internal {
namespace {

class Parser {
 public:
  Parser(std::string_view text, std::string_view source) : t_(text), source_(source) {}

  Expected<JsonValue> Document() {
    JsonValue v;
    if (auto s = Value(&v, 0); !s) return s.error();
    Space();
    if (i_ < t_.size()) return Fail("unexpected '" + std::string(1, t_[i_]) + "' after the JSON value");
    return v;
  }

 private:
  Error Fail(const std::string& what) const {
    int line = 1, col = 1;
    for (std::size_t k = 0; k < i_ && k < t_.size(); ++k) {
      if (t_[k] == '\n') ++line, col = 1;
      else ++col;
    }
    return MakeError(ErrorCode::kProtocolError,
                     std::string(source_) + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what);
  }
  void Space() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r')) {
      if (t_[i_] == '\n') ++line_;
      ++i_;
    }
  }
  bool Literal(std::string_view word) {
    if (t_.substr(i_, word.size()) != word) return false;
    i_ += word.size();
    return true;
  }

  Status Value(JsonValue* v, int depth) {
    if (depth > 64) return Fail("nested deeper than 64 levels");
    Space();
    v->line = line_;
    if (i_ >= t_.size()) return Fail("unexpected end of the file, a value was expected");
    const char c = t_[i_];
    if (c == '{') return Object(v, depth);
    if (c == '[') return Array(v, depth);
    if (c == '"') {
      v->type = JsonValue::Type::kString;
      return String(&v->string);
    }
    if (Literal("true")) {
      v->type = JsonValue::Type::kBool, v->boolean = true;
      return Ok();
    }
    if (Literal("false")) {
      v->type = JsonValue::Type::kBool, v->boolean = false;
      return Ok();
    }
    if (Literal("null")) {
      v->type = JsonValue::Type::kNull;
      return Ok();
    }
    if (c == '-' || (c >= '0' && c <= '9')) return Number(v);
    return Fail("unexpected '" + std::string(1, c) + "', a value was expected");
  }

  Status Number(JsonValue* v) {
    // The grammar of RFC 8259 section 6, checked before strtod converts it.
    const std::size_t start = i_;
    if (t_[i_] == '-') ++i_;
    const auto digits = [&] {
      const std::size_t from = i_;
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') ++i_;
      return i_ - from;
    };
    if (i_ < t_.size() && t_[i_] == '0') {
      ++i_;
    } else if (digits() == 0) {
      return Fail("malformed number");
    }
    if (i_ < t_.size() && t_[i_] == '.') {
      ++i_;
      if (digits() == 0) return Fail("malformed number: no digit after '.'");
    }
    if (i_ < t_.size() && (t_[i_] == 'e' || t_[i_] == 'E')) {
      ++i_;
      if (i_ < t_.size() && (t_[i_] == '+' || t_[i_] == '-')) ++i_;
      if (digits() == 0) return Fail("malformed number: no digit in the exponent");
    }
    const std::string s(t_.substr(start, i_ - start));
    v->type = JsonValue::Type::kNumber;
    v->number = std::strtod(s.c_str(), nullptr);
    if (!std::isfinite(v->number)) return Fail("number '" + s + "' is out of range");
    return Ok();
  }

  static void Utf8(unsigned cp, std::string* out) {
    if (cp < 0x80) {
      *out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      *out += static_cast<char>(0xC0 | (cp >> 6)), *out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      *out += static_cast<char>(0xE0 | (cp >> 12)), *out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      *out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      *out += static_cast<char>(0xF0 | (cp >> 18)), *out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      *out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F)), *out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  Expected<unsigned> Hex4() {
    if (i_ + 4 > t_.size()) return Fail("unfinished \\u escape");
    unsigned cp = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = t_[i_++];
      cp <<= 4;
      if (h >= '0' && h <= '9') cp |= static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f') cp |= static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F') cp |= static_cast<unsigned>(h - 'A' + 10);
      else return Fail("malformed \\u escape");
    }
    return cp;
  }

  Status String(std::string* out) {
    ++i_;  // the opening quote
    while (true) {
      if (i_ >= t_.size()) return Fail("unfinished string");
      const char c = t_[i_];
      if (c == '"') {
        ++i_;
        return Ok();
      }
      if (static_cast<unsigned char>(c) < 0x20) return Fail("control character in a string");
      if (c != '\\') {
        *out += c;
        ++i_;
        continue;
      }
      if (++i_ >= t_.size()) return Fail("unfinished escape");
      const char e = t_[i_++];
      switch (e) {
        case '"': *out += '"'; break;
        case '\\': *out += '\\'; break;
        case '/': *out += '/'; break;
        case 'b': *out += '\b'; break;
        case 'f': *out += '\f'; break;
        case 'n': *out += '\n'; break;
        case 'r': *out += '\r'; break;
        case 't': *out += '\t'; break;
        case 'u': {
          auto cp = Hex4();
          if (!cp) return cp.error();
          unsigned code = *cp;
          if (code >= 0xD800 && code < 0xDC00) {
            if (!Literal("\\u")) return Fail("a high surrogate without its low surrogate");
            auto lo = Hex4();
            if (!lo) return lo.error();
            if (*lo < 0xDC00 || *lo >= 0xE000) return Fail("a high surrogate without its low surrogate");
            code = 0x10000 + ((code - 0xD800) << 10) + (*lo - 0xDC00);
          } else if (code >= 0xDC00 && code < 0xE000) {
            return Fail("a low surrogate without its high surrogate");
          }
          Utf8(code, out);
          break;
        }
        default: return Fail("unknown escape '\\" + std::string(1, e) + "'");
      }
    }
  }

  Status Array(JsonValue* v, int depth) {
    v->type = JsonValue::Type::kArray;
    ++i_;
    Space();
    if (i_ < t_.size() && t_[i_] == ']') {
      ++i_;
      return Ok();
    }
    while (true) {
      JsonValue e;
      if (auto s = Value(&e, depth + 1); !s) return s;
      v->array.push_back(std::move(e));
      Space();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < t_.size() && t_[i_] == ']') {
        ++i_;
        return Ok();
      }
      return Fail("expected ',' or ']' in an array");
    }
  }

  Status Object(JsonValue* v, int depth) {
    v->type = JsonValue::Type::kObject;
    ++i_;
    Space();
    if (i_ < t_.size() && t_[i_] == '}') {
      ++i_;
      return Ok();
    }
    while (true) {
      Space();
      if (i_ >= t_.size()) return Fail("unexpected end of the file in an object");
      if (t_[i_] != '"') return Fail("expected a member name in quotes");
      std::string key;
      if (auto s = String(&key); !s) return s;
      if (v->Find(key) != nullptr) return Fail("member \"" + key + "\" appears twice");
      Space();
      if (i_ >= t_.size() || t_[i_] != ':') return Fail("expected ':' after \"" + key + "\"");
      ++i_;
      JsonValue e;
      if (auto s = Value(&e, depth + 1); !s) return s;
      v->object.emplace_back(std::move(key), std::move(e));
      Space();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < t_.size() && t_[i_] == '}') {
        ++i_;
        return Ok();
      }
      return Fail("expected ',' or '}' in an object");
    }
  }

  std::string_view t_;
  std::string_view source_;
  std::size_t i_ = 0;
  int line_ = 1;
};

}  // namespace

const JsonValue* JsonValue::Find(std::string_view key) const {
  for (const auto& [k, v] : object) {
    if (k == key) return &v;
  }
  return nullptr;
}

Expected<JsonValue> ParseJson(std::string_view text, std::string_view source) { return Parser(text, source).Document(); }

std::string JsonQuote(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(c));
          out += b;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace hpt::seam::internal
