#include "solvers/extension_scores.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <tuple>

#include <Eigen/Core>
#include <Eigen/QR>

#include "core/parallel.h"
#include "core/zoh_integrator.h"
#include "solvers/output_sensitivities.h"
#include "solvers/row_block_qr.h"

namespace hosmid {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// A projected column shorter than this share of its own norm lies in the span of the
// structure's columns (the group is collinear with it: offsets and biases at small
// deflections): no direction of its own.
constexpr double kCollinearColumnShare = 1e-8;

// The column roles of the union's sensitivity pass.
struct Columns {
  std::vector<int> current;                         // layout columns of the structure's unknowns
  std::vector<int> candidate;                       // layout columns of the candidates' parameters
  std::vector<ModelExtension> group;                // candidate column → its group
  std::vector<bool> nonnegative;                    // candidate column → its step must be ≥ 0
};

bool IsFixed(std::span<const std::string> fixed, std::string_view name) {
  return std::find(fixed.begin(), fixed.end(), name) != fixed.end();
}

// ΔRSS of the Gauss–Newton step on the candidate columns `use` (indices into the
// projected block R22 with right-hand side c2), the nonnegative ones held at 0 where
// their step would be negative.
double ProjectedDecrease(const Eigen::MatrixXd& r22, const Eigen::VectorXd& c2, const Eigen::VectorXd& norms,
                         std::vector<int> use, const std::vector<bool>& nonnegative) {
  while (true) {
    std::vector<int> kept;
    for (int j : use) {
      if (r22.col(j).norm() > kCollinearColumnShare * norms[j]) kept.push_back(j);
    }
    if (kept.empty()) return 0.0;
    Eigen::MatrixXd a(r22.rows(), static_cast<Eigen::Index>(kept.size()));
    for (std::size_t i = 0; i < kept.size(); ++i) a.col(static_cast<Eigen::Index>(i)) = r22.col(kept[i]);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
    const Eigen::Index m = a.cols();
    const Eigen::VectorXd z = (qr.householderQ().transpose() * c2).head(m);
    // min ‖c2 + A δ‖: δ = −R⁻¹ z.
    const Eigen::VectorXd step =
        -qr.matrixQR().topLeftCorner(m, m).triangularView<Eigen::Upper>().solve(z);
    int worst = -1;
    for (Eigen::Index i = 0; i < m; ++i) {
      const int j = kept[static_cast<std::size_t>(i)];
      if (nonnegative[static_cast<std::size_t>(j)] && step[i] < 0.0 &&
          (worst < 0 || step[i] < step[std::find(kept.begin(), kept.end(), worst) - kept.begin()])) {
        worst = j;
      }
    }
    if (worst < 0) return z.squaredNorm();
    use = kept;
    use.erase(std::find(use.begin(), use.end(), worst));
  }
}

// The record cut into its shooting pieces (their own data, the state each starts from).
std::vector<std::pair<OutputErrorData, State4d>> Pieces(const OutputErrorData& data, const State4d& x0,
                                                        std::span<const SegmentStart> segments) {
  std::vector<std::pair<OutputErrorData, State4d>> pieces;
  for (std::size_t j = 0; j <= segments.size(); ++j) {
    const auto from = static_cast<std::ptrdiff_t>(j == 0 ? 0 : segments[j - 1].begin);
    const auto to = static_cast<std::ptrdiff_t>(j < segments.size() ? segments[j].begin : data.size());
    OutputErrorData d;
    d.t.assign(data.t.begin() + from, data.t.begin() + to);
    d.torque.assign(data.torque.begin() + from, data.torque.begin() + to);
    d.theta_measured.assign(data.theta_measured.begin() + from, data.theta_measured.begin() + to);
    d.psi_measured.assign(data.psi_measured.begin() + from, data.psi_measured.begin() + to);
    if (!data.excluded.empty()) d.excluded.assign(data.excluded.begin() + from, data.excluded.begin() + to);
    pieces.emplace_back(std::move(d), j == 0 ? x0 : segments[j - 1].state);
  }
  return pieces;
}

// Σ r² over the included samples of p's residuals on the pieces (substeps as given), +∞ if
// the model diverges.
double ResidualSumOfSquares(const std::vector<std::pair<OutputErrorData, State4d>>& pieces, const Parameters& p,
                            int substeps) {
  double rss = 0.0;
  for (const auto& [piece, state] : pieces) {
    const double rms = OutputErrorResidualRms(piece, p, state, substeps);
    if (!std::isfinite(rms)) return kInfinity;
    rss += rms * rms * static_cast<double>(2 * piece.included());
  }
  return rss;
}

// The saturation's score: the largest RSS decrease of the limits' scan (each free limit in
// turn over kLimitScanFractions of the channel's largest command, `largest`, the other
// parameters held) from rss_at_p, the structure's, on the record's shooting pieces.
double SaturationDecrease(const std::vector<std::pair<OutputErrorData, State4d>>& pieces,
                          const StructureDefaults& largest, const Parameters& p, int substeps,
                          const ModelStructure& structure, std::span<const std::string> fixed, double rss_at_p) {
  ModelStructure with = structure;
  with.Set(ModelExtension::kSaturation);
  Parameters best = WithStructure(p, with, largest);
  double best_rss = rss_at_p;
  for (const auto& [limit_slot, largest_command, name] :
       {std::tuple{&Parameters::tau1_limit, largest.tau1_limit, "tau1_limit"},
        std::tuple{&Parameters::tau2_limit, largest.tau2_limit, "tau2_limit"}}) {
    if (IsFixed(fixed, name)) continue;
    // (Copies: clang 14 cannot capture a structured binding in a lambda.)
    const auto slot = limit_slot;
    const double limit = largest_command;
    // The fractions below 1 (1 clips nothing: rss_at_p) side by side; the first of
    // the smallest, as one after the other.
    std::array<double, kLimitScanFractions.size()> rss;
    rss.fill(kInfinity);
    const Parameters from = best;
    ParallelFor(kLimitScanFractions.size(), [&](std::size_t i) {
      if (!(kLimitScanFractions[i] < 1.0)) return;
      Parameters trial = from;
      trial.*slot = kLimitScanFractions[i] * limit;
      rss[i] = ResidualSumOfSquares(pieces, trial, substeps);
    });
    for (std::size_t i = 0; i < rss.size(); ++i) {
      if (rss[i] < best_rss) {
        best_rss = rss[i];
        best = from;
        best.*slot = kLimitScanFractions[i] * limit;
      }
    }
  }
  return std::max(0.0, rss_at_p - best_rss);
}

}  // namespace

