#include "estimators/sandwich_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "core/model_structure.h"
#include "estimators/output_error.h"
#include "estimators/residual_diagnostics.h"
#include "solvers/output_sensitivities.h"

namespace hosmid {
namespace {

constexpr std::size_t kMinBatchSamples = 16;
constexpr std::size_t kMinBatches = 8;

// Normalized autocorrelation of channel c of r (2N interleaved, excluded rows zero) at lag.
double Autocorrelation(const Eigen::VectorXd& r, int c, std::size_t lag) {
  const std::size_t n = static_cast<std::size_t>(r.size()) / 2;
  double energy = 0.0, product = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = r[static_cast<Eigen::Index>(2 * k + static_cast<std::size_t>(c))];
    energy += a * a;
    if (k + lag < n) product += a * r[static_cast<Eigen::Index>(2 * (k + lag) + static_cast<std::size_t>(c))];
  }
  return energy > 0.0 ? product / energy : 0.0;
}

// B: four times the first power-of-two lag at which both channels are decorrelated.
std::size_t BatchSamples(const Eigen::VectorXd& r) {
  const std::size_t n = static_cast<std::size_t>(r.size()) / 2;
  const std::size_t most = std::max<std::size_t>(kMinBatchSamples, n / kMinBatches);
  std::size_t lag = 1;
  while (4 * lag < most &&
         (std::abs(Autocorrelation(r, 0, lag)) >= kDecorrelated || std::abs(Autocorrelation(r, 1, lag)) >= kDecorrelated)) {
    lag *= 2;
  }
  return std::clamp<std::size_t>(4 * lag, kMinBatchSamples, most);
}

}  // namespace

UncertaintyReview ReviewUncertainty(const DifferentiatedDataset& dataset, const std::map<std::string, double>& fixed,
                                    bool no_springs, bool estimate_d, int substeps, Estimate* e) {
  UncertaintyReview review;
  if (!e->standard_errors || !e->initial_state) return review;
  const ResidualDiagnostics tests = DiagnoseResiduals(dataset, *e);
  review.residuals_white = !tests.available || (tests.theta.whiteness.passed && tests.psi.whiteness.passed);
  if (review.residuals_white) return review;
  if (!e->segment_starts.empty()) {
    review.note = "the residuals are not white: the standard errors assume they are and understate the errors "
                  "(not corrected for multiple-shooting fits)";
    return review;
  }
  const OutputErrorData data = ToOutputErrorData(dataset);
  SensitivityLayout layout;
  layout.with_inertia_difference = estimate_d;
  layout.extensions = StructureOf(e->parameters);
  layout.with_disturbance = e->disturbance.has_value();
  std::vector<double> measured;
  for (std::size_t k = 0; k < data.size(); ++k) measured.insert(measured.end(), {data.theta_measured[k], data.psi_measured[k]});
  PredictorInput predictor;
  predictor.measured = measured.data();
  predictor.excluded = data.excluded.empty() ? nullptr : data.excluded.data();
  predictor.disturbance = e->disturbance.value_or(Eigen::Vector2d::Zero());
  predictor.sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  const OutputTrajectory y = ComputeOutputTrajectory(ToModel(e->parameters), *e->initial_state, data.t, data.torque,
                                                     std::max(substeps, 1), layout, true,
                                                     e->disturbance ? &predictor : nullptr);
  if (!y.finite) return review;
  // The free columns, the residuals (excluded samples: zero rows).
  const std::vector<std::string> names = layout.ColumnNames();
  std::vector<Eigen::Index> free;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const bool held = fixed.count(names[i]) != 0 || (no_springs && (names[i] == "k1" || names[i] == "k3"));
    if (!held) free.push_back(static_cast<Eigen::Index>(i));
  }
  const auto m = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd j(y.jacobian.rows(), m);
  for (Eigen::Index c = 0; c < m; ++c) j.col(c) = y.jacobian.col(free[static_cast<std::size_t>(c)]);
  Eigen::VectorXd r = y.outputs - Eigen::Map<const Eigen::VectorXd>(measured.data(), y.outputs.size());
  for (std::size_t k = 0; k < data.excluded.size(); ++k) {
    if (data.excluded[k] == 0) continue;
    r.segment<2>(static_cast<Eigen::Index>(2 * k)).setZero();
    j.middleRows<2>(static_cast<Eigen::Index>(2 * k)).setZero();
  }
  // Equilibrated: Ĵ = J D⁻¹ of unit columns; Cov = D⁻¹ (ĴᵀĴ)⁻¹ Ω̂ (ĴᵀĴ)⁻¹ D⁻¹.
  const Eigen::VectorXd norms = j.colwise().norm().transpose();
  if ((norms.array() <= 0.0).any()) return review;
  const Eigen::MatrixXd scaled = j * norms.cwiseInverse().asDiagonal();
  review.batch_samples = BatchSamples(r);
  const std::size_t b = review.batch_samples;
  Eigen::MatrixXd omega = Eigen::MatrixXd::Zero(m, m);
  for (std::size_t first = 0; first < data.size(); first += b) {
    const auto rows = static_cast<Eigen::Index>(2 * (std::min(first + b, data.size()) - first));
    const auto top = static_cast<Eigen::Index>(2 * first);
    const Eigen::VectorXd g = scaled.middleRows(top, rows).transpose() * r.segment(top, rows);
    omega += g * g.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinV);
  const Eigen::VectorXd lambda = svd.singularValues().array().square();
  if (!(lambda[m - 1] > 1e-15 * lambda[0])) return review;
  const Eigen::MatrixXd inverse = svd.matrixV() * lambda.cwiseInverse().asDiagonal() * svd.matrixV().transpose();
  const Eigen::VectorXd sd =
      (inverse * omega * inverse).diagonal().cwiseSqrt().cwiseQuotient(norms);
  review.method = "sandwich";
  if (4 * b >= data.size() / 2) {
    // The residuals stay correlated over an eighth of the record: a handful of batches
    // cannot hold their variance, and the sandwich still understates it.
    review.note = fmt::format(
        "the residuals stay correlated over batches of {} samples (an eighth of the record): even the sandwich "
        "understates the errors; a process noise model (--noise-model process) or a longer record is needed",
        b);
  }
  for (Eigen::Index c = 0; c < m; ++c) {
    const std::string& name = names[static_cast<std::size_t>(free[static_cast<std::size_t>(c)])];
    double* slot = nullptr;
    const ParameterInfo* info = FindParameterInfo(name);
    if (info == nullptr) continue;  // x(t_0), the intensities: nuisances
    if (info->kind == ParameterKind::kCore) {
      for (int i = 0; i < 7; ++i) {
        if (kParameterNames[i] == name) slot = &(*e->standard_errors)[i];
      }
    } else if (e->extension_standard_errors.count(name)) {
      slot = &e->extension_standard_errors.at(name);
    }
    if (slot == nullptr || !std::isfinite(*slot) || !(*slot > 0.0)) continue;
    review.largest_inflation = std::max(review.largest_inflation, sd[c] / *slot);
    *slot = std::max(*slot, sd[c]);
  }
  return review;
}

}  // namespace hosmid
