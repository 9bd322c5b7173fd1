#pragma once
/// @file
/// The project's one error policy (STYLE.md, "Errors"):
///  - a broken internal invariant is a bug: HPT_DEMAND logs file, line and message and aborts;
///  - an expected failure (device missing, bad CRC, invalid config, solver failure) is returned as
///    `Expected<T>` holding an `Error` whose message names the field, file, device or byte offset
///    and the offending value;
///  - normal absence (no blob this frame) is `std::optional` or an empty container.
/// g++ 12 has no `std::expected` in C++20, so this is a small compatible subset.

#include <cstdio>
#include <cstdlib>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace hpt {

/// Broad classes of expected failure; the message carries the specifics.
enum class ErrorCode {
  kInvalidArgument,   ///< A value given by a user or caller is out of range or malformed.
  kInvalidConfig,     ///< A configuration file or struct failed validation.
  kNotFound,          ///< A file, device, key or topic does not exist.
  kPermissionDenied,  ///< The OS refused access to a file or device.
  kIoError,           ///< A read or write failed, or a device went away.
  kTimeout,           ///< A deadline passed without the awaited event.
  kProtocolError,     ///< Bytes on a link or in a file violate their format (CRC, length, opcode).
  kUnavailable,       ///< A resource exists but cannot be used now (busy, not started, full).
  kNotConverged,      ///< A numerical method did not reach its tolerance.
  kOutOfRange,        ///< A physical limit would be crossed (joint limit, workspace).
  kInternal,          ///< A third-party library failed in an unexpected way.
};

/// Returns the code's name, e.g. "kTimeout" -> "timeout".
const char* ToString(ErrorCode code);

/// An expected failure: a code and a human-readable message that names the culprit.
struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;

  /// "invalid_config: threshold_dn: 300 is outside [0, 255]".
  std::string ToString() const;
};

/// Builds an Error; `MakeError(ErrorCode::kNotFound, "camera device /dev/video7 does not exist")`.
inline Error MakeError(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

/// Tag used to construct an Expected holding an error: `return Unexpected(MakeError(...));`.
struct Unexpected {
  explicit Unexpected(Error e) : error(std::move(e)) {}
  Error error;
};

/// A value of type T or an Error. Access to the wrong alternative is a bug (aborts).
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : storage_(std::in_place_index<0>, std::move(value)) {}  // NOLINT
  Expected(Unexpected u) : storage_(std::in_place_index<1>, std::move(u.error)) {}  // NOLINT
  Expected(Error e) : storage_(std::in_place_index<1>, std::move(e)) {}  // NOLINT

  bool has_value() const { return storage_.index() == 0; }
  explicit operator bool() const { return has_value(); }

  T& value() & { Check(true); return std::get<0>(storage_); }
  const T& value() const& { Check(true); return std::get<0>(storage_); }
  T&& value() && { Check(true); return std::get<0>(std::move(storage_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const { Check(false); return std::get<1>(storage_); }

  /// The value, or `fallback` when this holds an error.
  T value_or(T fallback) const& { return has_value() ? std::get<0>(storage_) : std::move(fallback); }

 private:
  void Check(bool want_value) const {
    if (has_value() != want_value) {
      std::fprintf(stderr, "HPT_DEMAND failed: Expected accessed as %s but holds %s\n",
                   want_value ? "value" : "error", has_value() ? "a value" : "an error");
      if (!has_value()) std::fprintf(stderr, "  error: %s\n", std::get<1>(storage_).message.c_str());
      std::abort();
    }
  }
  std::variant<T, Error> storage_;
};

/// Success or an Error.
template <>
class [[nodiscard]] Expected<void> {
 public:
  Expected() = default;
  Expected(Unexpected u) : error_(std::move(u.error)), ok_(false) {}  // NOLINT
  Expected(Error e) : error_(std::move(e)), ok_(false) {}  // NOLINT
  bool has_value() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const {
    if (ok_) {
      std::fprintf(stderr, "HPT_DEMAND failed: Expected<void>::error() on success\n");
      std::abort();
    }
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

using Status = Expected<void>;

/// Success value for `Status` returns.
inline Status Ok() { return {}; }

namespace internal {
[[noreturn]] void DemandFailed(const char* condition, const char* file, int line, const std::string& message);
}  // namespace internal

}  // namespace hpt

/// An always-armed invariant check (Drake's DRAKE_DEMAND): on failure it prints the condition,
/// file, line and message, then aborts. For bugs only; expected failures return `Expected`.
#define HPT_DEMAND(condition, message)                                              \
  do {                                                                               \
    if (!(condition)) ::hpt::internal::DemandFailed(#condition, __FILE__, __LINE__, (message)); \
  } while (false)

/// Propagates an error: `HPT_TRY(status_expr);` returns the error from the enclosing function.
#define HPT_TRY(expr)                                        \
  do {                                                       \
    auto hpt_try_result_ = (expr);                           \
    if (!hpt_try_result_) return ::hpt::Unexpected(hpt_try_result_.error()); \
  } while (false)

/// Binds the value of an Expected or propagates its error:
/// `HPT_ASSIGN_OR_RETURN(auto cfg, LoadConfig<Foo>(path));`.
#define HPT_ASSIGN_OR_RETURN(lhs, expr) HPT_ASSIGN_OR_RETURN_IMPL_(HPT_CONCAT_(hpt_aor_, __LINE__), lhs, expr)
#define HPT_CONCAT_INNER_(a, b) a##b
#define HPT_CONCAT_(a, b) HPT_CONCAT_INNER_(a, b)
#define HPT_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr)          \
  auto tmp = (expr);                                        \
  if (!tmp) return ::hpt::Unexpected(tmp.error());          \
  lhs = std::move(tmp).value()
