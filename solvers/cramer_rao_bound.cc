#include "solvers/cramer_rao_bound.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "core/zoh_integrator.h"
#include "solvers/output_sensitivities.h"
#include "solvers/row_block_qr.h"

namespace hosmid {

bool CramerRaoOptions::IsValid(std::string* why) const {
  if (substeps < 0 || substeps > 64) {
    if (why != nullptr) *why = fmt::format("substeps must be in [0, 64] (0 = automatic), got {}", substeps);
    return false;
  }
  return true;
}

bool InverseFisherInformation(const Eigen::Ref<const Eigen::MatrixXd>& square_root_information,
                              double sigma_rad, Eigen::MatrixXd* covariance,
                              double* reciprocal_condition) {
  const Eigen::Index m = square_root_information.cols();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  covariance->setConstant(m, m, nan);
  *reciprocal_condition = 0.0;
  if (!square_root_information.allFinite()) return false;
  // Equilibrate: F = D (Âᵀ Â) D / σ² with Â = A D⁻¹ of unit columns; Â = U Σ Vᵀ gives
  // ÂᵀÂ = V Σ² Vᵀ without forming it.
  const Eigen::VectorXd norms = square_root_information.colwise().norm().transpose();
  if ((norms.array() <= 0.0).any()) return false;
  const Eigen::MatrixXd scaled = square_root_information * norms.cwiseInverse().asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinV);
  const Eigen::VectorXd lambda = svd.singularValues().array().square();  // descending
  const double largest = lambda[0];
  *reciprocal_condition = largest > 0.0 ? lambda[m - 1] / largest : 0.0;
  // Below ~1e-15 the smallest eigenvalue is rounding noise: the bound is unbounded.
  if (!(*reciprocal_condition > 1e-15)) return false;
  const Eigen::MatrixXd inverse =
      svd.matrixV() * lambda.cwiseInverse().asDiagonal() * svd.matrixV().transpose();
  *covariance = sigma_rad * sigma_rad * norms.cwiseInverse().asDiagonal() * inverse *
                norms.cwiseInverse().asDiagonal();
  return true;
}

CramerRaoBoundResult CramerRaoBound(const Parameters& p, const std::vector<double>& t,
                                    const std::vector<Eigen::Vector2d>& torque,
                                    const State4d& initial_state, double sigma_rad,
                                    const CramerRaoOptions& options) {
  p.Validate();
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("Cramér–Rao options: " + why);
  if (!(sigma_rad > 0.0 && std::isfinite(sigma_rad))) {
    throw std::invalid_argument(fmt::format("noise sigma must be positive, got {}", sigma_rad));
  }
  if (t.size() < 2 || torque.size() != t.size()) {
    throw std::invalid_argument("Cramér–Rao bound needs >= 2 samples and one torque per sample");
  }
  if (!initial_state.allFinite()) throw std::invalid_argument("initial state must be finite");
  SensitivityLayout layout;
  layout.with_initial_state = options.estimate_initial_state;
  layout.with_inertia_difference = options.estimate_inertia_difference;
  layout.inertia_difference_is_Jy = !p.D.has_value();
  // Σ S_kᵀ S_k = RᵀR, the sensitivity rows handed over in chunks (on two threads when
  // there are two: the rows and their order are the one-thread pass's) into a RowBlockQr.
  const int columns = layout.size();
  const auto width = static_cast<std::size_t>(columns);
  RowBlockQr factor(columns);
  double peak = 0.0;
  const bool finite = ChunkOutputSensitivities(
      ToModel(p), initial_state, t, torque,
      options.substeps > 0 ? options.substeps
                           : AutomaticSubsteps(p, (t.back() - t.front()) / static_cast<double>(t.size() - 1)),
      layout, [&](std::size_t, std::size_t count, const double* outputs, const double* rows) {
        for (std::size_t i = 0; i < 2 * count; ++i) {
          peak = std::max(peak, std::abs(outputs[i]));
          factor.AddRow(rows + i * width);
        }
      });

  CramerRaoBoundResult result;
  if (!finite) return result;
  result.peak_angle_rad = peak;
  result.regular = InverseFisherInformation(factor.R(), sigma_rad, &result.covariance,
                                            &result.reciprocal_condition_number);
  if (!result.regular) return result;
  const ParameterVector values = ToVector(p);
  for (int i = 0; i < 7; ++i) {
    result.standard_deviations[i] = std::sqrt(result.covariance(i, i));
    result.relative_standard_deviations[i] = result.standard_deviations[i] / std::abs(values[i]);
  }
  if (layout.with_inertia_difference) {
    result.inertia_difference_standard_deviation = std::sqrt(result.covariance(7, 7));
  }
  if (layout.with_initial_state) {
    State4d sd;
    const int o = layout.initial_state_offset();
    for (int i = 0; i < 4; ++i) sd[i] = std::sqrt(result.covariance(o + i, o + i));
    result.initial_state_standard_deviations = sd;
  }
  return result;
}

CramerRaoBoundResult CramerRaoBound(const Parameters& p, const TorqueProfile& u,
                                    const State4d& initial_state, double sigma_rad,
                                    const CramerRaoOptions& options) {
  if (u.tau1.size() != u.size() || u.tau2.size() != u.size()) {
    throw std::invalid_argument("torque profile columns differ in length");
  }
  std::vector<Eigen::Vector2d> torque(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) torque[k] = {u.tau1[k], u.tau2[k]};
  return CramerRaoBound(p, u.t, torque, initial_state, sigma_rad, options);
}

}  // namespace hosmid
