#include "solvers/output_error_uncertainty.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/SVD>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "solvers/cramer_rao_bound.h"
#include "solvers/solver_logging.h"

namespace hosmid {
namespace {

// r(z) = A (z − z₀): a linear least-squares problem whose Gauss–Newton covariance
// (AᵀA)⁻¹ is that of any problem with the same JᵀJ = AᵀA at z₀. With A = R_z / σ̂
// (R_z the triangular factor of the trajectory's Jacobian in z coordinates, σ̂-whitened)
// ceres::Covariance on it gives the output-error covariance from an m × m Jacobian
// instead of the 2N × m one.
class SquareRootInformationCost final : public ceres::CostFunction {
 public:
  SquareRootInformationCost(Eigen::MatrixXd a, Eigen::VectorXd z0) : a_(std::move(a)), z0_(std::move(z0)) {
    set_num_residuals(static_cast<int>(a_.rows()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(a_.cols()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> z(parameters[0], a_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, a_.rows()) = a_ * (z - z0_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<RowMajorMatrix>(jacobians[0], a_.rows(), a_.cols()) = a_;
    }
    return true;
  }

 private:
  Eigen::MatrixXd a_;
  Eigen::VectorXd z0_;
};

// Below this reciprocal condition of the Fisher information ceres::Covariance would fail
// its own rank test (and log it): it is not called.
constexpr double kMinCovarianceReciprocalCondition = 1e-14;

// The square-root information R (m × m, physical units) restricted to the free columns:
// R(:, free) has (R(:, free))ᵀ R(:, free) = F(free, free) σ², the information of the free
// parameters with the fixed ones known.
Eigen::MatrixXd FreeColumns(const Eigen::MatrixXd& r, const std::vector<int>& free) {
  Eigen::MatrixXd out(r.rows(), static_cast<Eigen::Index>(free.size()));
  for (std::size_t j = 0; j < free.size(); ++j) out.col(static_cast<Eigen::Index>(j)) = r.col(free[j]);
  return out;
}

// Writes per-column standard deviations (free columns, in order) into the result's
// seven-vector (NaN for fixed ones) and its by-name map (parameters only).
void StoreByColumn(const Coordinates& c, const std::vector<int>& free, const Eigen::VectorXd& sd,
                   std::optional<ParameterVector>* seven, std::map<std::string, double>* by_name) {
  ParameterVector v = ParameterVector::Constant(std::numeric_limits<double>::quiet_NaN());
  for (std::size_t j = 0; j < free.size(); ++j) {
    const int i = free[j];
    if (i < 7) v[i] = sd[static_cast<Eigen::Index>(j)];
    if (i < c.layout.initial_state_offset()) (*by_name)[c.names[static_cast<std::size_t>(i)]] = sd[static_cast<Eigen::Index>(j)];
  }
  *seven = v;
}

// Components of a unit direction at least this large are named as the ones the data do not see.
constexpr double kNullDirectionComponent = 0.25;

// The unit direction of least information of R(:, free) with its columns equilibrated (the
// last right singular vector); empty where a column is zero or not finite.
Eigen::VectorXd LeastInformedDirection(const Eigen::MatrixXd& r_free) {
  Eigen::MatrixXd a = r_free;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    const double norm = a.col(j).norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) return {};
    a.col(j) /= norm;
  }
  if (a.cols() == 0 || !a.allFinite()) return {};
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinV);
  return svd.matrixV().col(a.cols() - 1);
}

// What a rank-deficient information leaves unseen, for the message: the free columns with
// no information, else the largest components of the least informed direction.
std::string UnseenDirection(const Eigen::MatrixXd& r_free, const Coordinates& c, const std::vector<int>& free) {
  std::vector<std::string> none;
  for (std::size_t j = 0; j < free.size(); ++j) {
    const double norm = r_free.col(static_cast<Eigen::Index>(j)).norm();
    if (!(norm > 0.0) || !std::isfinite(norm)) none.push_back(c.names[static_cast<std::size_t>(free[j])]);
  }
  if (!none.empty()) return fmt::format(": {} carry no information at the estimate", fmt::join(none, ", "));
  const Eigen::VectorXd v = LeastInformedDirection(r_free);
  std::vector<std::pair<double, std::string>> big;
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    if (std::abs(v[j]) < kNullDirectionComponent) continue;
    big.emplace_back(-std::abs(v[j]), c.names[static_cast<std::size_t>(free[static_cast<std::size_t>(j)])]);
  }
  std::sort(big.begin(), big.end());
  std::vector<std::string> direction;
  for (const auto& [size, name] : big) direction.push_back(name);
  return direction.empty() ? "" : fmt::format(": the data do not tell apart {}", fmt::join(direction, ", "));
}

// Cramér–Rao bound at the estimate: F = R_freeᵀR_free / σ̂² (solvers/cramer_rao_bound.h),
// R the square-root information in physical units. Returns F's reciprocal condition.
double CramerRaoBoundAtEstimate(const Eigen::MatrixXd& r_free, const Coordinates& c,
                                const std::vector<int>& free, OutputErrorFitResult* result) {
  double rcond = 0.0;
  Eigen::MatrixXd crlb;
  if (InverseFisherInformation(r_free, result->noise_sigma_rad, &crlb, &rcond)) {
    StoreByColumn(c, free, crlb.diagonal().cwiseSqrt(), &result->crlb_standard_deviations,
                  &result->crlb_by_name);
  }
  result->crlb_reciprocal_condition = rcond;
  return rcond;
}

}  // namespace

