#include "estimators/residual_diagnostics.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "core/memo.h"
#include "core/outlier_screening.h"
#include "core/parallel.h"
#include "core/zoh_integrator.h"
#include "estimators/output_error.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

namespace {

// The pipeline diagnoses one estimate several times (the structure's rounds, the
// uncertainty review, the report): remembered, keyed by its residuals' key
// (OutputErrorResidualsKey) and the options.
RecentResults<ResidualDiagnostics>& DiagnosisMemo() {
  static RecentResults<ResidualDiagnostics> memo(8);
  return memo;
}

}  // namespace

ResidualDiagnostics DiagnoseResiduals(const DifferentiatedDataset& data, const Estimate& estimate,
                                      const ResidualTestOptions& options) {
  ResidualDiagnostics d;
  if (!estimate.initial_state || !estimate.parameters.IsValid(nullptr)) return d;
  const OutputErrorData record = ToOutputErrorData(data);
  std::vector<double> key = OutputErrorResidualsKey(record, estimate.parameters, *estimate.initial_state,
                                                    estimate.segment_starts, estimate.disturbance);
  key.insert(key.end(), {static_cast<double>(options.max_lag), options.significance, options.heteroscedastic ? 1.0 : 0.0});
  if (std::optional<ResidualDiagnostics> known = DiagnosisMemo().Find(key)) return *std::move(known);
  const std::vector<double> r = OutputErrorResiduals(record, estimate.parameters, *estimate.initial_state, 0,
                                                   estimate.segment_starts, estimate.disturbance);
  if (r.empty()) return d;
  std::vector<double> measured(2 * data.size());
  for (std::size_t k = 0; k < data.size(); ++k) {
    measured[2 * k] = data.theta_measured[k];
    measured[2 * k + 1] = data.psi_measured[k];
  }
  d = TestResiduals(r, data.torque, data.excluded, options, measured);
  DiagnosisMemo().Remember(std::move(key), d);
  return d;
}

std::string WhatTheResidualsPointTo(const ResidualDiagnostics& d) {
  if (!d.available) return "the record holds an effect outside the model (see model.candidates)";
  const ChannelResidualTests& worse =
      d.theta.input_correlation.statistic >= d.psi.input_correlation.statistic ? d.theta : d.psi;
  const char* channel = &worse == &d.theta ? "theta" : "psi";
  if (!d.theta.input_correlation.passed || !d.psi.input_correlation.passed) {
    return fmt::format("the {} residual is correlated with {} at lag {} (statistic {:.1f} > {:.1f}): an "
                       "actuator effect outside the model (a lag of another form, a torque nonlinearity, a gain "
                       "or limit the structure lacks)",
                       channel, worse.input, worse.input_correlation.worst_lag, worse.input_correlation.statistic,
                       worse.input_correlation.threshold);
  }
  if (!d.theta.whiteness.passed || !d.psi.whiteness.passed) {
    const ChannelResidualTests& w = d.theta.whiteness.statistic >= d.psi.whiteness.statistic ? d.theta : d.psi;
    return fmt::format("the residuals are not white ({} autocorrelation {:.1f} > {:.1f} at lag {}) but "
                       "uncorrelated with the torques: dynamics or a disturbance outside the model "
                       "(a resonance, vibration, another friction law)",
                       &w == &d.theta ? "theta" : "psi", w.whiteness.statistic, w.whiteness.threshold,
                       w.whiteness.worst_lag);
  }
  return "the residuals are white and uncorrelated with the torques: noise that is larger than the angles' "
         "own noise estimate (not white or not Gaussian), rather than a missing effect";
}

void NoSuccessThatFollowsItself(const DifferentiatedDataset& data, double at_noise_ratio, Summary* s) {
  if (s->status != StatusCode::kSuccess) return;
  const OutputErrorDetails* details = s->Details<OutputErrorDetails>();
  if (details == nullptr || !details->residual_to_noise_ratio || *details->residual_to_noise_ratio <= at_noise_ratio) {
    return;
  }
  const std::string misfit = ResidualsFollowThemselves(DiagnoseResiduals(data, s->estimate), kMisfitCorrelation);
  if (misfit.empty()) return;
  s->status = StatusCode::kNotConverged;
  s->message += "; " + misfit + ": a misfit as large as the noise — a local minimum, or an effect the model lacks";
}

