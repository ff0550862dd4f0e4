#include "solvers/differentiator_tuning.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <fmt/format.h>
#include <nlopt.hpp>

#include "core/differentiator.h"

namespace hosmid {
namespace {

// A reference signal: f = Σ a_j sin(ω_j t + φ_j) with Σ a_j ω_j^{n+1} = 1, so
// sup |f^(n+1)| ≤ 1 = L, and its derivatives in closed form.
struct ReferenceSignal {
  std::vector<double> samples;            // noisy f_k
  std::vector<double> first, second;      // exact f', f''
};

std::vector<ReferenceSignal> MakeSignals(const DifferentiatorTuningOptions& o) {
  std::mt19937_64 generator(o.seed);
  std::uniform_real_distribution<double> frequency(0.5, 2.0);  // rad/s, well sampled at τ ≤ 0.05 s
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::uniform_real_distribution<double> weight(0.2, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::size_t n = static_cast<std::size_t>(std::lround(o.duration_s / o.sample_time_s)) + 1;
  std::vector<ReferenceSignal> signals(static_cast<std::size_t>(o.signals));
  for (ReferenceSignal& s : signals) {
    double omega[4], a[4], phi[4], total = 0.0;
    for (int j = 0; j < 4; ++j) {
      omega[j] = frequency(generator);
      phi[j] = phase(generator);
      a[j] = weight(generator);
      total += a[j] * std::pow(omega[j], o.order + 1);
    }
    for (double& v : a) v /= total;
    s.samples.resize(n);
    s.first.resize(n);
    s.second.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * o.sample_time_s;
      double f = 0, f1 = 0, f2 = 0;
      for (int j = 0; j < 4; ++j) {
        const double arg = omega[j] * t + phi[j];
        f += a[j] * std::sin(arg);
        f1 += a[j] * omega[j] * std::cos(arg);
        f2 -= a[j] * omega[j] * omega[j] * std::sin(arg);
      }
      s.samples[k] = f + o.noise_sigma * noise(generator);
      s.first[k] = f1;
      s.second[k] = f2;
    }
  }
  return signals;
}

// Worst max |z_i − f^(i)|, i = 1, 2, over the signals after skip_s.
std::vector<double> Errors(const DifferentiatorTuningOptions& o,
                           const std::vector<ReferenceSignal>& signals,
                           const std::vector<double>& non_recursive) {
  LevantOptions d;
  d.order = o.order;
  d.hosm.discretization = o.discretization;
  d.hosm.lipschitz = 1.0;
  d.hosm.gain_set = GainSet::kUser;
  d.hosm.user_gains = non_recursive;
  const std::unique_ptr<Differentiator> differentiator = MakeDifferentiator(d);
  std::vector<double> worst(2, 0.0);
  const std::size_t skip = static_cast<std::size_t>(std::lround(o.skip_s / o.sample_time_s));
  for (const ReferenceSignal& s : signals) {
    const DerivativeEstimates e = differentiator->Differentiate(s.samples, o.sample_time_s);
    for (std::size_t k = skip; k < s.samples.size(); ++k) {
      const double e1 = std::abs(e.first[k] - s.first[k]);
      const double e2 = std::abs(e.second[k] - s.second[k]);
      worst[0] = std::max(worst[0], std::isfinite(e1) ? e1 : 1e300);
      worst[1] = std::max(worst[1], std::isfinite(e2) ? e2 : 1e300);
    }
  }
  return worst;
}

struct Problem {
  const DifferentiatorTuningOptions* options;
  const std::vector<ReferenceSignal>* signals;
  std::vector<double> published_recursive;
  std::vector<double> published_errors;
  int evaluations = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
};

double Cost(const Problem& p, const std::vector<double>& errors) {
  double cost = 0.0;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    cost = std::max(cost, errors[i] / p.published_errors[i]);
  }
  return std::min(cost, 1e12);
}

// x = log(λ / λ_published), recursive gains.
std::vector<double> GainsFromX(const Problem& p, const std::vector<double>& x) {
  std::vector<double> recursive(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) recursive[i] = p.published_recursive[i] * std::exp(x[i]);
  return RecursiveToNonRecursive(recursive);
}

double Objective(const std::vector<double>& x, std::vector<double>& /*gradient*/, void* data) {
  Problem& p = *static_cast<Problem*>(data);
  ++p.evaluations;
  const double cost = Cost(p, Errors(*p.options, *p.signals, GainsFromX(p, x)));
  if (cost < p.best_cost) {
    p.best_cost = cost;
    p.best_x = x;
  }
  return cost;
}

}  // namespace

