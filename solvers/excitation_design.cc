#include "solvers/excitation_design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <fmt/format.h>
#include <nlopt.hpp>

#include "core/check.h"
#include "core/dynamics.h"
#include "core/zoh_integrator.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"
#include "solvers/solver_logging.h"

namespace hosmid {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Parameters p with [h, Jy, Jz, k1..k4] replaced by v (D and the extensions kept).
Parameters WithValues(const Parameters& p, const ParameterVector& v) {
  Parameters q = p;
  for (int i = 0; i < 7; ++i) SetParameter(&q, kParameterNames[i], v[i]);
  return q;
}

void Scale(double s, TorqueProfile* u) {
  for (double& v : u->tau1) v *= s;
  for (double& v : u->tau2) v *= s;
}

// One sensitivity pass: the bound at σ = 1 and the peak angle of the RK4 response.
struct Pass {
  CramerRaoBoundResult bound;
  double peak_angle = 0.0;
  double log_det = kInfinity;
};

Pass BoundAndPeak(const Parameters& p, const TorqueProfile& u) {
  Pass pass;
  std::vector<Eigen::Vector2d> torque(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) torque[k] = {u.tau1[k], u.tau2[k]};
  // The bound's own pass gives the nonlinear response of the RK4 model (its outputs at the
  // automatic substeps, bit for bit the outputs-only pass this used to run as well).
  pass.bound = CramerRaoBound(p, u.t, torque, State4d::Zero(), 1.0);
  pass.peak_angle = pass.bound.peak_angle_rad;
  if (pass.bound.regular) {
    const ParameterVector values = ToVector(p);
    const Eigen::MatrixXd relative = values.cwiseAbs().cwiseInverse().asDiagonal() *
                                     pass.bound.covariance.topLeftCorner(7, 7) *
                                     values.cwiseAbs().cwiseInverse().asDiagonal();
    const Eigen::LLT<Eigen::MatrixXd> llt(relative);
    if (llt.info() == Eigen::Success) {
      pass.log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    } else {
      pass.bound.regular = false;
    }
  }
  return pass;
}

// The criterion of `pass` after scaling the torques by s (F(s) = s² F(1)).
double Criterion(const Pass& pass, double s, DesignCriterion criterion) {
  if (!pass.bound.regular || !(s > 0.0)) return kInfinity;
  if (criterion == DesignCriterion::kMinimax) {
    return pass.bound.relative_standard_deviations.maxCoeff() / s;
  }
  return pass.log_det - 14.0 * std::log(s);
}

// The robust criterion over `priors` (the first is the prior): the scale s is set on the
// prior's response and applied to all.
double RobustCriterion(const std::vector<Parameters>& priors, const TorqueProfile& u,
                       double max_angle, DesignCriterion criterion, double* scale) {
  double worst = -kInfinity, s = 1.0;
  for (std::size_t i = 0; i < priors.size(); ++i) {
    const Pass pass = BoundAndPeak(priors[i], u);
    if (i == 0) {
      if (!pass.bound.regular || !(pass.peak_angle > 0.0)) return kInfinity;
      s = std::min(1.0, max_angle / pass.peak_angle);
    }
    worst = std::max(worst, Criterion(pass, s, criterion));
  }
  if (scale != nullptr) *scale = s;
  return std::isfinite(worst) ? worst : kInfinity;
}

// Scales u down until its peak angle on the CVODE response is ≤ max_angle; returns the
// factor applied.
double EnforceAngleLimit(const Parameters& p, double max_angle, TorqueProfile* u) {
  double total = 1.0;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const SimulationResult sim = Simulate(p, *u, SimulationOptions{});
    double peak = 0.0;
    for (const State4d& x : sim.states) peak = std::max({peak, std::abs(x[0]), std::abs(x[2])});
    if (peak <= max_angle) break;
    // Slightly below the linear estimate: the residual nonlinearity is then covered.
    const double s = 0.999 * max_angle / peak;
    Scale(s, u);
    total *= s;
  }
  return total;
}

// The L-BFGS problem: the dictionary's smoothed objective at one smoothing stage, with the
// best exact value (criterion at the limits) seen in any stage.
struct Problem {
  const ExcitationDictionary* dictionary;
  DesignCriterion criterion;
  ExcitationDictionary::Smoothing smoothing;
  const DesignProgress* progress;
  int evaluations = 0;
  double best = kInfinity;
  Eigen::VectorXd best_c;
};