std::vector<int> ColumnsToHold(const Eigen::MatrixXd& r_physical, const Coordinates& coordinates,
                               const std::vector<int>& free) {
  const Eigen::MatrixXd r_free = FreeColumns(r_physical, free);
  const int parameters = coordinates.layout.initial_state_offset();
  std::vector<int> zero;
  for (std::size_t j = 0; j < free.size(); ++j) {
    if (free[j] < parameters && r_free.col(static_cast<Eigen::Index>(j)).norm() == 0.0) zero.push_back(free[j]);
  }
  if (!zero.empty()) return zero;
  // ψ enters the model only through k3 ψ: its offset o shifts the spring torque by k3 o,
  // which a yaw bias (or, with k3 held at 0, the initial yaw) absorbs exactly.
  auto is_free = [&](std::string_view name) {
    const int i = coordinates.Column(name);
    return i >= 0 && std::find(free.begin(), free.end(), i) != free.end();
  };
  const bool yaw_spring_held_at_zero = !is_free("k3") && coordinates.base.k3 == 0.0;
  if (is_free("psi_offset") && (is_free("tau2_bias") || yaw_spring_held_at_zero)) {
    return {coordinates.Column("psi_offset")};
  }
  return {};
}

// Standard errors: ceres::Covariance on the σ̂-whitened problem of the free coordinates,
// in its square-root information form r(z) = R_z (z − ẑ) / σ̂ with R_z = R(:, free)
// diag(dq/dz) (same JᵀJ, hence the same covariance (JᵀJ)⁻¹ and the same rank test as the
// 2N-residual problem), then Cov(q) = diag(dq/dz) Cov(z) diag(dq/dz). Also the CRLB; why
// either is missing in result->covariance_message.
void ComputeUncertainty(const Coordinates& coordinates, const Eigen::VectorXd& z,
                        const Eigen::MatrixXd& r_physical, const std::vector<int>& free,
                        OutputErrorFitResult* result) {
  ConfigureSolverLogging();  // ceres::Covariance logs through glog
  if (!(result->noise_sigma_rad > 0.0)) {
    result->covariance_message = "zero residual: noise sigma is 0, no standard errors";
    return;
  }
  const auto covariance_begin = std::chrono::steady_clock::now();
  if (r_physical.size() == 0) {
    result->covariance_message = "the model diverges at the estimate";
    return;
  }
  const Eigen::MatrixXd r_free = FreeColumns(r_physical, free);
  const double rcond = CramerRaoBoundAtEstimate(r_free, coordinates, free, result);

  const auto m = static_cast<Eigen::Index>(free.size());
  Eigen::VectorXd q, dq_dz_all;
  coordinates.ToPhysical(z.data(), &q, &dq_dz_all);
  Eigen::VectorXd dq_dz(m), z_free(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    dq_dz[j] = dq_dz_all[free[static_cast<std::size_t>(j)]];
    z_free[j] = z[free[static_cast<std::size_t>(j)]];
  }
  ceres::Problem::Options small_options;
  ceres::Problem small(small_options);
  Eigen::VectorXd z_at = z_free;
  small.AddResidualBlock(
      new SquareRootInformationCost(r_free * dq_dz.asDiagonal() / result->noise_sigma_rad, z_free),
      nullptr, z_at.data());
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.num_threads = 1;
  // Our own rank test (kMinCovarianceReciprocalCondition, on the equilibrated F) decides;
  // Ceres' stricter one on the unequilibrated matrix would only log to stderr.
  covariance_options.min_reciprocal_condition_number = 1e-300;
  ceres::Covariance covariance(covariance_options);
  const std::vector<std::pair<const double*, const double*>> blocks = {{z_at.data(), z_at.data()}};
  if (!(rcond >= kMinCovarianceReciprocalCondition)) {
    result->covariance_message = fmt::format(
        "the Fisher information is rank deficient (reciprocal condition {:.2g}){}", rcond,
        UnseenDirection(r_free, coordinates, free));
  } else if (covariance.Compute(blocks, &small)) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> cov_z(m, m);
    covariance.GetCovarianceBlock(z_at.data(), z_at.data(), cov_z.data());
    const Eigen::MatrixXd cov_q = dq_dz.asDiagonal() * cov_z * dq_dz.asDiagonal();
    const Eigen::VectorXd sd = cov_q.diagonal().cwiseSqrt();
    StoreByColumn(coordinates, free, sd, &result->standard_errors, &result->standard_errors_by_name);
    if (coordinates.layout.with_inertia_difference && result->standard_errors_by_name.count("D")) {
      result->inertia_difference_standard_error = result->standard_errors_by_name.at("D");
    }
    State4d sx;
    const int o = coordinates.layout.initial_state_offset();
    for (int i = 0; i < 4; ++i) {
      const auto it = std::find(free.begin(), free.end(), o + i);
      sx[i] = sd[static_cast<Eigen::Index>(it - free.begin())];
    }
    result->initial_state_standard_errors = sx;
  } else {
    result->covariance_message = "ceres::Covariance failed: the Jacobian is rank deficient";
  }
  result->covariance_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - covariance_begin).count();
}

}  // namespace hosmid
