#include "core/status.h"

namespace hosmid {

std::string_view ToString(StatusCode code) {
  switch (code) {
    case StatusCode::kSuccess: return "success";
    case StatusCode::kNotConverged: return "not-converged";
    case StatusCode::kIllConditioned: return "ill-conditioned";
    case StatusCode::kInsufficientExcitation: return "insufficient-excitation";
    case StatusCode::kInsufficientData: return "insufficient-data";
    case StatusCode::kInvalidData: return "invalid-data";
    case StatusCode::kFailure: return "failure";
  }
  return "unknown";
}

std::string Status::ToString() const {
  std::string s(hosmid::ToString(code));
  if (!message.empty()) s += ": " + message;
  return s;
}

}  // namespace hosmid
