#include "solvers/excitation_design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <fmt/format.h>
#include <nlopt.hpp>

#include "core/check.h"
#include "core/dynamics.h"
#include "core/zoh_integrator.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kMinLogAmplitude = -6.0;  // α bounds: a ∈ [e⁻⁶, 1]
constexpr double kMinLogGain = -3.0;       // β bounds: g ∈ [e⁻³, 1]
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Raised-cosine window: 0 → 1 over [0, fade], 1, then 1 → 0 over the last fade.
double Window(double s, double length, double fade) {
  auto rise = [fade](double x) {
    if (x <= 0.0) return 0.0;
    if (x >= fade) return 1.0;
    return 0.5 * (1.0 - std::cos(std::numbers::pi * x / fade));
  };
  return rise(s) * rise(length - s);
}

// Parameters p with [h, Jy, Jz, k1..k4] replaced by v (D and the extensions kept).
Parameters WithValues(const Parameters& p, const ParameterVector& v) {
  Parameters q = p;
  for (int i = 0; i < 7; ++i) SetParameter(&q, kParameterNames[i], v[i]);
  return q;
}

// The layout of x: α (2N), φ (2N), β (2), the levels ℓ (2M).
struct Layout {
  int n;
  int m;
  int size() const { return 4 * n + 2 + 2 * m; }
  int alpha(int c, int j) const { return c * n + j; }
  int phi(int c, int j) const { return 2 * n + c * n + j; }
  int beta(int c) const { return 4 * n + c; }
  int level(int c, int i) const { return 4 * n + 2 + c * m + i; }
};

// The design's torques on t at angle scale s = 1 (peaks g_c · max_torque).
TorqueProfile Torques(const std::vector<double>& x, const Layout& layout,
                      const std::vector<double>& frequencies, const std::vector<double>& t,
                      double max_torque, double fade) {
  TorqueProfile u{t, std::vector<double>(t.size()), std::vector<double>(t.size())};
  const double t0 = t.front(), length = t.back() - t.front();
  for (int c = 0; c < 2; ++c) {
    std::vector<double>& tau = c == 0 ? u.tau1 : u.tau2;
    double peak = 0.0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      const double s = t[k] - t0;
      double v = 0.0;
      for (int j = 0; j < layout.n; ++j) {
        v += std::exp(x[layout.alpha(c, j)]) *
             std::sin(kTwoPi * frequencies[j] * s + x[layout.phi(c, j)]);
      }
      if (layout.m > 0) {
        const int i = std::min(layout.m - 1, static_cast<int>(s / length * layout.m));
        v += x[layout.level(c, i)];
      }
      tau[k] = Window(s, length, fade) * v;
      peak = std::max(peak, std::abs(tau[k]));
    }
    const double gain = peak > 0.0 ? max_torque * std::exp(x[layout.beta(c)]) / peak : 0.0;
    for (double& v : tau) v *= gain;
  }
  return u;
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
  pass.bound = CramerRaoBound(p, u.t, torque, State4d::Zero(), 1.0);
  // The nonlinear response of the same RK4 model (outputs only, no sensitivities).
  SensitivityLayout layout;
  layout.inertia_difference_is_Jy = !p.D.has_value();
  const double dt = (u.t.back() - u.t.front()) / static_cast<double>(u.size() - 1);
  const OutputTrajectory y = ComputeOutputTrajectory(
      ToModel(p), State4d::Zero(), u.t, torque, AutomaticSubsteps(p, dt), layout, false);
  if (!y.finite) {
    pass.bound.regular = false;
    return pass;
  }
  for (std::size_t k = 0; k < 2 * u.size(); ++k) {
    pass.peak_angle = std::max(pass.peak_angle, std::abs(y.outputs[static_cast<Eigen::Index>(k)]));
  }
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

struct Problem {
  const ExcitationDesignOptions* options;
  const std::vector<Parameters>* priors;
  const std::vector<double>* grid;  // the design-rate grid
  const std::vector<double>* frequencies;
  Layout layout;
  const DesignProgress* progress;
  int evaluations = 0;
  double best = kInfinity;
  std::vector<double> best_x;
};

