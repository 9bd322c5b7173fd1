#pragma once
/// @file
/// Configuration structs and their YAML files (Drake's name-value serialisation, Ceres's
/// Options::IsValid).
///
/// A config struct has in-class defaults, one comment per field (unit and range), and two
/// members:
/// @code
///   template <typename Archive> void Serialize(Archive* a) {
///     a->Visit("threshold_dn", &threshold_dn);
///     a->Visit("camera", &camera);          // nested struct with its own Serialize()
///   }
///   hpt::Status Validate() const;           // every problem at once, each naming its field
/// @endcode
/// Loading a file reads the keys present (absent keys keep their defaults), rejects unknown keys
/// and values of the wrong type by their dotted path ("camera.a_u_px"), then validates.
/// Supported field types: bool, integers, float, double, std::string, enums with an
/// `EnumNames(E)` function found by ADL, std::vector<T>, std::array<T, N>, fixed-size Eigen
/// matrices (a flat row-major list), std::optional<T>, and nested structs with Serialize().

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt {

/// One enumerator and its name in config files.
template <typename E>
struct EnumName {
  E value;
  const char* name;
};

/// Collects the problems a Validate() finds; each names the field and the offending value.
class ConfigProblems {
 public:
  /// Records `field: <message>` when `ok` is false.
  void Check(bool ok, std::string_view field, const std::string& message) {
    if (!ok) Add(field, message);
  }
  void Add(std::string_view field, const std::string& message) {
    problems_.push_back(std::string(field) + ": " + message);
  }
  /// Adds a nested struct's problems under `prefix.` (its Validate() message lines).
  void Merge(std::string_view prefix, const Status& nested);
  bool empty() const { return problems_.empty(); }
  const std::vector<std::string>& problems() const { return problems_; }
  /// Ok, or one kInvalidConfig error listing every problem on its own line.
  Status ToStatus(std::string_view what) const;

 private:
  std::vector<std::string> problems_;
};

/// Formats a value for an error message.
template <typename T>
std::string ValueToString(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

namespace internal {

template <typename T, typename = void>
struct HasSerialize : std::false_type {};
template <typename T>
struct HasSerialize<T, std::void_t<decltype(std::declval<T&>().template Serialize<int>(nullptr))>>
    : std::true_type {};

template <typename T>
struct IsStdVector : std::false_type {};
template <typename T, typename A>
struct IsStdVector<std::vector<T, A>> : std::true_type {};
template <typename T>
struct IsStdArray : std::false_type {};
template <typename T, std::size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};
template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <typename T>
struct IsEigenFixed : std::false_type {};
template <typename S, int R, int C, int O, int MR, int MC>
struct IsEigenFixed<Eigen::Matrix<S, R, C, O, MR, MC>> : std::bool_constant<(R > 0 && C > 0)> {};

std::string NodeToString(const YAML::Node& node);

}  // namespace internal

/// Reads a struct from a YAML node; collects errors instead of throwing.
class YamlReadArchive {
 public:
  explicit YamlReadArchive(YAML::Node root, std::string prefix = "") : node_(std::move(root)), prefix_(std::move(prefix)) {}

  template <typename T>
  void Visit(const char* name, T* field) {
    visited_.insert(name);
    if (!node_.IsMap()) return;
    const YAML::Node child = node_[name];
    if (!child.IsDefined() || child.IsNull()) return;
    Read(Path(name), child, field);
  }

  /// Runs `value.Serialize(this)` on the root node and adds unknown keys as errors.
  template <typename T>
  void ReadRoot(T* value) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
      errors_.push_back((prefix_.empty() ? std::string("<root>") : prefix_) + ": expected a mapping, got " +
                        internal::NodeToString(node_));
      return;
    }
    value->Serialize(this);
    ReportUnknownKeys();
  }

  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string Path(const char* name) const { return prefix_.empty() ? std::string(name) : prefix_ + "." + name; }

  void ReportUnknownKeys() {
    if (!node_.IsMap()) return;
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!visited_.count(key)) errors_.push_back(Path(key.c_str()) + ": unknown key");
    }
  }

  template <typename T>
  void Read(const std::string& path, const YAML::Node& n, T* field) {
    using U = std::remove_cv_t<T>;
    if constexpr (internal::HasSerialize<U>::value) {
      YamlReadArchive sub(n, path);
      sub.ReadRoot(field);
      errors_.insert(errors_.end(), sub.errors_.begin(), sub.errors_.end());
    } else if constexpr (internal::IsOptional<U>::value) {
      typename U::value_type v{};
      const std::size_t before = errors_.size();
      Read(path, n, &v);
      if (errors_.size() == before) *field = v;
    } else if constexpr (std::is_enum_v<U>) {
      if (!n.IsScalar()) return Fail(path, "expected one of " + EnumChoices<U>() + ", got " + internal::NodeToString(n));
      const std::string s = n.Scalar();
      for (const auto& e : EnumNames(U{})) {
        if (s == e.name) { *field = e.value; return; }
      }
      Fail(path, "'" + s + "' is not one of " + EnumChoices<U>());
    } else if constexpr (internal::IsStdVector<U>::value) {
      if (!n.IsSequence()) return Fail(path, "expected a list, got " + internal::NodeToString(n));
      U out;
      out.resize(n.size());
      for (std::size_t i = 0; i < n.size(); ++i) Read(path + "[" + std::to_string(i) + "]", n[i], &out[i]);
      *field = std::move(out);
    } else if constexpr (internal::IsStdArray<U>::value) {
      if (!n.IsSequence() || n.size() != std::tuple_size_v<U>)
        return Fail(path, "expected a list of " + std::to_string(std::tuple_size_v<U>) + " values, got " + internal::NodeToString(n));
      for (std::size_t i = 0; i < n.size(); ++i) Read(path + "[" + std::to_string(i) + "]", n[i], &(*field)[i]);
    } else if constexpr (internal::IsEigenFixed<U>::value) {
      const auto count = static_cast<std::size_t>(U::RowsAtCompileTime * U::ColsAtCompileTime);
      if (!n.IsSequence() || n.size() != count)
        return Fail(path, "expected a list of " + std::to_string(count) + " numbers, got " + internal::NodeToString(n));
      for (Eigen::Index r = 0; r < U::RowsAtCompileTime; ++r)
        for (Eigen::Index c = 0; c < U::ColsAtCompileTime; ++c)
          Read(path + "[" + std::to_string(r * U::ColsAtCompileTime + c) + "]",
               n[static_cast<std::size_t>(r * U::ColsAtCompileTime + c)], &(*field)(r, c));
    } else {
      if (!n.IsScalar()) return Fail(path, "expected a single value, got " + internal::NodeToString(n));
      try {
        *field = n.as<U>();
      } catch (const YAML::Exception&) {
        Fail(path, "'" + n.Scalar() + "' is not a valid " + TypeName<U>());
      }
    }
  }

  template <typename E>
  static std::string EnumChoices() {
    std::string s = "{";
    bool first = true;
    for (const auto& e : EnumNames(E{})) {
      s += (first ? "" : ", ") + std::string(e.name);
      first = false;
    }
    return s + "}";
  }

  template <typename U>
  static std::string TypeName() {
    if constexpr (std::is_same_v<U, bool>) return "boolean (true/false)";
    else if constexpr (std::is_integral_v<U> && std::is_unsigned_v<U>) return "non-negative integer";
    else if constexpr (std::is_integral_v<U>) return "integer";
    else if constexpr (std::is_floating_point_v<U>) return "number";
    else return "value";
  }

  void Fail(const std::string& path, const std::string& message) { errors_.push_back(path + ": " + message); }

  YAML::Node node_;
  std::string prefix_;
  std::set<std::string> visited_;
  std::vector<std::string> errors_;
};

