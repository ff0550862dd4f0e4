#ifndef HOSMID_SOLVERS_GLOBAL_SEARCH_H_
#define HOSMID_SOLVERS_GLOBAL_SEARCH_H_

// Bounded, derivative-free global minimization with NLopt (inside the .cc only):
// a multistart of local BOBYQA runs (NLOPT_LN_BOBYQA, Powell's bound-constrained
// quadratic-model method) from the centre of the box and from fixed-seed
// Latin-hypercube points. The output-error estimator uses it on log-parameters when no
// usable start exists (docs/conventions.md §4), then polishes the best point with Ceres.

#include <functional>
#include <string>

#include <Eigen/Core>

#include "core/status.h"

namespace hosmid {

struct GlobalSearchOptions {
  // Local runs: the box centre first, then Latin-hypercube points.
  int starts = 6;
  // Objective evaluations allowed per local run.
  int evaluations_per_start = 400;
  // Relative tolerance on x of each local run (NLopt xtol_rel).
  double relative_x_tolerance = 1e-6;
  // Seed of the Latin-hypercube generator (std::mt19937_64), >= 0.
  int seed = 1;
  // Value substituted for a non-finite objective (e.g. a diverging model).
  double non_finite_value = 1e10;

  bool IsValid(std::string* why) const;
};

struct GlobalSearchResult {
  Eigen::VectorXd x;      // best point found
  double value = 0.0;     // objective there
  int evaluations = 0;    // objective calls, all runs
  int starts_run = 0;     // local runs made
  int best_start = -1;    // which run found x (0 = box centre)
  // usable(): some run ended with a finite value below non_finite_value — kSuccess if
  // that run met its x tolerance (or another NLopt stopping test), kNotConverged if it
  // ran out of evaluations; else kFailure. The message names the NLopt result.
  Status status;
};

using GlobalObjective = std::function<double(const Eigen::VectorXd&)>;

/// Minimizes f over lower ≤ x ≤ upper. Throws std::invalid_argument on invalid options
/// or bounds (sizes differ, empty, non-finite, lower ≥ upper); NLopt failures end up in
/// status (kFailure if nothing finite was found).
GlobalSearchResult MinimizeGlobally(const GlobalObjective& f, const Eigen::VectorXd& lower,
                                    const Eigen::VectorXd& upper,
                                    const GlobalSearchOptions& options = {});

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_GLOBAL_SEARCH_H_
