#ifndef HOSMID_CORE_STATUS_H_
#define HOSMID_CORE_STATUS_H_

// One status for every stage, solver and estimator (the role of Ceres'
// TerminationType): numerical outcomes are values, never exceptions
// (docs/conventions.md §7, "Four kinds of error"). A Status carries the code and one
// line that names the real cause.
//
//   usable()     the result may be used: kSuccess or kNotConverged;
//   succeeded()  kSuccess only.
//
// There is no ok(): callers say which of the two they mean.

#include <string>
#include <string_view>
#include <utility>

namespace hosmid {

enum class StatusCode {
  kSuccess,                 // converged; the result is usable
  kNotConverged,            // stopped early (iteration limit, residual above the noise);
                            // the result may still be usable
  kIllConditioned,          // regressors or Fisher information (numerically) singular
  kInsufficientExcitation,  // the data do not determine the parameters (the message
                            // says which and why)
  kInvalidData,             // non-finite values, too few valid samples
  kFailure,                 // anything else (divergence, a solver error); see message
  kInsufficientData,        // the record cannot support the model (the message says
                            // why, e.g. commands pinned at their extreme and reversing
                            // at the sample rate): no estimate, but not an error of the
                            // input either (identify writes the result, exit 0)
};

/// "success", "not-converged", "ill-conditioned", "insufficient-excitation",
/// "invalid-data", "failure", "insufficient-data".
std::string_view ToString(StatusCode code);

/// kSuccess or kNotConverged: a result with this code may be used (Status::usable(), for
/// the places that keep the code alone, e.g. Summary::status).
constexpr bool Usable(StatusCode code) {
  return code == StatusCode::kSuccess || code == StatusCode::kNotConverged;
}

struct Status {
  StatusCode code = StatusCode::kFailure;
  std::string message;  // one line: why it stopped, or what failed

  Status() = default;
  Status(StatusCode c, std::string m) : code(c), message(std::move(m)) {}
  static Status Success(std::string message = {}) { return {StatusCode::kSuccess, std::move(message)}; }

  bool succeeded() const { return code == StatusCode::kSuccess; }
  bool usable() const { return Usable(code); }
  /// "<code>: <message>" (or the code alone).
  std::string ToString() const;
};

}  // namespace hosmid

#endif  // HOSMID_CORE_STATUS_H_
