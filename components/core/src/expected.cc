#include "hpt/core/expected.h"

namespace hpt {

const char* ToString(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument: return "invalid_argument";
    case ErrorCode::kInvalidConfig: return "invalid_config";
    case ErrorCode::kNotFound: return "not_found";
    case ErrorCode::kPermissionDenied: return "permission_denied";
    case ErrorCode::kIoError: return "io_error";
    case ErrorCode::kTimeout: return "timeout";
    case ErrorCode::kProtocolError: return "protocol_error";
    case ErrorCode::kUnavailable: return "unavailable";
    case ErrorCode::kNotConverged: return "not_converged";
    case ErrorCode::kOutOfRange: return "out_of_range";
    case ErrorCode::kInternal: return "internal";
  }
  return "unknown";
}

std::string Error::ToString() const { return std::string(hpt::ToString(code)) + ": " + message; }

namespace internal {
void DemandFailed(const char* condition, const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "HPT_DEMAND failed: %s\n  at %s:%d\n  %s\n", condition, file, line, message.c_str());
  std::fflush(stderr);
  std::abort();
}
}  // namespace internal

}  // namespace hpt