/// Writes a struct into a YAML emitter, fields in Serialize() order.
class YamlWriteArchive {
 public:
  explicit YamlWriteArchive(YAML::Emitter* out) : out_(out) {}

  template <typename T>
  void Visit(const char* name, T* field) {
    using U = std::remove_cv_t<T>;
    if constexpr (internal::IsOptional<U>::value) {
      if (!field->has_value()) return;
      *out_ << YAML::Key << name << YAML::Value;
      Write(**field);
    } else {
      *out_ << YAML::Key << name << YAML::Value;
      Write(*field);
    }
  }

  template <typename T>
  void WriteRoot(const T& value) {
    *out_ << YAML::BeginMap;
    const_cast<T&>(value).Serialize(this);
    *out_ << YAML::EndMap;
  }

 private:
  template <typename U>
  void Write(const U& v) {
    if constexpr (internal::HasSerialize<U>::value) {
      WriteRoot(v);
    } else if constexpr (std::is_enum_v<U>) {
      for (const auto& e : EnumNames(U{})) {
        if (e.value == v) { *out_ << e.name; return; }
      }
      *out_ << static_cast<long long>(v);
    } else if constexpr (internal::IsStdVector<U>::value || internal::IsStdArray<U>::value) {
      *out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& x : v) Write(x);
      *out_ << YAML::EndSeq;
    } else if constexpr (internal::IsEigenFixed<U>::value) {
      *out_ << YAML::Flow << YAML::BeginSeq;
      for (Eigen::Index r = 0; r < U::RowsAtCompileTime; ++r)
        for (Eigen::Index c = 0; c < U::ColsAtCompileTime; ++c) *out_ << v(r, c);
      *out_ << YAML::EndSeq;
    } else if constexpr (std::is_floating_point_v<U>) {
      *out_ << YAML::Precision(17) << v;
    } else if constexpr (std::is_same_v<U, std::uint8_t> || std::is_same_v<U, std::int8_t>) {
      *out_ << static_cast<int>(v);
    } else {
      *out_ << v;
    }
  }
  YAML::Emitter* out_;
};