double Objective(const std::vector<double>& x, std::vector<double>& gradient, void* data) {
  Problem& p = *static_cast<Problem*>(data);
  ++p.evaluations;
  const Eigen::Map<const Eigen::VectorXd> c(x.data(), static_cast<Eigen::Index>(x.size()));
  Eigen::VectorXd g;
  ExcitationDictionary::Exact exact;
  const double value =
      p.dictionary->Objective(c, p.criterion, p.smoothing, gradient.empty() ? nullptr : &g, &exact);
  if (exact.regular && exact.at_limits() < p.best) {
    p.best = exact.at_limits();
    p.best_c = c;
  }
  if (*p.progress) (*p.progress)(p.evaluations, p.best);
  if (!std::isfinite(value)) {
    // Singular: steer L-BFGS back (it backtracks on a larger value).
    std::fill(gradient.begin(), gradient.end(), 0.0);
    return 1e300;
  }
  if (!gradient.empty()) std::copy(g.data(), g.data() + g.size(), gradient.begin());
  return value;
}

}  // namespace

DesignCriterion ParseDesignCriterion(const std::string& name) {
  if (name == "minimax") return DesignCriterion::kMinimax;
  if (name == "d-optimal") return DesignCriterion::kDOptimal;
  throw std::invalid_argument(
      fmt::format("unknown criterion '{}' (known: minimax, d-optimal)", name));
}

std::string DesignCriterionName(DesignCriterion criterion) {
  return criterion == DesignCriterion::kMinimax ? "minimax" : "d-optimal";
}

bool ExcitationDesignOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why != nullptr) *why = std::move(m);
    return false;
  };
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(duration_s)) return fail(fmt::format("duration must be positive, got {} s", duration_s));
  if (!positive(rate_hz)) return fail(fmt::format("rate must be positive, got {} Hz", rate_hz));
  if (!positive(design_rate_hz) || design_rate_hz > rate_hz) {
    return fail(fmt::format("design rate must be in (0, rate = {} Hz], got {} Hz", rate_hz,
                            design_rate_hz));
  }
  if (!positive(max_torque_nm)) {
    return fail(fmt::format("max torque must be positive, got {} N·m", max_torque_nm));
  }
  if (!positive(max_angle_rad)) {
    return fail(fmt::format("max angle must be positive, got {} rad", max_angle_rad));
  }
  if (!positive(min_frequency_hz) || !(max_frequency_hz > min_frequency_hz) ||
      !std::isfinite(max_frequency_hz)) {
    return fail(fmt::format("need 0 < min frequency < max frequency, got {} and {} Hz",
                            min_frequency_hz, max_frequency_hz));
  }
  if (max_frequency_hz > 0.25 * design_rate_hz) {
    return fail(fmt::format("max frequency {} Hz exceeds a quarter of the design rate {} Hz",
                            max_frequency_hz, design_rate_hz));
  }
  if (frequencies < 1 || frequencies > 64) {
    return fail(fmt::format("frequencies must be 1 to 64, got {}", frequencies));
  }
  if (!(spacing_s >= 0.0) || !std::isfinite(spacing_s) ||
      spacing_s > 0.25 * (duration_s - 2.0 * fade_s)) {
    return fail(fmt::format("spacing must be 0 (automatic) or positive and at most a quarter of "
                            "the time between the fades, got {} s",
                            spacing_s));
  }
  if (spacing_s > 0.0 && spacing_s * design_rate_hz < 1.0) {
    return fail(fmt::format("spacing {} s is below one sample of the design rate", spacing_s));
  }
  if (!positive(fade_s)) return fail(fmt::format("fade must be positive, got {} s", fade_s));
  if (!(duration_s > 2.0 * fade_s)) {
    return fail(fmt::format("duration {} s must exceed the fade-in plus fade-out ({} s)",
                            duration_s, 2.0 * fade_s));
  }
  if (!(prior_spread >= 0.0 && prior_spread < 0.9)) {
    return fail(fmt::format("prior spread must be in [0, 0.9), got {}", prior_spread));
  }
  if (robust_vectors < 1 || robust_vectors > 100) {
    return fail(fmt::format("robust vectors must be 1 to 100, got {}", robust_vectors));
  }
  if (max_evaluations < 1) return fail("need at least one criterion evaluation");
  if (!positive(relative_tolerance)) return fail("relative tolerance must be positive");
  return true;
}