std::string ResidualsFollowThemselves(const ResidualDiagnostics& d, double min_correlation) {
  if (!d.available) return "";
  for (const auto& [name, channel] : {std::pair{"theta", &d.theta}, std::pair{"psi", &d.psi}}) {
    const CorrelationTest& w = channel->whiteness;
    double r = 0.0;
    for (double v : w.values) r = std::max(r, std::abs(v));
    if (w.passed || !(r >= min_correlation)) continue;
    return fmt::format("the {} residual follows itself (correlation {:.2f} at lag {}, whiteness {:.1f} > {:.1f})",
                       name, r, w.worst_lag, w.statistic, w.threshold);
  }
  return "";
}

namespace {

// RMS of e over the included samples.
double RootMeanSquare(const std::vector<double>& e, std::span<const unsigned char> excluded) {
  double squares = 0.0;
  std::size_t counted = 0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    if (!excluded.empty() && excluded[k] != 0) continue;
    squares += e[k] * e[k];
    ++counted;
  }
  return counted > 0 ? std::sqrt(squares / static_cast<double>(counted)) : 0.0;
}

// E[Q(y + n)] for the quantizer of levels c + j q (rounding to the nearest) and
// n ~ N(0, σ²): Σ_j (c + j q) P(level j); the nearest level when σ is negligible.
double ExpectedQuantized(double y, double q, double c, double sigma) {
  const double nearest = c + q * std::round((y - c) / q);
  if (!(sigma > 1e-6 * q)) return nearest;
  const int reach = static_cast<int>(std::ceil(6.0 * sigma / q)) + 1;
  double expectation = 0.0;
  for (int j = -reach; j <= reach; ++j) {
    const double level = nearest + q * j;
    const double lo = (level - 0.5 * q - y) / (sigma * std::sqrt(2.0));
    const double hi = (level + 0.5 * q - y) / (sigma * std::sqrt(2.0));
    expectation += level * 0.5 * (std::erf(hi) - std::erf(lo));
  }
  return expectation;
}

// σ_n of the noise before the quantizer: the σ at which the expected number of samples
// whose measured level is not the model's nearest level, Σ_k P(Q(ŷ_k + n) ≠ nearest(ŷ_k)),
// equals the number counted (bisection on log σ; monotone in σ). A moment of the flips
// near the thresholds, where the tests are decided: the residual's variance less q²/12
// is too coarse for σ_n ≪ q.
double QuantizedNoiseSigma(const std::vector<double>& y, const std::vector<double>& e, double q, double offset,
                           std::span<const unsigned char> excluded) {
  std::vector<double> distance;  // of ŷ_k to its nearest level, in [0, q/2]
  std::size_t flips = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (!excluded.empty() && excluded[k] != 0) continue;
    const double model = y[k] + e[k];
    const double nearest = offset + q * std::round((model - offset) / q);
    distance.push_back(std::abs(model - nearest));
    if (std::abs(y[k] - nearest) > 1e-3 * q) ++flips;
  }
  if (distance.empty() || flips == 0) return 0.0;
  auto expected_flips = [&](double sigma) {
    double sum = 0.0;
    for (double d : distance) {
      const double a = (0.5 * q - d) / (sigma * std::sqrt(2.0)), b = (0.5 * q + d) / (sigma * std::sqrt(2.0));
      sum += 1.0 - 0.5 * (std::erf(a) + std::erf(b));
    }
    return sum;
  };
  double lo = std::log(1e-6 * q), hi = std::log(10.0 * q);
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (expected_flips(std::exp(mid)) < static_cast<double>(flips) ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

// Channel c's residual conditioned on quantization (the header comment), in place; the
// quantum q (0: not quantized, e unchanged).
double ConditionOnQuantization(std::vector<double>* e, std::span<const double> measured, int c,
                               std::span<const unsigned char> excluded) {
  const std::size_t n = e->size();
  std::vector<double> y(n);
  for (std::size_t k = 0; k < n; ++k) y[k] = measured[2 * k + static_cast<std::size_t>(c)];
  const double q = QuantizationStep(y);
  if (!(q > 0.0)) return 0.0;
  const double offset = y[0] - q * std::round(y[0] / q);
  // ŷ is taken as exact: an allowance for a fitted model's output error, RMS(r) √(p / N),
  // added to σ here made the true model fail whiteness (25 % of 16-bit records at lags
  // 11–13: the expectation's error is a smooth function of ŷ's distance to the
  // thresholds), and it does not whiten a systematic x(t_0) error either
  // (docs/validation.md, "Quantized records").
  const double sigma = QuantizedNoiseSigma(y, *e, q, offset, excluded);
  for (std::size_t k = 0; k < n; ++k) {
    const double model = y[k] + (*e)[k];  // ŷ = ỹ + (ŷ − ỹ)
    (*e)[k] = ExpectedQuantized(model, q, offset, sigma) - y[k];
  }
  return q;
}

}  // namespace

