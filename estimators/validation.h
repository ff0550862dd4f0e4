#ifndef HOSMID_ESTIMATORS_VALIDATION_H_
#define HOSMID_ESTIMATORS_VALIDATION_H_

// Validation of an identified model on a record (docs/validation.md; the habits of
// MATLAB's `compare` and `resid`): the model is simulated under the record's torques and
// compared with the measured angles. Only what a new record cannot share with the fit is
// fitted: its initial state x(t_0), and the sensor offsets when the model has them —
// never the physical parameters. Then, per channel c ∈ {θ, ψ}:
//
//   fit %      100 (1 − ‖y_c − ŷ_c‖ / ‖y_c − mean(y_c)‖)
//   residual   RMS of e_c = y_c − ŷ_c beside the record's own noise σ̂_c
//              (EstimateNoiseSigma, core/savitzky_golay.h: the 6th-difference estimate)
//
// and the residual tests of core/residual_tests.h: whiteness of e_c (lags 1…25) and the
// cross-correlation of e_c with τ1 and τ2 (lags −25…25). The verdict is "consistent"
// when all of them pass, "mismatch" otherwise (the message names the failing tests).
// The overall false-alarm rate of the verdict is `significance` (1 %): each of the six
// tests (2 whiteness, 4 input correlations) is run at significance / 6 (Bonferroni).
// Glitch samples (core/outlier_screening.h) are left out of the fit, the figures and the
// tests.

#include <optional>
#include <string>
#include <vector>

#include "core/dynamics.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "core/residual_tests.h"
#include "core/status.h"
#include "estimators/residual_diagnostics.h"

namespace hosmid {

/// With a horizon, the fraction of each window whose angles its state is fitted to.
inline constexpr double kHorizonStateFraction = 0.25;

struct ValidationOptions {
  // Fit x(t_0) (and the offsets, when the model has them) to the record; false: simulate
  // from the given initial state as it is (the fit's own record: identify --plot).
  bool fit_initial_state = true;
  // Overall false-alarm rate of the verdict (dimensionless, in (0, 1)).
  double significance = 0.01;
  // Lags of the residual tests (whiteness 1…max_lag, input correlation −max_lag…max_lag).
  int max_lag = 25;
  // RK4 substeps per sample interval (0 = automatic, core/zoh_integrator.h).
  int substeps = 0;
  // Validation with a horizon (docs/validation.md, "A horizon"), s: the record cut into
  // windows of about this length, each simulated from a state fitted to the measured
  // angles of its first quarter, the figures over all windows together — for models whose
  // free simulation drifts (a spring-free gyroscope). 0 = the whole record from x(t_0).
  double horizon_s = 0.0;
  // With fit_initial_state = false: where each later segment of a multiple-shooting fit
  // starts, with its fitted state (identify --plot of a segmented fit: the figure shows
  // what the fit saw, each segment simulated from its own state). Increasing begins.
  std::vector<SegmentStart> segment_starts;

  bool IsValid(std::string* why) const;
};

struct ChannelValidation {
  double fit_percent = std::nan("");      // 100 (1 − ‖e‖/‖y − ȳ‖), %
  double residual_rms_rad = std::nan("");
  double noise_sigma_rad = std::nan("");  // the record's own noise estimate
};

struct Validation {
  // kSuccess when the simulation covers the record; otherwise (the model diverges under
  // these torques, the initial-state fit fails) the message says why and the verdict is
  // "mismatch".
  Status status;
  bool consistent = false;
  std::string verdict() const { return consistent ? "consistent" : "mismatch"; }
  // One line: what passed, or which tests failed and by how much.
  std::string message;
  ChannelValidation theta, psi;
  ResidualDiagnostics tests;           // per channel, at significance / 6 each
  Parameters parameters;               // the model, with the fitted offsets
  State4d initial_state = State4d::Zero();  // fitted (or given)
  // With a horizon: its length, the windows, and where each window after the first
  // starts with its fitted state.
  double horizon_s = 0.0;
  int windows = 1;
  std::vector<SegmentStart> window_starts;
  std::size_t excluded_samples = 0;    // glitches left out
  double significance = 0.01;
  int max_lag = 25;

  // The traces behind the figure: time, measured and simulated angles (rad), excluded.
  std::vector<double> t, theta_measured, psi_measured, theta_simulated, psi_simulated;
  std::vector<unsigned char> excluded;
};

/// Validates `model` on `record`. `initial_state` is the start of the initial-state fit
/// (or, with fit_initial_state = false, the state simulated from; required then); absent:
/// from the first samples. Throws std::invalid_argument on an invalid record, invalid
/// parameters or options; a model that does not reproduce the record is a "mismatch".
Validation ValidateModel(const Parameters& model, const std::optional<State4d>& initial_state,
                         const Recording& record, const ValidationOptions& options = {});

/// The validation document (docs/validation.md), pretty-printed with a final newline:
/// {"verdict", "message", "channels": {"theta": {"fit_percent", "residual_rms_rad",
///  "noise_sigma_rad"}, "psi": {…}}, "tests": {"whiteness": {"passed", "worst_lag",
///  "statistic", "threshold", "channel"}, "input_correlation": {…, "input"}},
///  "initial_state", "offsets" (when fitted), "model", "samples", "excluded_samples",
///  "significance", "max_lag", "input", "params"}.
std::string ValidationToJson(const Validation& v, const std::string& input, const std::string& params);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_VALIDATION_H_
