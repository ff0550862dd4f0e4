#ifndef HOSMID_SOLVERS_NEWTON_RAPHSON_H_
#define HOSMID_SOLVERS_NEWTON_RAPHSON_H_

// Scalar Newton–Raphson, x ← x − f(x) / f'(x), for roots that must stay above a bound
// (e.g. a positive moment of inertia, Eq. 31). Header-only: the function is a template
// parameter, so each use is inlined; no third-party library. The outcome is a Status
// (core/status.h) whose message is the reason Newton stopped.

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/status.h"

namespace hosmid {

struct NewtonRaphsonOptions {
  int max_iterations = 50;          // upper bound on Newton steps
  double relative_tolerance = 1e-13;  // stop when |Δx| ≤ tol · |x|
  // Iterates are kept strictly above this bound: a step that would cross it is replaced
  // by halving the distance to it (a damped step). −∞ = no bound.
  double lower_bound = -std::numeric_limits<double>::infinity();
};

struct NewtonRaphsonResult {
  double x = std::numeric_limits<double>::quiet_NaN();  // last iterate
  double f = std::numeric_limits<double>::quiet_NaN();  // f(x) at the last iterate
  int iterations = 0;        // Newton steps taken (function evaluations − 1)
  int damped_steps = 0;      // steps shortened to stay above lower_bound
  // kSuccess "converged" (|Δx| ≤ tol · |x| or f(x) = 0); kNotConverged "iteration limit
  // reached" (x usable); kIllConditioned "zero derivative" (f'(x) = 0 or not finite);
  // kFailure "function not finite".
  Status status{StatusCode::kNotConverged, "iteration limit reached"};
};

/// Finds a root of f from x0. `value_and_derivative(x)` returns {f(x), f'(x)}.
/// Requires x0 > options.lower_bound.
template <typename Function>
NewtonRaphsonResult NewtonRaphson(Function&& value_and_derivative, double x0,
                                  const NewtonRaphsonOptions& options = {}) {
  NewtonRaphsonResult result;
  double x = x0;
  for (int iteration = 0;; ++iteration) {
    const std::pair<double, double> fd = value_and_derivative(x);
    result.x = x;
    result.f = fd.first;
    result.iterations = iteration;
    if (!std::isfinite(fd.first)) {
      result.status = Status(StatusCode::kFailure, "function not finite");
      return result;
    }
    if (fd.first == 0.0) {
      result.status = Status::Success("converged");
      return result;
    }
    if (iteration == options.max_iterations) {
      result.status = Status(StatusCode::kNotConverged, "iteration limit reached");
      return result;
    }
    if (!(std::isfinite(fd.second) && fd.second != 0.0)) {
      result.status = Status(StatusCode::kIllConditioned, "zero derivative");
      return result;
    }
    double next = x - fd.first / fd.second;
    if (!(next > options.lower_bound)) {
      // Damped step: halve the distance to the bound instead of crossing it.
      next = options.lower_bound + 0.5 * (x - options.lower_bound);
      ++result.damped_steps;
    }
    const double step = next - x;
    x = next;
    if (std::abs(step) <= options.relative_tolerance * std::abs(x)) {
      const std::pair<double, double> last = value_and_derivative(x);
      result.x = x;
      result.f = last.first;
      result.iterations = iteration + 1;
      result.status = std::isfinite(last.first)
                          ? Status::Success("converged")
                          : Status(StatusCode::kFailure, "function not finite");
      return result;
    }
  }
}

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_NEWTON_RAPHSON_H_