double Objective(const std::vector<double>& x, std::vector<double>& /*gradient*/, void* data) {
  Problem& p = *static_cast<Problem*>(data);
  ++p.evaluations;
  const TorqueProfile u = Torques(x, p.layout, *p.frequencies, *p.grid, p.options->max_torque_nm,
                                  p.options->fade_s);
  double value = kInfinity;
  try {
    value = RobustCriterion(*p.priors, u, p.options->max_angle_rad, p.options->criterion, nullptr);
  } catch (const std::invalid_argument&) {
    value = kInfinity;  // e.g. a vector of the robust set that the model rejects
  }
  if (value < p.best) {
    p.best = value;
    p.best_x = x;
  }
  if (*p.progress) (*p.progress)(p.evaluations, p.best);
  // NLopt needs finite values; a huge one steers it away.
  return std::isfinite(value) ? value : 1e300;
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
  if (segments < 0 || segments > 200) {
    return fail(fmt::format("segments must be 0 (automatic) to 200, got {}", segments));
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

  const int n = options.frequencies;
  result.frequencies_hz.resize(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double r = n == 1 ? 1.0 : static_cast<double>(j) / (n - 1);
    result.frequencies_hz[j] = options.min_frequency_hz *
                               std::pow(options.max_frequency_hz / options.min_frequency_hz, r);
  }
  const std::vector<double> grid = UniformTimeGrid(options.duration_s, options.design_rate_hz);
  const std::vector<double> full = UniformTimeGrid(options.duration_s, options.rate_hz);

  // Start: equal amplitudes (a = e⁻¹, room to grow and shrink), Schroeder phases
  // φ_j = −π j (j + 1) / N (low crest factor), channel 2 shifted by a quarter turn,
  // both channels at full torque.
  // Slews: the corner-to-corner time of the gyroscopic motion at full torque (θ̇ ≈ −τ2/h,
  // ψ̇ ≈ τ1/h): T = 2 θ_max h / τ_max; by default two levels per slew.
  const double slew_s = 2.0 * options.max_angle_rad * p.h / options.max_torque_nm;
  const int m = options.segments > 0
                    ? options.segments
                    : std::clamp(static_cast<int>(std::lround(2.0 * options.duration_s / slew_s)),
                                 4, 48);
  result.segments = m;
  result.slew_time_s = slew_s;
  const Layout layout{n, m};
  std::vector<double> x(static_cast<std::size_t>(layout.size())), lower(x.size()),
      upper(x.size()), step(x.size());
  for (int c = 0; c < 2; ++c) {
    // A bang-bang start: +1 while cos(π t / T) > 0 (centre to corner in T/2, then corner
    // to corner every T), evaluated at each level's midpoint.
    for (int i = 0; i < m; ++i) {
      const double middle = (i + 0.5) * options.duration_s / m;
      x[layout.level(c, i)] = std::cos(std::numbers::pi * middle / slew_s) >= 0.0 ? 1.0 : -1.0;
      lower[layout.level(c, i)] = -1.0;
      upper[layout.level(c, i)] = 1.0;
      step[layout.level(c, i)] = 0.5;
    }
    for (int j = 0; j < n; ++j) {
      x[layout.alpha(c, j)] = -4.0;
      lower[layout.alpha(c, j)] = kMinLogAmplitude;
      upper[layout.alpha(c, j)] = 0.0;
      step[layout.alpha(c, j)] = 1.0;
      const double schroeder = -std::numbers::pi * j * (j + 1) / n + 0.5 * std::numbers::pi * c;
      x[layout.phi(c, j)] = std::fmod(std::fmod(schroeder, kTwoPi) + kTwoPi, kTwoPi);
      lower[layout.phi(c, j)] = 0.0;
      upper[layout.phi(c, j)] = kTwoPi;
      step[layout.phi(c, j)] = 1.0;
    }
    x[layout.beta(c)] = 0.0;
    lower[layout.beta(c)] = kMinLogGain;
    upper[layout.beta(c)] = 0.0;
    step[layout.beta(c)] = 0.5;
  }

  Problem problem{&options, &priors, &grid, &result.frequencies_hz, layout, &progress, 0, kInfinity, {}};
  nlopt::opt optimizer(nlopt::LN_SBPLX, static_cast<unsigned>(x.size()));
  optimizer.set_lower_bounds(lower);
  optimizer.set_upper_bounds(upper);
  optimizer.set_initial_step(step);
  optimizer.set_min_objective(&Objective, &problem);
  optimizer.set_maxeval(options.max_evaluations);
  optimizer.set_ftol_rel(options.relative_tolerance);
  double minimum = 0.0;
  try {
    const nlopt::result code = optimizer.optimize(x, minimum);
    result.status = Status(
        code == nlopt::MAXEVAL_REACHED ? StatusCode::kNotConverged : StatusCode::kSuccess,
        fmt::format("NLopt SBPLX stopped with code {}", static_cast<int>(code)));
  } catch (const std::exception& e) {
    result.status = Status(problem.best_x.empty() ? StatusCode::kFailure : StatusCode::kSuccess,
                           fmt::format("NLopt SBPLX: {}", e.what()));
  }
  result.evaluations = problem.evaluations;
  if (problem.best_x.empty() || !std::isfinite(problem.best)) {
    result.status = Status(StatusCode::kFailure, "no design with a finite criterion was found");
    return result;
  }
  x = problem.best_x;
  result.design_criterion = problem.best;

  // The design on the full grid: scale for the angle limit on the prior's RK4 response,
  // then on the CVODE truth.
  result.torques = Torques(x, layout, result.frequencies_hz, full, options.max_torque_nm,
                           options.fade_s);
  const Pass pass = BoundAndPeak(p, result.torques);
  double s = pass.peak_angle > 0.0 ? std::min(1.0, options.max_angle_rad / pass.peak_angle) : 1.0;
  Scale(s, &result.torques);
  s *= EnforceAngleLimit(p, options.max_angle_rad, &result.torques);
  result.angle_scale = s;
  result.design = AssessExcitation(p, result.torques);

  result.reference = ScaledDefaultMultisine(p, full, options.max_torque_nm, options.max_angle_rad);
  result.reference_assessment = AssessExcitation(p, result.reference);
  {
    TorqueProfile coarse = ScaledDefaultMultisine(p, grid, options.max_torque_nm, options.max_angle_rad);
    result.reference_criterion =
        RobustCriterion(priors, coarse, options.max_angle_rad, options.criterion, nullptr);
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace hosmid
