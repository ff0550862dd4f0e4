#include "solvers/global_search.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <nlopt.h>

#include "solvers/solver_logging.h"

namespace hosmid {
namespace {

// Initial trust region of each BOBYQA run: this fraction of the box's side.
constexpr double kInitialStepFraction = 0.1;

struct OptimizerDeleter {
  void operator()(nlopt_opt_s* o) const { nlopt_destroy(o); }
};

struct ObjectiveData {
  const GlobalObjective* f = nullptr;
  double non_finite_value = 0.0;
  int evaluations = 0;
};

double Trampoline(unsigned n, const double* x, double* gradient, void* data) {
  (void)gradient;  // BOBYQA is derivative-free: gradient is always null
  auto* d = static_cast<ObjectiveData*>(data);
  ++d->evaluations;
  const double value = (*d->f)(Eigen::Map<const Eigen::VectorXd>(x, static_cast<Eigen::Index>(n)));
  return std::isfinite(value) ? std::min(value, d->non_finite_value) : d->non_finite_value;
}

std::string ResultName(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "SUCCESS";
    case NLOPT_STOPVAL_REACHED: return "STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED: return "FTOL_REACHED";
    case NLOPT_XTOL_REACHED: return "XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED: return "MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED: return "MAXTIME_REACHED";
    case NLOPT_FAILURE: return "FAILURE";
    case NLOPT_INVALID_ARGS: return "INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY: return "OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED: return "ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP: return "FORCED_STOP";
    default: return fmt::format("NLOPT_{}", static_cast<int>(r));
  }
}

// `count` points in the box: the centre, then a Latin hypercube (one point per stratum
// of every coordinate, strata permuted independently, jittered inside the stratum).
std::vector<Eigen::VectorXd> StartPoints(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                         int count, std::uint64_t seed) {
  std::vector<Eigen::VectorXd> points;
  points.push_back(0.5 * (lower + upper));
  const int m = count - 1;
  if (m <= 0) return points;
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Index dim = lower.size();
  std::vector<std::vector<int>> strata(static_cast<std::size_t>(dim), std::vector<int>(static_cast<std::size_t>(m)));
  for (auto& s : strata) {
    std::iota(s.begin(), s.end(), 0);
    std::shuffle(s.begin(), s.end(), generator);
  }
  for (int j = 0; j < m; ++j) {
    Eigen::VectorXd x(dim);
    for (Eigen::Index i = 0; i < dim; ++i) {
      const double u = (strata[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] + unit(generator)) / m;
      x[i] = lower[i] + u * (upper[i] - lower[i]);
    }
    points.push_back(x);
  }
  return points;
}

}  // namespace

bool GlobalSearchOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (starts < 1) return fail(fmt::format("starts must be >= 1, got {}", starts));
  if (evaluations_per_start < 10) {
    return fail(fmt::format("evaluations_per_start must be >= 10, got {}", evaluations_per_start));
  }
  if (!(relative_x_tolerance > 0.0 && relative_x_tolerance < 1.0)) {
    return fail(fmt::format("relative_x_tolerance must be in (0, 1), got {}", relative_x_tolerance));
  }
  if (seed < 0) return fail(fmt::format("seed must be >= 0, got {}", seed));
  if (!std::isfinite(non_finite_value)) return fail("non_finite_value must be finite");
  return true;
}

GlobalSearchResult MinimizeGlobally(const GlobalObjective& f, const Eigen::VectorXd& lower,
                                    const Eigen::VectorXd& upper,
                                    const GlobalSearchOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("global search options: " + why);
  if (lower.size() == 0 || lower.size() != upper.size()) {
    throw std::invalid_argument("global search bounds: empty or of different sizes");
  }
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i])) {
      throw std::invalid_argument(fmt::format(
          "global search bounds: coordinate {} needs finite lower < upper, got [{}, {}]", i,
          lower[i], upper[i]));
    }
  }
  const auto dim = static_cast<unsigned>(lower.size());
  ObjectiveData data{&f, options.non_finite_value, 0};
  GlobalSearchResult result;
  result.value = options.non_finite_value;
  result.x = 0.5 * (lower + upper);
  bool found = false;  // some run ended with a finite value below non_finite_value
  std::string last_failure;  // NLopt result of the latest run, while nothing was found
  nlopt_result best_result = NLOPT_FAILURE;
  for (const Eigen::VectorXd& start :
       StartPoints(lower, upper, options.starts, static_cast<std::uint64_t>(options.seed))) {
    std::unique_ptr<nlopt_opt_s, OptimizerDeleter> opt(nlopt_create(NLOPT_LN_BOBYQA, dim));
    if (!opt) {
      if (!found) last_failure = "nlopt_create failed";
      break;
    }
    nlopt_set_lower_bounds(opt.get(), lower.data());
    nlopt_set_upper_bounds(opt.get(), upper.data());
    nlopt_set_min_objective(opt.get(), Trampoline, &data);
    nlopt_set_maxeval(opt.get(), options.evaluations_per_start);
    nlopt_set_xtol_rel(opt.get(), options.relative_x_tolerance);
    const Eigen::VectorXd step = kInitialStepFraction * (upper - lower);
    nlopt_set_initial_step(opt.get(), step.data());
    Eigen::VectorXd x = start;
    double value = options.non_finite_value;
    const int evaluations_before = data.evaluations;
    const nlopt_result r = nlopt_optimize(opt.get(), x.data(), &value);
    const int run = result.starts_run++;
    if (SolverVerbose()) {
      std::fputs(fmt::format("nlopt: BOBYQA run {} of {}: {} after {} evaluations, value {:.6g}\n", run + 1,
                             options.starts, ResultName(r), data.evaluations - evaluations_before, value)
                     .c_str(),
                 stderr);
    }
    if (r > 0 && std::isfinite(value) && value < result.value) {
      result.value = value;
      result.x = x;
      result.best_start = run;
      best_result = r;
      found = true;
    } else if (!found) {
      last_failure = ResultName(r);
    }
  }
  if (!found) {
    result.status = Status(StatusCode::kFailure,
                           fmt::format("no run reached a finite value below {:g} (NLopt: {})",
                                       options.non_finite_value, last_failure));
  } else {
    // Out of evaluations (or time): the best point is usable, but BOBYQA had not
    // converged there.
    const bool stopped_early = best_result == NLOPT_MAXEVAL_REACHED || best_result == NLOPT_MAXTIME_REACHED;
    result.status = Status(stopped_early ? StatusCode::kNotConverged : StatusCode::kSuccess,
                           fmt::format("best of {} runs: run {}, NLopt {}", result.starts_run,
                                       result.best_start, ResultName(best_result)));
  }
  result.evaluations = data.evaluations;
  return result;
}

}  // namespace hosmid