ExcitationAssessment AssessExcitation(const Parameters& p, const TorqueProfile& u) {
  ExcitationAssessment a;
  const Pass pass = BoundAndPeak(p, u);
  a.regular = pass.bound.regular;
  if (a.regular) {
    a.relative_crlb = pass.bound.relative_standard_deviations;
    Eigen::Index worst = 0;
    a.worst_relative_crlb = a.relative_crlb.maxCoeff(&worst);
    a.worst_parameter = static_cast<int>(worst);
    a.log_det_relative_covariance = pass.log_det;
  }
  for (std::size_t k = 0; k < u.size(); ++k) {
    a.peak_torque_nm[0] = std::max(a.peak_torque_nm[0], std::abs(u.tau1[k]));
    a.peak_torque_nm[1] = std::max(a.peak_torque_nm[1], std::abs(u.tau2[k]));
  }
  const SimulationResult sim = Simulate(p, u, SimulationOptions{});
  for (const State4d& x : sim.states) {
    a.peak_angle_rad[0] = std::max(a.peak_angle_rad[0], std::abs(x[0]));
    a.peak_angle_rad[1] = std::max(a.peak_angle_rad[1], std::abs(x[2]));
  }
  return a;
}

TorqueProfile ScaledDefaultMultisine(const Parameters& p, const std::vector<double>& t,
                                     double max_torque_nm, double max_angle_rad) {
  TorqueProfile u = MultisineExcitation(t);
  double peak = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    peak = std::max({peak, std::abs(u.tau1[k]), std::abs(u.tau2[k])});
  }
  HOSMID_CHECK(peak > 0.0);
  Scale(max_torque_nm / peak, &u);
  EnforceAngleLimit(p, max_angle_rad, &u);
  return u;
}