/// Parses `yaml_text` into a T (from its defaults), then validates. `source` names the origin in
/// errors (a file path, or "<string>").
template <typename T>
Expected<T> LoadConfigFromString(std::string_view yaml_text, std::string_view source = "<string>") {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    return MakeError(ErrorCode::kInvalidConfig, std::string(source) + ": malformed YAML at line " +
                                                    std::to_string(e.mark.line + 1) + ", column " +
                                                    std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  T value{};
  YamlReadArchive archive(root);
  archive.ReadRoot(&value);
  if (!archive.errors().empty()) {
    std::string msg = std::string(source) + ":";
    for (const auto& e : archive.errors()) msg += "\n  " + e;
    return MakeError(ErrorCode::kInvalidConfig, msg);
  }
  if (Status s = value.Validate(); !s) {
    return MakeError(ErrorCode::kInvalidConfig, std::string(source) + ": " + s.error().message);
  }
  return value;
}

/// Reads the whole file; kNotFound / kIoError naming the path.
Expected<std::string> ReadTextFile(const std::filesystem::path& path);

/// Writes `contents` to `path` atomically: a temporary file in the same folder, fsync, rename,
/// fsync of the folder. On error the old file (if any) is untouched.
Status WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// Loads a config file: read, parse, reject unknown keys, validate. Errors name the file.
template <typename T>
Expected<T> LoadConfig(const std::filesystem::path& path) {
  HPT_ASSIGN_OR_RETURN(const std::string text, ReadTextFile(path));
  return LoadConfigFromString<T>(text, path.string());
}

/// The YAML text of a config struct.
template <typename T>
std::string ConfigToString(const T& value) {
  YAML::Emitter out;
  YamlWriteArchive archive(&out);
  archive.WriteRoot(value);
  return std::string(out.c_str()) + "\n";
}

/// Saves a config struct atomically as YAML.
template <typename T>
Status SaveConfig(const std::filesystem::path& path, const T& value) {
  return WriteFileAtomically(path, ConfigToString(value));
}

}  // namespace hpt