ResidualDiagnostics TestResiduals(std::span<const double> r, std::span<const Eigen::Vector2d> torque,
                                  std::span<const unsigned char> excluded, const ResidualTestOptions& options,
                                  std::span<const double> measured) {
  ResidualDiagnostics d;
  const std::size_t n = torque.size();
  if (r.size() != 2 * n || (!excluded.empty() && excluded.size() != n) || (!measured.empty() && measured.size() != 2 * n)) {
    throw std::invalid_argument("residual tests: residuals, torques, measured angles and exclusions differ in length");
  }
  std::vector<double> e[2], u[2];
  for (int c = 0; c < 2; ++c) {
    e[c].resize(n);
    u[c].resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      e[c][k] = r[2 * k + c];
      u[c][k] = torque[k][c];
    }
  }
  ChannelResidualTests* channels[2] = {&d.theta, &d.psi};
  // The two channels side by side (each writes its own tests: bit for bit one thread's).
  ParallelFor(2, [&](std::size_t channel) {
    const auto c = static_cast<int>(channel);
    channels[c]->exact = RootMeanSquare(e[c], excluded) <= kIntegratorToleranceRad;
    if (!measured.empty() && !channels[c]->exact) {
      channels[c]->quantization_step = ConditionOnQuantization(&e[c], measured, c, excluded);
    }
    ResidualTestOptions channel_options = options;
    channel_options.heteroscedastic = options.heteroscedastic || channels[c]->quantization_step > 0.0;
    channels[c]->whiteness = WhitenessTest(e[c], channel_options, excluded);
    const CorrelationTest a = InputCorrelationTest(e[c], u[0], channel_options, excluded);
    const CorrelationTest b = InputCorrelationTest(e[c], u[1], channel_options, excluded);
    const bool first = a.statistic / a.threshold >= b.statistic / b.threshold;
    channels[c]->input_correlation = first ? a : b;
    channels[c]->input = first ? "tau1" : "tau2";
    if (channels[c]->exact) {
      // A noiseless record reproduced to the integrator's tolerance: what is left is
      // numerical error, not a property of the model.
      channels[c]->whiteness.passed = channels[c]->input_correlation.passed = true;
    }
  });
  d.available = true;
  return d;
}

std::string ResidualDiagnostics::Line() const {
  if (!available) return "residual tests: not available";
  if (theta.exact && psi.exact) return "residual tests: passed (residual within the integrator's tolerance: exact)";
  auto word = [](bool passed) { return passed ? "passed" : "FAILED"; };
  return fmt::format(
      "residual tests: whiteness {} (theta {:.1f}, psi {:.1f}; limit {:.1f}), input correlation {} (theta "
      "{:.1f}, psi {:.1f}; limit {:.1f})",
      word(theta.whiteness.passed && psi.whiteness.passed), theta.whiteness.statistic, psi.whiteness.statistic,
      theta.whiteness.threshold, word(theta.input_correlation.passed && psi.input_correlation.passed),
      theta.input_correlation.statistic, psi.input_correlation.statistic, theta.input_correlation.threshold);
}

}  // namespace hosmid
