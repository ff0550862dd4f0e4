#ifndef HOSMID_ESTIMATORS_RESIDUAL_DIAGNOSTICS_H_
#define HOSMID_ESTIMATORS_RESIDUAL_DIAGNOSTICS_H_

// The residual tests (core/residual_tests.h) of an estimate on the record it was fitted
// to: the model is simulated under the record's torques from the estimate's x(t_0), and
// each channel's residual is tested for whiteness and for correlation with τ1 and τ2
// (the worse of the two is reported). Glitch samples are left out.
//
// Quantized records (encoders, ADCs; docs/validation.md, "Quantized records"): the
// residual of a correct model is then the quantization error Q(y + n) − ŷ, which follows
// the slowly moving ŷ and is far from white. The tests run on the residual less its
// expectation given the model's output, r̃_k = ỹ_k − E[Q(ŷ_k + n)] with n ~ N(0, σ_n²)
// (σ_n by bisection: the σ at which the expected number of samples off the model's
// nearest level equals the count; ŷ taken as exact): white when the model is right,
// runs of ±q when it is not. A channel whose residual RMS is within the integrator's tolerance
// (kIntegratorToleranceRad: a noiseless record reproduced exactly) passes both tests.

#include <span>
#include <string>

#include <Eigen/Core>

#include "core/differentiated_dataset.h"
#include "core/residual_tests.h"
#include "estimators/estimator.h"

namespace hosmid {

struct ChannelResidualTests {
  CorrelationTest whiteness;
  CorrelationTest input_correlation;  // the worse of τ1 and τ2
  std::string input;                  // "tau1" or "tau2": which one
  double quantization_step = 0.0;     // q the tests conditioned on (0: not quantized), rad
  bool exact = false;                 // residual RMS within the integrator's tolerance
};

struct ResidualDiagnostics {
  bool available = false;  // false: the estimate has no x(t_0) or its model diverges
  ChannelResidualTests theta, psi;
  bool passed() const {
    return available && theta.whiteness.passed && psi.whiteness.passed && theta.input_correlation.passed &&
           psi.input_correlation.passed;
  }
  /// One line, e.g. "residual tests: whiteness passed (θ 2.1, ψ 1.8 ≤ 3.5), input correlation …".
  std::string Line() const;
};

ResidualDiagnostics DiagnoseResiduals(const DifferentiatedDataset& data, const Estimate& estimate,
                                      const ResidualTestOptions& options = {});

/// What the residuals of a fit that misses the noise point to, from their tests `d`:
/// correlated with a torque → an actuator effect the lag does not cover; not white but
/// uncorrelated with the torques → dynamics or a disturbance outside the model (a
/// resonance, vibration, another friction law); neither → noise that is not white or
/// Gaussian beyond what the screening removed.
/// ("the record holds an effect outside the model" when the tests are not available).
std::string WhatTheResidualsPointTo(const ResidualDiagnostics& d);

/// The first channel whose whiteness test failed with a lag correlation |r| of at least
/// `min_correlation`, described ("the theta residual follows itself (correlation 0.59 at
/// lag 1, whiteness 58.6 > 3.5)"); "" when none did or the tests are not available.
std::string ResidualsFollowThemselves(const ResidualDiagnostics& d, double min_correlation);

/// A `success` above `at_noise_ratio` × the angles' noise whose residuals follow themselves
/// (ResidualsFollowThemselves at kMisfitCorrelation, estimators/output_error.h) on the
/// record it was fitted to becomes kNotConverged, the message saying why; any other
/// status is left alone. At the noise the rule does not apply: a coarsely quantized record
/// sampled fast leaves runs in the conditioned residual of a correct fit (0.09° at 3 kHz:
/// |r| = 0.67 at 1.0003 × the noise).
void NoSuccessThatFollowsItself(const DifferentiatedDataset& data, double at_noise_ratio, Summary* s);

/// The tests on given residuals r = [θ_0, ψ_0, θ_1, ψ_1, …] (2N, rad, model − measured)
/// of a record with the torques u_k = [τ1, τ2] and the measured angles ỹ in the same
/// layout (empty: no quantization conditioning); samples marked in `excluded` (empty =
/// none) are left out. Each of the six tests is run at options.significance.
ResidualDiagnostics TestResiduals(std::span<const double> residuals, std::span<const Eigen::Vector2d> torque,
                                  std::span<const unsigned char> excluded, const ResidualTestOptions& options = {},
                                  std::span<const double> measured = {});

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_RESIDUAL_DIAGNOSTICS_H_
