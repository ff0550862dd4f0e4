#include "estimators/sandwich_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "core/model_structure.h"
#include "core/parameters.h"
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
  const OutputErrorData data = ToOutputErrorData(dataset);
  SensitivityLayout layout;
  layout.with_inertia_difference = estimate_d;
  layout.extensions = StructureOf(e->parameters);
  layout.with_disturbance = e->disturbance.has_value();
  std::vector<double> measured;
  for (std::size_t k = 0; k < data.size(); ++k) measured.insert(measured.end(), {data.theta_measured[k], data.psi_measured[k]});
  // The free columns but the states (each shooting piece's own nuisances).
  const std::vector<std::string> names = layout.ColumnNames();
  const int state = layout.initial_state_offset();
  std::vector<Eigen::Index> free;
  for (std::size_t i = 0; i < names.size(); ++i) {
    // Held too: an extension parameter the fit's covariance held (no standard error: it
    // carries no information or is collinear with others, OutputErrorFitResult::unidentified).
    const bool unreported = static_cast<int>(i) < state &&
                            ParameterInfoOf(names[i]).kind == ParameterKind::kExtension &&
                            e->extension_standard_errors.count(names[i]) == 0;
    const bool held =
        unreported || fixed.count(names[i]) != 0 || (no_springs && (names[i] == "k1" || names[i] == "k3"));
    const bool own = static_cast<int>(i) >= state && static_cast<int>(i) < state + 4;
    if (!held && !own) free.push_back(static_cast<Eigen::Index>(i));
  }
  auto m = static_cast<Eigen::Index>(free.size());
  const auto rows_all = static_cast<Eigen::Index>(2 * data.size());
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(rows_all, m);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(rows_all);
  // Piece by piece (one without segments), each from its state: its rows with its own
  // x(t_begin) columns projected out (Frisch–Waugh–Lovell: the parameters' block of the
  // sandwich is the one of the projected columns, the states' batches folded in).
  std::vector<SegmentStart> pieces{{0, *e->initial_state}};
  pieces.insert(pieces.end(), e->segment_starts.begin(), e->segment_starts.end());
  PredictorInput predictor;  // a process noise model's fit has no segments
  predictor.measured = measured.data();
  predictor.excluded = data.excluded.empty() ? nullptr : data.excluded.data();
  predictor.disturbance = e->disturbance.value_or(Eigen::Vector2d::Zero());
  predictor.sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const std::size_t from = pieces[p].begin, to = p + 1 < pieces.size() ? pieces[p + 1].begin : data.size();
    if (!(from < to && to <= data.size())) return review;
    const auto first = static_cast<std::ptrdiff_t>(from), last = static_cast<std::ptrdiff_t>(to);
    const std::vector<double> t(data.t.begin() + first, data.t.begin() + last);
    const std::vector<Eigen::Vector2d> u(data.torque.begin() + first, data.torque.begin() + last);
    const OutputTrajectory y = ComputeOutputTrajectory(ToModel(e->parameters), pieces[p].state, t, u,
                                                       std::max(substeps, 1), layout, true,
                                                       e->disturbance && pieces.size() == 1 ? &predictor : nullptr);
    if (!y.finite) return review;
    const auto rows = static_cast<Eigen::Index>(2 * (to - from)), top = static_cast<Eigen::Index>(2 * from);
    Eigen::MatrixXd jp(rows, m);
    for (Eigen::Index c = 0; c < m; ++c) jp.col(c) = y.jacobian.col(free[static_cast<std::size_t>(c)]);
    Eigen::MatrixXd jx = y.jacobian.middleCols(state, 4);
    Eigen::VectorXd rp = y.outputs - Eigen::Map<const Eigen::VectorXd>(measured.data() + top, rows);
    for (std::size_t k = from; k < to && !data.excluded.empty(); ++k) {
      if (data.excluded[k] == 0) continue;
      const auto row = static_cast<Eigen::Index>(2 * (k - from));
      jp.middleRows<2>(row).setZero();
      jx.middleRows<2>(row).setZero();
      rp.segment<2>(row).setZero();
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(jx);
    // The thin Q (rows × rank): the full one would be rows × rows.
    const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, qr.rank());
    j.middleRows(top, rows) = jp - q * (q.transpose() * jp);
    r.segment(top, rows) = rp;
  }
  // A column that vanishes (a limit above every command: OutputErrorFitResult::unidentified)
  // is held, as in the fit's covariance.
  {
    std::vector<Eigen::Index> informed;
    for (Eigen::Index c = 0; c < m; ++c) {
      if (j.col(c).norm() > 0.0) informed.push_back(c);
    }
    if (static_cast<Eigen::Index>(informed.size()) < m) {
      Eigen::MatrixXd kept(rows_all, static_cast<Eigen::Index>(informed.size()));
      std::vector<Eigen::Index> columns;
      for (std::size_t c = 0; c < informed.size(); ++c) {
        kept.col(static_cast<Eigen::Index>(c)) = j.col(informed[c]);
        columns.push_back(free[static_cast<std::size_t>(informed[c])]);
      }
      j = std::move(kept);
      free = std::move(columns);
      m = static_cast<Eigen::Index>(free.size());
    }
  }
  // Every parameter fixed (only the states fitted): no standard error to review.
  if (m == 0) return review;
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