bool DifferentiatorTuningOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why != nullptr) *why = std::move(m);
    return false;
  };
  if (order < 2 || order > MaxOrder(reference_gains)) {
    return fail(fmt::format("tuning order must be 2 to {}, got {}", MaxOrder(reference_gains), order));
  }
  if (reference_gains == GainSet::kUser) return fail("reference gains must be a published set");
  if (!(sample_time_s > 0.0) || !(noise_sigma >= 0.0) || !std::isfinite(noise_sigma)) {
    return fail("sample time must be positive and noise non-negative");
  }
  if (signals < 1) return fail("need at least one reference signal");
  if (!(duration_s > skip_s) || skip_s < 0.0 || duration_s / sample_time_s < 100.0) {
    return fail("need duration > skip >= 0 and at least 100 samples");
  }
  if (!(bound_factor > 1.0)) return fail("bound factor must exceed 1");
  if (max_evaluations < 1) return fail("need at least one evaluation");
  if (!(relative_tolerance > 0.0)) return fail("relative tolerance must be positive");
  return true;
}

double EvaluateDifferentiatorGains(const DifferentiatorTuningOptions& options,
                                   const std::vector<double>& non_recursive_gains,
                                   std::vector<double>* errors) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const std::vector<ReferenceSignal> signals = MakeSignals(options);
  Problem p{&options, &signals, RecursiveGains(options.reference_gains, options.order), {}, 0,
            std::numeric_limits<double>::infinity(), {}};
  p.published_errors = Errors(options, signals, NonRecursiveGains(options.reference_gains, options.order));
  const std::vector<double> e = Errors(options, signals, non_recursive_gains);
  if (errors != nullptr) *errors = e;
  return Cost(p, e);
}

DifferentiatorTuningResult TuneDifferentiatorGains(const DifferentiatorTuningOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const std::vector<ReferenceSignal> signals = MakeSignals(options);
  DifferentiatorTuningResult result;
  result.published_recursive = RecursiveGains(options.reference_gains, options.order);
  result.published_non_recursive = RecursiveToNonRecursive(result.published_recursive);
  Problem p{&options, &signals, result.published_recursive, {}, 0,
            std::numeric_limits<double>::infinity(), {}};
  p.published_errors = Errors(options, signals, result.published_non_recursive);
  result.published_errors = p.published_errors;

  const unsigned dimension = static_cast<unsigned>(options.order + 1);
  nlopt::opt optimizer(nlopt::LN_BOBYQA, dimension);
  const double span = std::log(options.bound_factor);
  optimizer.set_lower_bounds(std::vector<double>(dimension, -span));
  optimizer.set_upper_bounds(std::vector<double>(dimension, span));
  optimizer.set_initial_step(std::vector<double>(dimension, 0.25 * span));
  optimizer.set_min_objective(&Objective, &p);
  optimizer.set_maxeval(options.max_evaluations);
  optimizer.set_ftol_rel(options.relative_tolerance);
  std::vector<double> x(dimension, 0.0);
  double minimum = 0.0;
  try {
    const nlopt::result code = optimizer.optimize(x, minimum);
    result.status = Status(
        code == nlopt::MAXEVAL_REACHED ? StatusCode::kNotConverged : StatusCode::kSuccess,
        fmt::format("NLopt BOBYQA stopped with code {}", static_cast<int>(code)));
  } catch (const std::exception& e) {
    // NLopt reports round-off limits and failures by exception; keep the best point.
    result.status = Status(p.best_x.empty() ? StatusCode::kFailure : StatusCode::kSuccess,
                           fmt::format("NLopt BOBYQA: {}", e.what()));
  }
  if (!p.best_x.empty()) x = p.best_x;
  result.evaluations = p.evaluations;
  result.tuned_non_recursive = GainsFromX(p, x);
  result.tuned_recursive = NonRecursiveToRecursive(result.tuned_non_recursive);
  result.tuned_errors = Errors(options, signals, result.tuned_non_recursive);
  result.tuned_cost = Cost(p, result.tuned_errors);
  return result;
}

}  // namespace hosmid