ExcitationDesignResult DesignExcitation(const Parameters& p, const ExcitationDesignOptions& options,
                                        const DesignProgress& progress) {
  p.Validate();
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("excitation design: " + why);
  const auto started = std::chrono::steady_clock::now();
  ExcitationDesignResult result;

  // The parameter set of the robust criterion: the prior first.
  std::vector<Parameters> priors{p};
  if (options.prior_spread > 0.0) {
    std::mt19937_64 generator(options.seed);
    std::bernoulli_distribution sign(0.5);
    const ParameterVector values = ToVector(p);
    for (int i = 0; i < options.robust_vectors; ++i) {
      ParameterVector v = values;
      for (int j = 0; j < 7; ++j) v[j] *= 1.0 + (sign(generator) ? 1.0 : -1.0) * options.prior_spread;
      priors.push_back(WithValues(p, v));
    }
  }

  // Burst frequencies: `frequencies` values evenly spaced over [min, max] (Hz).
  const int n = options.frequencies;
  result.frequencies_hz.resize(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double r = n == 1 ? 1.0 : static_cast<double>(j) / (n - 1);
    result.frequencies_hz[j] =
        options.min_frequency_hz + r * (options.max_frequency_hz - options.min_frequency_hz);
  }
  const std::vector<double> full = UniformTimeGrid(options.duration_s, options.rate_hz);
  const std::vector<double> design_grid = UniformTimeGrid(options.duration_s, options.design_rate_hz);

  // Slews: the corner-to-corner time of the gyroscopic motion at full torque (θ̇ ≈ −τ2/h,
  // ψ̇ ≈ τ1/h): T = 2 θ_max h / τ_max. Atom spacing Δ (automatic): a twentieth of a slew,
  // but at least 2.5 periods of the lowest burst frequency (so that a burst, 2Δ long,
  // resolves it) and at most an eighth of the time between the fades.
  const double slew_s = 2.0 * options.max_angle_rad * p.h / options.max_torque_nm;
  const double spacing_s =
      options.spacing_s > 0.0
          ? options.spacing_s
          : std::min(std::max(slew_s / 20.0, 2.5 / options.min_frequency_hz),
                     (options.duration_s - 2.0 * options.fade_s) / 8.0);
  ExcitationDictionaryOptions dictionary_options;
  dictionary_options.spacing_s = spacing_s;
  dictionary_options.burst_frequencies_hz = result.frequencies_hz;
  dictionary_options.fade_s = options.fade_s;
  dictionary_options.max_torque_nm = options.max_torque_nm;
  dictionary_options.max_angle_rad = options.max_angle_rad;
  const ExcitationDictionary dictionary(priors, design_grid, full, dictionary_options);
  result.spacing_s = dictionary.spacing_s();
  result.segments = dictionary.shifts();
  result.slew_time_s = slew_s;
  result.coefficients = dictionary.size();

  // L-BFGS from bang-bang slews with small random bursts, through smoothing stages that
  // approach the exact max (p-norms 8 → 512 over the limit ratios).
  Problem problem{&dictionary, options.criterion, {}, &progress, 0, kInfinity, {}};
  const ExcitationDictionary::Smoothing stages[] = {{8.0, 32.0}, {32.0, 128.0}, {128.0, 512.0}};
  const int per_stage = std::max(1, options.max_evaluations / 3);
  Eigen::VectorXd c = dictionary.Start(slew_s, 0.05, static_cast<unsigned>(options.seed));
  std::vector<double> x(c.data(), c.data() + c.size());
  std::string messages;
  bool budget_ran_out = false;
  for (const ExcitationDictionary::Smoothing& stage : stages) {
    problem.smoothing = stage;
    nlopt::opt optimizer(nlopt::LD_LBFGS, static_cast<unsigned>(x.size()));
    optimizer.set_min_objective(&Objective, &problem);
    optimizer.set_maxeval(per_stage);
    optimizer.set_ftol_rel(options.relative_tolerance);
    optimizer.set_vector_storage(20);
    double minimum = 0.0;
    const int evaluations_before = problem.evaluations;
    std::string stopped;  // NLopt's result, for the verbose report
    try {
      const nlopt::result code = optimizer.optimize(x, minimum);
      budget_ran_out = budget_ran_out || code == nlopt::MAXEVAL_REACHED;
      messages += fmt::format("{}{}", messages.empty() ? "" : ", ", static_cast<int>(code));
      stopped = fmt::format("{} ({})", nlopt_result_to_string(static_cast<nlopt_result>(code)),
                            static_cast<int>(code));
    } catch (const std::exception& e) {
      // L-BFGS gives up on round-off near a kink; the best point so far stands.
      messages += fmt::format("{}{}", messages.empty() ? "" : ", ", e.what());
      stopped = fmt::format("exception: {}", e.what());
    }
    if (SolverVerbose()) {
      std::fputs(fmt::format("nlopt: L-BFGS stage p-norms {:g}/{:g} (budget {}): {} after {} evaluations, "
                             "best criterion so far {:.6g}\n",
                             stage.criterion_power, stage.limit_power, per_stage, stopped,
                             problem.evaluations - evaluations_before, problem.best)
                     .c_str(),
                 stderr);
    }
    if (problem.best_c.size() > 0) {
      // Each stage starts from the best exact point.
      x.assign(problem.best_c.data(), problem.best_c.data() + problem.best_c.size());
    }
  }
  result.evaluations = problem.evaluations;
  if (problem.best_c.size() == 0 || !std::isfinite(problem.best)) {
    result.status = Status(StatusCode::kFailure, "no design with a regular bound was found");
    return result;
  }
  result.status = Status(budget_ran_out ? StatusCode::kNotConverged : StatusCode::kSuccess,
                         fmt::format("NLopt L-BFGS stages stopped with {}", messages));
  c = problem.best_c;
  const ExcitationDictionary::Exact exact = dictionary.Evaluate(c, options.criterion);
  c /= exact.peak_ratio;  // the largest ratio is now exactly 1 on the design grid
  result.design_criterion = options.criterion == DesignCriterion::kMinimax
                                ? exact.at_limits()
                                : 14.0 * std::log(exact.at_limits());

  // The design on the full grid: the peak torque, then the angle limit on the prior's RK4
  // response and on the CVODE truth.
  result.torques.t = full;
  dictionary.Torques(c, full, &result.torques.tau1, &result.torques.tau2);
  double peak_torque = 0.0;
  for (std::size_t k = 0; k < full.size(); ++k) {
    peak_torque = std::max({peak_torque, std::abs(result.torques.tau1[k]), std::abs(result.torques.tau2[k])});
  }
  double s = peak_torque > options.max_torque_nm ? options.max_torque_nm / peak_torque : 1.0;
  Scale(s, &result.torques);
  const Pass pass = BoundAndPeak(p, result.torques);
  if (pass.peak_angle > options.max_angle_rad) {
    const double t = options.max_angle_rad / pass.peak_angle;
    Scale(t, &result.torques);
    s *= t;
  }
  s *= EnforceAngleLimit(p, options.max_angle_rad, &result.torques);
  result.angle_scale = s;
  result.design = AssessExcitation(p, result.torques);

  result.reference = ScaledDefaultMultisine(p, full, options.max_torque_nm, options.max_angle_rad);
  result.reference_assessment = AssessExcitation(p, result.reference);
  {
    TorqueProfile coarse =
        ScaledDefaultMultisine(p, design_grid, options.max_torque_nm, options.max_angle_rad);
    result.reference_criterion =
        RobustCriterion(priors, coarse, options.max_angle_rad, options.criterion, nullptr);
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace hosmid