std::optional<ExtensionScores> ScoreExtensions(const OutputErrorData& data, const Parameters& p,
                                               const State4d& x0, std::span<const SegmentStart> segments,
                                               int substeps, const ModelStructure& structure,
                                               std::span<const ModelExtension> candidates,
                                               std::span<const std::string> fixed, bool with_inertia_difference) {
  if (data.size() < 2 || !p.IsValid(nullptr) || !x0.allFinite()) return std::nullopt;
  if (substeps <= 0) {
    if (!segments.empty()) return std::nullopt;
    substeps = AccurateSubsteps(p, x0, data.t, data.torque);
  }
  const std::vector<double> r = OutputErrorResiduals(data, p, x0, substeps, segments);
  if (r.empty()) return std::nullopt;
  ExtensionScores scores;
  const auto included = [&](std::size_t k) { return data.excluded.empty() || data.excluded[k] == 0; };
  for (std::size_t k = 0; k < data.size(); ++k) {
    if (!included(k)) continue;
    scores.rss += r[2 * k] * r[2 * k] + r[2 * k + 1] * r[2 * k + 1];
    scores.residual_count += 2;
  }
  if (scores.residual_count == 0 || !std::isfinite(scores.rss)) return std::nullopt;
  for (ModelExtension e : candidates) scores.rss_decrease[e] = 0.0;  // groups without a column of their own

  // The union: the structure and every candidate with a sensitivity at its neutral value
  // (the lag through the delay's column; the saturation by its scan below).
  ModelStructure all = structure;
  bool lag_by_delay = false;
  for (ModelExtension e : candidates) {
    if (e == ModelExtension::kSaturation) continue;
    if (e == ModelExtension::kLag) {
      lag_by_delay = !structure.Has(ModelExtension::kDelay);
      if (lag_by_delay) all.Set(ModelExtension::kDelay);
      continue;
    }
    all.Set(e);
  }
  const StructureDefaults defaults = FitStartDefaults(data);
  const Parameters neutral = WithStructure(p, all, defaults);
  const std::vector<std::pair<OutputErrorData, State4d>> pieces = Pieces(data, x0, segments);
  SensitivityLayout layout;
  layout.with_inertia_difference = with_inertia_difference;
  layout.with_initial_state = true;
  layout.inertia_difference_is_Jy = true;
  layout.extensions = all;
  const std::vector<std::string> names = layout.ColumnNames();
  Columns columns;
  for (int i = 0; i < layout.size(); ++i) {
    const std::string& name = names[static_cast<std::size_t>(i)];
    if (i >= layout.initial_state_offset()) continue;  // each piece's own (below)
    if (IsFixed(fixed, name) || (!structure.springs && (name == "k1" || name == "k3"))) continue;
    const ParameterInfo& info = ParameterInfoOf(name);
    if (info.kind != ParameterKind::kExtension || structure.Has(info.extension)) {
      columns.current.push_back(i);
      continue;
    }
    columns.candidate.push_back(i);
    columns.group.push_back(info.extension);
    columns.nonnegative.push_back(info.sign == ParameterSign::kNonnegative);
  }

  const int m1 = static_cast<int>(columns.current.size());
  const int m2 = static_cast<int>(columns.candidate.size());
  if (m2 > 0) {
    // Each shooting piece's rows [x(t_begin) columns | shared | candidates | r] folded into
    // its own factor; its rows below the four state columns (the rest projected orthogonal
    // to them) into the record's.
    const int shared = m1 + m2 + 1;
    RowBlockQr qr(shared);
    const int width = layout.size();
    const int state = layout.initial_state_offset();
    const double sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
    const int jacobian_substeps = AutomaticJacobianSubsteps(substeps, neutral, sample_time_s);
    const ModelParameters<double> model = ToModel(neutral);
    Eigen::VectorXd row(4 + shared);
    std::size_t from = 0;  // the piece's first sample in the record
    for (const auto& [data_j, x_j] : pieces) {
      RowBlockQr piece(4 + shared);
      const bool finite = ChunkOutputSensitivities(
          model, x_j, data_j.t, data_j.torque, jacobian_substeps, layout,
          [&](std::size_t first, std::size_t count, const double*, const double* rows) {
            for (std::size_t i = 0; i < count; ++i) {
              const std::size_t k = from + first + i;
              if (!included(k)) continue;
              for (std::size_t c = 0; c < 2; ++c) {
                const double* sk = rows + (2 * i + c) * static_cast<std::size_t>(width);
                for (int m = 0; m < 4; ++m) row[m] = sk[state + m];
                for (int m = 0; m < m1; ++m) row[4 + m] = sk[columns.current[static_cast<std::size_t>(m)]];
                for (int m = 0; m < m2; ++m) row[4 + m1 + m] = sk[columns.candidate[static_cast<std::size_t>(m)]];
                row[4 + m1 + m2] = r[2 * k + c];
                piece.AddRow(row);
              }
            }
          });
      from += data_j.size();
      if (!finite) return std::nullopt;
      if (piece.rows() > 0) qr.AddRows(piece.R().bottomRightCorner(shared, shared));
    }
    const Eigen::MatrixXd& R = qr.R();
    const Eigen::MatrixXd r22 = R.block(m1, m1, m2, m2);
    const Eigen::VectorXd c2 = R.block(m1, m1 + m2, m2, 1);
    // Each candidate column's own norm (that of its row-stacked sensitivities).
    Eigen::VectorXd norms(m2);
    for (int j = 0; j < m2; ++j) norms[j] = R.col(m1 + j).head(m1 + j + 1).norm();
    for (ModelExtension e : candidates) {
      if (e == ModelExtension::kSaturation) continue;
      std::vector<int> use;
      std::vector<bool> nonnegative = columns.nonnegative;
      for (int j = 0; j < m2; ++j) {
        const ModelExtension g = columns.group[static_cast<std::size_t>(j)];
        if (g == e || (e == ModelExtension::kLag && lag_by_delay && g == ModelExtension::kDelay)) {
          use.push_back(j);
          if (e == ModelExtension::kLag) nonnegative[static_cast<std::size_t>(j)] = true;
        }
      }
      if (!use.empty()) scores.rss_decrease[e] = ProjectedDecrease(r22, c2, norms, use, nonnegative);
    }
  }

  if (std::find(candidates.begin(), candidates.end(), ModelExtension::kSaturation) != candidates.end()) {
    scores.rss_decrease[ModelExtension::kSaturation] =
        SaturationDecrease(pieces, defaults, p, substeps, structure, fixed, scores.rss);
  }
  return scores;
}

}  // namespace hosmid
