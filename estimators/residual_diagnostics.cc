#include "estimators/residual_diagnostics.h"

#include <stdexcept>

#include <fmt/format.h>

#include "estimators/output_error.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

ResidualDiagnostics DiagnoseResiduals(const DifferentiatedDataset& data, const Estimate& estimate,
                                      const ResidualTestOptions& options) {
  ResidualDiagnostics d;
  if (!estimate.initial_state || !estimate.parameters.IsValid(nullptr)) return d;
  const std::vector<double> r = OutputErrorResiduals(ToOutputErrorData(data), estimate.parameters, *estimate.initial_state, 0);
  if (r.empty()) return d;
  return TestResiduals(r, data.torque, data.excluded, options);
}

ResidualDiagnostics TestResiduals(std::span<const double> r, std::span<const Eigen::Vector2d> torque,
                                  std::span<const unsigned char> excluded, const ResidualTestOptions& options) {
  ResidualDiagnostics d;
  const std::size_t n = torque.size();
  if (r.size() != 2 * n || (!excluded.empty() && excluded.size() != n)) {
    throw std::invalid_argument("residual tests: residuals, torques and exclusions differ in length");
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
  for (int c = 0; c < 2; ++c) {
    channels[c]->whiteness = WhitenessTest(e[c], options, excluded);
    const CorrelationTest a = InputCorrelationTest(e[c], u[0], options, excluded);
    const CorrelationTest b = InputCorrelationTest(e[c], u[1], options, excluded);
    const bool first = a.statistic / a.threshold >= b.statistic / b.threshold;
    channels[c]->input_correlation = first ? a : b;
    channels[c]->input = first ? "tau1" : "tau2";
  }
  d.available = true;
  return d;
}

std::string ResidualDiagnostics::Line() const {
  if (!available) return "residual tests: not available";
  auto word = [](bool passed) { return passed ? "passed" : "FAILED"; };
  return fmt::format(
      "residual tests: whiteness {} (theta {:.1f}, psi {:.1f}; limit {:.1f}), input correlation {} (theta "
      "{:.1f}, psi {:.1f}; limit {:.1f})",
      word(theta.whiteness.passed && psi.whiteness.passed), theta.whiteness.statistic, psi.whiteness.statistic,
      theta.whiteness.threshold, word(theta.input_correlation.passed && psi.input_correlation.passed),
      theta.input_correlation.statistic, psi.input_correlation.statistic, theta.input_correlation.threshold);
}

}  // namespace hosmid
