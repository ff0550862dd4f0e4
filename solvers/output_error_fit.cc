#include "solvers/output_error_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/zoh_integrator.h"
#include "solvers/fit_coordinates.h"
#include "solvers/output_error_uncertainty.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/output_sensitivities.h"
#include "solvers/row_block_qr.h"

namespace hosmid {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One residual block over the whole (prefix of the) record: r_k = y_k(q) − ỹ_k. The
// Jacobian pass streams each sample's sensitivity rows straight into Ceres' Jacobian (in
// z coordinates) and into a RowBlockQr of the physical rows, so that nothing of size
// 2N × m is held here: the triangular factor R (RᵀR = Σ S_kᵀ S_k) is kept with the z it
// was taken at, and the covariance and the CRLB at the solution reuse it.
class TrajectoryCost final : public ceres::CostFunction {
 public:
  // `substeps`: RK4 steps per interval of the residuals (the model's outputs);
  // `jacobian_substeps` (≤ substeps): of the Jacobian passes during the iterations.
  TrajectoryCost(const OutputErrorData& data, std::size_t samples, const Coordinates& coordinates,
                 int substeps, int jacobian_substeps)
      : coordinates_(coordinates), substeps_(substeps), jacobian_substeps_(jacobian_substeps) {
    t_.assign(data.t.begin(), data.t.begin() + static_cast<std::ptrdiff_t>(samples));
    torque_.assign(data.torque.begin(), data.torque.begin() + static_cast<std::ptrdiff_t>(samples));
    measured_.resize(static_cast<Eigen::Index>(2 * samples));
    for (std::size_t k = 0; k < samples; ++k) {
      measured_[static_cast<Eigen::Index>(2 * k)] = data.theta_measured[k];
      measured_[static_cast<Eigen::Index>(2 * k + 1)] = data.psi_measured[k];
    }
    if (!data.excluded.empty()) {
      excluded_.assign(data.excluded.begin(), data.excluded.begin() + static_cast<std::ptrdiff_t>(samples));
    }
    set_num_residuals(static_cast<int>(2 * samples));
    mutable_parameter_block_sizes()->push_back(coordinates.size());
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* z = parameters[0];
    const Eigen::Index rows = measured_.size();
    const int m = coordinates_.size();
    auto same = [m, z](const Eigen::VectorXd& at) {
      return at.size() == m && std::equal(at.data(), at.data() + m, z);
    };
    if (jacobians == nullptr || jacobians[0] == nullptr) {
      if (same(last_z_)) {
        Eigen::Map<Eigen::VectorXd>(residuals, rows) = last_residuals_;
        return true;
      }
      if (!ResidualPass(z, residuals)) return false;
      residual_z_ = Eigen::Map<const Eigen::VectorXd>(z, m);
      residual_values_ = Eigen::Map<const Eigen::VectorXd>(residuals, rows);
      return true;
    }
    // Ceres asks for the Jacobian at the same point more than once (e.g. at the start
    // and after a step it first tried): the last one is kept.
    if (same(last_z_)) {
      Eigen::Map<Eigen::VectorXd>(residuals, rows) = last_residuals_;
      Eigen::Map<RowMajorMatrix>(jacobians[0], rows, m) = last_jacobian_;
      return true;
    }
    if (jacobian_substeps_ == substeps_) {
      // The Jet pass's values are the residual pass's, bit for bit.
      if (!JetPass(z, substeps_, residuals, jacobians[0])) return false;
    } else {
      // Residuals at `substeps` (usually those of the trial step Ceres just accepted),
      // the Jacobian from the cheaper pass.
      if (same(residual_z_)) {
        Eigen::Map<Eigen::VectorXd>(residuals, rows) = residual_values_;
      } else if (!ResidualPass(z, residuals)) {
        return false;
      }
      scratch_.resize(rows);
      if (!JetPass(z, jacobian_substeps_, scratch_.data(), jacobians[0])) return false;
    }
    last_z_ = Eigen::Map<const Eigen::VectorXd>(z, m);
    last_residuals_ = Eigen::Map<const Eigen::VectorXd>(residuals, rows);
    last_jacobian_ = Eigen::Map<const RowMajorMatrix>(jacobians[0], rows, m);
    return true;
  }

  int jet_passes() const { return jet_passes_; }
  int double_passes() const { return double_passes_; }
  // R (physical units, m × m) with RᵀR = Σ S_kᵀ S_k at z from a pass with the residuals'
  // substeps (computed if not cached); empty if the model diverges there.
  Eigen::MatrixXd SquareRootInformationAt(const Eigen::VectorXd& z) const {
    if (const CacheEntry* hit = Find(z.data(), substeps_)) return hit->factor;
    Eigen::VectorXd residuals(measured_.size());
    if (!JetPass(z.data(), substeps_, residuals.data(), nullptr)) return Eigen::MatrixXd();
    const CacheEntry* entry = Find(z.data(), substeps_);
    return entry != nullptr ? entry->factor : Eigen::MatrixXd();
  }

 private:
  struct CacheEntry {
    Eigen::VectorXd z;
    int substeps = 0;
    Eigen::MatrixXd factor;  // R, physical units
  };
  const CacheEntry* Find(const double* z, int substeps) const {
    for (const CacheEntry& e : cache_) {
      if (e.substeps == substeps && e.z.size() == coordinates_.size() &&
          std::equal(e.z.data(), e.z.data() + e.z.size(), z)) {
        return &e;
      }
    }
    return nullptr;
  }
  bool ResidualPass(const double* z, double* residuals) const {
    Eigen::VectorXd q, dq_dz;
    coordinates_.ToPhysical(z, &q, &dq_dz);
    ++double_passes_;
    const ModelParameters<double> model = coordinates_.Model(q);
    const bool finite = IntegrateHeldTorques<double>(
        model, coordinates_.InitialState(q), t_, torque_, substeps_,
        [&](std::size_t k, const State4d& x) {
          if (Excluded(k)) {
            residuals[2 * k] = residuals[2 * k + 1] = 0.0;
            return;
          }
          const Eigen::Vector2d y = MeasuredAngles<double>(x, model);
          residuals[2 * k] = y[0] - measured_[static_cast<Eigen::Index>(2 * k)];
          residuals[2 * k + 1] = y[1] - measured_[static_cast<Eigen::Index>(2 * k + 1)];
        },
        [](const State4d& x) { return x.allFinite(); });
    return finite && Eigen::Map<const Eigen::VectorXd>(residuals, measured_.size()).allFinite();
  }
  // Residuals and (if jacobian ≠ nullptr) the row-major 2N × m Jacobian in z coordinates,
  // dr/dz = S diag(dq/dz), with `substeps` RK4 steps per interval; caches R of S.
  bool JetPass(const double* z, int substeps, double* residuals, double* jacobian) const {
    const int m = coordinates_.size();
    Eigen::VectorXd q, dq_dz;
    coordinates_.ToPhysical(z, &q, &dq_dz);
    RowBlockQr factor(m);
    ++jet_passes_;
    const bool finite = StreamOutputSensitivities(
        coordinates_.Model(q), coordinates_.InitialState(q), t_, torque_, substeps,
        coordinates_.layout,
        [&](std::size_t k, double theta, double psi, const double* dtheta, const double* dpsi) {
          if (Excluded(k)) {
            residuals[2 * k] = residuals[2 * k + 1] = 0.0;
            if (jacobian != nullptr) {
              std::fill_n(jacobian + 2 * k * static_cast<std::size_t>(m), 2 * m, 0.0);
            }
            return;
          }
          residuals[2 * k] = theta - measured_[static_cast<Eigen::Index>(2 * k)];
          residuals[2 * k + 1] = psi - measured_[static_cast<Eigen::Index>(2 * k + 1)];
          factor.AddRow(dtheta);
          factor.AddRow(dpsi);
          if (jacobian != nullptr) {
            double* row = jacobian + 2 * k * static_cast<std::size_t>(m);
            for (int i = 0; i < m; ++i) {
              row[i] = dtheta[i] * dq_dz[i];
              row[m + i] = dpsi[i] * dq_dz[i];
            }
          }
        });
    if (!finite) return false;
    // Replace the older entry: Ceres may return to the previous point (a step rejected
    // by the function tolerance), so two entries are kept.
    CacheEntry& slot = cache_[next_slot_];
    next_slot_ = 1 - next_slot_;
    slot.z = Eigen::Map<const Eigen::VectorXd>(z, m);
    slot.substeps = substeps;
    slot.factor = factor.R();
    return true;
  }

  bool Excluded(std::size_t k) const { return !excluded_.empty() && excluded_[k] != 0; }

  Coordinates coordinates_;
  int substeps_;
  int jacobian_substeps_;
  std::vector<unsigned char> excluded_;  // empty = none
  std::vector<double> t_;
  std::vector<Eigen::Vector2d> torque_;
  Eigen::VectorXd measured_;
  mutable int jet_passes_ = 0;
  mutable int double_passes_ = 0;
  mutable CacheEntry cache_[2];
  mutable int next_slot_ = 0;
  // The last Jacobian evaluation (z coordinates, row-major 2N × m) and the last
  // residual-only one.
  mutable Eigen::VectorXd last_z_;
  mutable Eigen::VectorXd last_residuals_;
  mutable RowMajorMatrix last_jacobian_;
  mutable Eigen::VectorXd residual_z_;
  mutable Eigen::VectorXd residual_values_;
  mutable Eigen::VectorXd scratch_;
};


// RK4 substeps of the Jacobian passes: the option, else the fewest that keep the
// nutation phase per step ≤ kMaxJacobianPhasePerStepRad (4× the residuals' allowance,
// core/zoh_integrator.h: RK4's error grows as the 4th power, so the sensitivities carry
// ~256× the outputs' integrator error, ~1e-5 of their size on the docs/conventions.md §4 record). They
// only steer Levenberg–Marquardt; the residuals, hence the optimum, keep `substeps`, and
// the covariance and the CRLB at the solution come from a pass with `substeps`.
constexpr double kMaxJacobianPhasePerStepRad = 4.0 * kMaxNutationPhasePerStepRad;
int JacobianSubsteps(const OutputErrorFitOptions& o, int substeps, double nutation_phase_per_sample) {
  const int automatic = std::max(1, static_cast<int>(std::ceil(nutation_phase_per_sample /
                                                              kMaxJacobianPhasePerStepRad)));
  return std::min(substeps, o.jacobian_substeps > 0 ? o.jacobian_substeps : automatic);
}

// A horizon (initial_horizon_s × growth^j) ending on a sample includes it despite the
// rounding of t: relative slack on the horizon.
constexpr double kHorizonSlack = 1e-12;
// Iteration limit of the intermediate horizons (at most the options' max_iterations).
constexpr int kIntermediateHorizonMaxIterations = 20;

std::vector<std::size_t> HorizonStages(const OutputErrorData& data, const OutputErrorFitOptions& o) {
  const std::size_t n = data.size();
  std::vector<std::size_t> stages;
  if (o.initial_horizon_s > 0.0) {
    double horizon = o.initial_horizon_s;
    while (true) {
      std::size_t samples = 0;
      while (samples < n && data.t[samples] - data.t[0] <= horizon * (1.0 + kHorizonSlack)) ++samples;
      if (samples >= n) break;
      if (samples >= kMinOutputErrorSamples && (stages.empty() || samples > stages.back())) {
        stages.push_back(samples);
      }
      horizon *= o.horizon_growth;
    }
  }
  stages.push_back(n);
  return stages;
}

// FitOutputError's arguments; throws std::invalid_argument naming the problem.
void ValidateFitArguments(const OutputErrorData& data, const Parameters& start,
                          const State4d& start_state, const OutputErrorFitOptions& options) {
  data.Validate();
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("output-error fit options: " + why);
  if (!start.IsValid(&why)) throw std::invalid_argument("output-error start: " + why);
  if (!start_state.allFinite()) throw std::invalid_argument("output-error start state is not finite");
}

// Levenberg–Marquardt with dense normal equations (m ≤ ~30 unknowns); `loose` for the
// fits that only have to land in the basin of a later one.
ceres::Solver::Options LevenbergMarquardtOptions(const OutputErrorFitOptions& options, bool loose) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = options.function_tolerance;
  o.parameter_tolerance = options.parameter_tolerance;
  if (loose) {
    // Intermediate horizons only have to land in the basin of the next one.
    o.max_num_iterations = std::min(options.max_iterations, kIntermediateHorizonMaxIterations);
    o.function_tolerance = std::max(options.function_tolerance, kBasinTolerance);
    o.parameter_tolerance = std::max(options.parameter_tolerance, kBasinTolerance);
  }
  o.gradient_tolerance = 0.0;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  return o;
}

// The Levenberg–Marquardt runs of one fit, each a new ceres::Problem on a prefix of the
// record, all moving the same z. The last problem is kept: its cost caches R at the
// solution, which the covariance and the CRLB reuse.
class LevenbergMarquardtStages {
 public:
  LevenbergMarquardtStages(const OutputErrorData& data, const OutputErrorFitOptions& options,
                           const StartPoint& start)
      : data_(data), options_(options), start_(start), coordinates_(start.coordinates), z_(start.z) {}

  // One run on the first `samples` samples from z with `substeps` RK4 steps per interval
  // (the Jacobian passes' from JacobianSubsteps at `phase_per_sample`, rad); `loose` for
  // an intermediate horizon. Adds its counts to `result`; false when it left no usable
  // solution.
  bool Run(std::size_t samples, bool loose, int substeps, double phase_per_sample,
           OutputErrorFitResult* result) {
    auto* cost = new TrajectoryCost(data_, samples, coordinates_, substeps,
                                    JacobianSubsteps(options_, substeps, phase_per_sample));
    ceres::Problem::Options problem_options;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
    problem_->AddResidualBlock(cost, nullptr, z_.data());
    for (const auto& [i, bound] : start_.lower) problem_->SetParameterLowerBound(z_.data(), i, bound);
    for (const auto& [i, bound] : start_.upper) problem_->SetParameterUpperBound(z_.data(), i, bound);
    if (!start_.fixed.empty()) {
      problem_->SetManifold(z_.data(), new ceres::SubsetManifold(coordinates_.size(), start_.fixed));
    }
    ceres::Solve(LevenbergMarquardtOptions(options_, loose), problem_.get(), &summary_);
    if (result->horizon_stages == 0) result->initial_cost = summary_.initial_cost;
    result->iterations += summary_.num_successful_steps + summary_.num_unsuccessful_steps;
    result->jacobian_evaluations += cost->jet_passes();
    result->residual_evaluations += cost->double_passes();
    result->solver_time_s += summary_.total_time_in_seconds;
    result->jacobian_time_s += summary_.jacobian_evaluation_time_in_seconds;
    ++result->horizon_stages;
    cost_ = cost;
    return summary_.IsSolutionUsable() && z_.allFinite();
  }

  const Coordinates& coordinates() const { return coordinates_; }
  const Eigen::VectorXd& z() const { return z_; }
  const ceres::Solver::Summary& summary() const { return summary_; }
  // The last run's cost (null before the first run).
  const TrajectoryCost* cost() const { return cost_; }
  Parameters CurrentParameters() const {
    Eigen::VectorXd q, unused;
    coordinates_.ToPhysical(z_.data(), &q, &unused);
    return coordinates_.ToParameters(q);
  }

 private:
  const OutputErrorData& data_;
  const OutputErrorFitOptions& options_;
  const StartPoint& start_;
  Coordinates coordinates_;
  Eigen::VectorXd z_;  // the problems hold z_.data(): never resized
  std::unique_ptr<ceres::Problem> problem_;
  TrajectoryCost* cost_ = nullptr;  // owned by problem_
  ceres::Solver::Summary summary_;
};

// ω_n τ of p, rad per sample; NaN if p is not valid.
double NutationPhasePerSample(const Parameters& p, double sample_time_s) {
  return p.IsValid(nullptr) ? NutationFrequency(p) * sample_time_s : std::numeric_limits<double>::quiet_NaN();
}

// The substeps were chosen for the start's nutation ω_n = h/√(Jy Jz). If the estimate's
// is faster (the start's inertias were too large) and still resolved by the sampling,
// the integrator would be less accurate there than promised (core/zoh_integrator.h):
// refit the whole record once with the substeps the estimate needs. Returns whether the
// fit is still usable.
bool RefitWithTheEstimatesSubsteps(const OutputErrorData& data, const OutputErrorFitOptions& options,
                                   double sample_time_s, LevenbergMarquardtStages* stages,
                                   OutputErrorFitResult* result) {
  if (options.substeps != 0 ||
      !(NutationPhasePerSample(stages->CurrentParameters(), sample_time_s) <= kMaxResolvedNutationPhaseRad)) {
    return true;
  }
  const int needed = AutomaticSubsteps(stages->CurrentParameters(), sample_time_s);
  if (needed <= result->substeps) return true;
  result->substeps = needed;
  const double phase = NutationPhasePerSample(stages->CurrentParameters(), sample_time_s);
  return stages->Run(data.size(), false, result->substeps, phase, result);
}

// The solution and its status (OutputErrorFitResult::status), after the stages; `usable`:
// every stage ran and left a usable solution.
void TakeSolution(const LevenbergMarquardtStages& stages, bool usable, double sample_time_s,
                  OutputErrorFitResult* result) {
  const ceres::Solver::Summary& summary = stages.summary();
  result->nutation_phase_per_sample_rad = NutationPhasePerSample(stages.CurrentParameters(), sample_time_s);
  result->termination = ceres::TerminationTypeToString(summary.termination_type);
  result->final_cost = summary.final_cost;
  Eigen::VectorXd q, dq_dz;
  stages.coordinates().ToPhysical(stages.z().data(), &q, &dq_dz);
  result->parameters = stages.coordinates().ToParameters(q);
  result->initial_state = stages.coordinates().InitialState(q);
  if (!(usable && q.allFinite() && result->parameters.IsValid(nullptr))) {
    result->status = Status(StatusCode::kFailure, summary.message);
  } else if (!(result->nutation_phase_per_sample_rad <= kMaxResolvedNutationPhaseRad)) {
    // An aliased nutation fitted to the noise (seen at 1e-4 rad: Jy → 3e-7 kg·m² with
    // θ̇0 = 179 rad/s): not an estimate of this gyroscope.
    result->termination = "UNRESOLVED_NUTATION";
    result->status = Status(
        StatusCode::kFailure,
        fmt::format("the fitted nutation h/sqrt(Jy Jz) = {:.4g} rad/s turns {:.3g} rad per sample (> {}): "
                    "the sampling cannot resolve it, an aliased fit to the noise",
                    result->nutation_phase_per_sample_rad / sample_time_s,
                    result->nutation_phase_per_sample_rad, kMaxResolvedNutationPhaseRad));
  } else {
    result->status = Status(summary.termination_type == ceres::CONVERGENCE ? StatusCode::kSuccess
                                                                          : StatusCode::kNotConverged,
                            summary.message);
  }
}

// ---- Several records (FitOutputErrorJoint) ----

// Where column i of a record's coordinates lives in the joint problem: the shared block
// (physical parameters) or the record's own block (offsets, x(t_0)).
struct JointColumn {
  bool shared = true;
  int index = 0;
};

// One record's residuals, weighted by 1/σ_r, over two parameter blocks: the shared z_s
// and the record's own z_l. The record's z (its coordinates' order) is gathered from
// both; the Jacobian of the wrapped TrajectoryCost is scattered back into the blocks.
class JointRecordCost final : public ceres::CostFunction {
 public:
  JointRecordCost(std::unique_ptr<TrajectoryCost> inner, std::vector<JointColumn> columns, int shared_size,
                  int local_size, double weight)
      : inner_(std::move(inner)), columns_(std::move(columns)), shared_size_(shared_size),
        local_size_(local_size), weight_(weight) {
    set_num_residuals(inner_->num_residuals());
    mutable_parameter_block_sizes()->push_back(shared_size);
    mutable_parameter_block_sizes()->push_back(local_size);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::VectorXd z = Gather(parameters[0], parameters[1]);
    const double* z_pointer = z.data();
    const int rows = num_residuals();
    const int m = static_cast<int>(columns_.size());
    const bool jacobian = jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
    if (jacobian) jacobian_.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(m));
    double* inner_jacobians[1] = {jacobian ? jacobian_.data() : nullptr};
    if (!inner_->Evaluate(&z_pointer, residuals, jacobian ? inner_jacobians : nullptr)) return false;
    for (int k = 0; k < rows; ++k) residuals[k] *= weight_;
    if (!jacobian) return true;
    for (int b = 0; b < 2; ++b) {
      if (jacobians[b] != nullptr) {
        std::fill_n(jacobians[b], static_cast<std::size_t>(rows) * (b == 0 ? shared_size_ : local_size_), 0.0);
      }
    }
    for (int k = 0; k < rows; ++k) {
      for (int i = 0; i < m; ++i) {
        const JointColumn& c = columns_[static_cast<std::size_t>(i)];
        double* block = jacobians[c.shared ? 0 : 1];
        if (block == nullptr) continue;
        const int width = c.shared ? shared_size_ : local_size_;
        block[static_cast<std::size_t>(k) * width + c.index] =
            weight_ * jacobian_[static_cast<std::size_t>(k) * m + i];
      }
    }
    return true;
  }

  // The record's z from the two blocks.
  Eigen::VectorXd Gather(const double* shared, const double* local) const {
    Eigen::VectorXd z(static_cast<Eigen::Index>(columns_.size()));
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      z[static_cast<Eigen::Index>(i)] = columns_[i].shared ? shared[columns_[i].index] : local[columns_[i].index];
    }
    return z;
  }
  const TrajectoryCost& inner() const { return *inner_; }
  double weight() const { return weight_; }

 private:
  std::unique_ptr<TrajectoryCost> inner_;
  std::vector<JointColumn> columns_;
  int shared_size_, local_size_;
  double weight_;
  mutable std::vector<double> jacobian_;  // the record's 2N × m Jacobian, row-major
};

// A record's own coordinates: the offsets and x(t_0).
bool IsRecordsOwn(const Coordinates& c, int i) {
  return i >= c.layout.initial_state_offset() || c.names[static_cast<std::size_t>(i)] == "theta_offset" ||
         c.names[static_cast<std::size_t>(i)] == "psi_offset";
}

}  // namespace

std::size_t OutputErrorData::included() const {
  std::size_t n = size();
  for (unsigned char e : excluded) n -= e != 0 ? 1 : 0;
  return n;
}

void OutputErrorData::Validate() const {
  const std::size_t n = t.size();
  if (n < 2) throw std::invalid_argument(fmt::format("output-error needs >= 2 samples, got {}", n));
  if (torque.size() != n || theta_measured.size() != n || psi_measured.size() != n ||
      (!excluded.empty() && excluded.size() != n)) {
    throw std::invalid_argument("output-error data columns differ in length");
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t[k]) || !torque[k].allFinite() || !std::isfinite(theta_measured[k]) ||
        !std::isfinite(psi_measured[k])) {
      throw std::invalid_argument(fmt::format("output-error data sample {} is not finite", k));
    }
    if (k > 0 && !(t[k] > t[k - 1])) {
      throw std::invalid_argument(fmt::format("output-error data sample {}: time not increasing", k));
    }
  }
}

bool OutputErrorFitOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (substeps < 0 || substeps > kMaxOutputErrorSubsteps) {
    return fail(fmt::format("substeps must be in [0, {}] (0 = automatic), got {}", kMaxOutputErrorSubsteps,
                            substeps));
  }
  if (jacobian_substeps < 0 || jacobian_substeps > kMaxOutputErrorSubsteps) {
    return fail(fmt::format("jacobian_substeps must be in [0, {}] (0 = automatic), got {}",
                            kMaxOutputErrorSubsteps, jacobian_substeps));
  }
  if (max_iterations < 1) return fail(fmt::format("max_iterations must be >= 1, got {}", max_iterations));
  if (!(function_tolerance >= 0.0 && function_tolerance < 1.0)) {
    return fail(fmt::format("function_tolerance must be in [0, 1), got {}", function_tolerance));
  }
  if (!(parameter_tolerance >= 0.0 && parameter_tolerance < 1.0)) {
    return fail(fmt::format("parameter_tolerance must be in [0, 1), got {}", parameter_tolerance));
  }
  if (!(initial_horizon_s >= 0.0 && std::isfinite(initial_horizon_s))) {
    return fail(fmt::format("initial_horizon_s must be finite and >= 0, got {}", initial_horizon_s));
  }
  if (!(horizon_growth > 1.0 && std::isfinite(horizon_growth))) {
    return fail(fmt::format("horizon_growth must be > 1, got {}", horizon_growth));
  }
  auto known = [](const std::string& name) {
    return std::find(kAllParameterNames.begin(), kAllParameterNames.end(), name) != kAllParameterNames.end();
  };
  for (const std::string& name : fixed) {
    if (!known(name)) return fail(fmt::format("fixed parameter '{}' is not a parameter name", name));
  }
  for (const auto& [name, bound] : bounds) {
    if (!known(name)) return fail(fmt::format("bounded parameter '{}' is not a parameter name", name));
    if (!(bound.first < bound.second)) {
      return fail(fmt::format("bound of '{}' must have lower < upper, got {}:{}", name, bound.first, bound.second));
    }
  }
  return true;
}

std::vector<double> OutputErrorResiduals(const OutputErrorData& data, const Parameters& p,
                                         const State4d& x0, int substeps) {
  if (data.size() < 2 || !p.IsValid(nullptr) || !x0.allFinite() || substeps < 0) return {};
  if (substeps == 0) substeps = AutomaticSubsteps(p, data.t[1] - data.t[0]);
  const OutputTrajectory y =
      ComputeOutputTrajectory(ToModel(p), x0, data.t, data.torque, substeps, SensitivityLayout{}, false);
  if (!y.finite) return {};
  std::vector<double> r(2 * data.size());
  for (std::size_t k = 0; k < data.size(); ++k) {
    r[2 * k] = y.outputs[static_cast<Eigen::Index>(2 * k)] - data.theta_measured[k];
    r[2 * k + 1] = y.outputs[static_cast<Eigen::Index>(2 * k + 1)] - data.psi_measured[k];
  }
  return r;
}

double OutputErrorResidualRms(const OutputErrorData& data, const Parameters& p, const State4d& x0,
                              int substeps, std::size_t samples) {
  const std::size_t n = samples == 0 ? data.size() : std::min(samples, data.size());
  if (n == 0 || !p.IsValid(nullptr) || !x0.allFinite() || substeps < 0) return kInf;
  if (substeps == 0) substeps = AutomaticSubsteps(p, data.t[1] - data.t[0]);
  const std::vector<double> t(data.t.begin(), data.t.begin() + static_cast<std::ptrdiff_t>(n));
  const std::vector<Eigen::Vector2d> u(data.torque.begin(),
                                       data.torque.begin() + static_cast<std::ptrdiff_t>(n));
  const OutputTrajectory y =
      ComputeOutputTrajectory(ToModel(p), x0, t, u, substeps, SensitivityLayout{}, false);
  if (!y.finite) return kInf;
  double sum = 0.0;
  std::size_t counted = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!data.excluded.empty() && data.excluded[k] != 0) continue;
    const double e1 = y.outputs[static_cast<Eigen::Index>(2 * k)] - data.theta_measured[k];
    const double e2 = y.outputs[static_cast<Eigen::Index>(2 * k + 1)] - data.psi_measured[k];
    sum += e1 * e1 + e2 * e2;
    ++counted;
  }
  const double rms = std::sqrt(sum / static_cast<double>(2 * std::max<std::size_t>(counted, 1)));
  return std::isfinite(rms) ? rms : kInf;
}

OutputErrorFitResult FitOutputError(const OutputErrorData& data, const Parameters& start,
                                    const State4d& start_state,
                                    const OutputErrorFitOptions& options) {
  ValidateFitArguments(data, start, start_state, options);
  const StartPoint begin = MakeStartPoint(data, start, start_state, options);
  const double sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  OutputErrorFitResult result;
  result.substeps = options.substeps > 0 ? options.substeps : AutomaticSubsteps(begin.parameters, sample_time_s);

  // The horizon stages from the start; the Jacobian passes' substeps follow the start's
  // nutation phase per sample, rad.
  LevenbergMarquardtStages stages(data, options, begin);
  const double start_phase = NutationFrequency(begin.parameters) * (data.t.back() - data.t.front()) /
                             static_cast<double>(data.size() - 1);
  const std::vector<std::size_t> horizons = HorizonStages(data, options);
  bool usable = true;
  for (std::size_t s = 0; s < horizons.size() && usable; ++s) {
    usable = stages.Run(horizons[s], s + 1 < horizons.size(), result.substeps, start_phase, &result);
  }
  if (usable) usable = RefitWithTheEstimatesSubsteps(data, options, sample_time_s, &stages, &result);
  TakeSolution(stages, usable, sample_time_s, &result);
  if (!result.status.usable()) return result;

  // σ̂² = 2 cost / (2N − dim q).
  result.residual_count = 2 * data.included();
  result.free_unknowns = static_cast<int>(begin.FreeColumns().size());
  const double n_residuals = static_cast<double>(result.residual_count);
  result.residual_rms_rad = std::sqrt(2.0 * result.final_cost / n_residuals);
  result.noise_sigma_rad = std::sqrt(2.0 * result.final_cost / (n_residuals - result.free_unknowns));
  if (options.compute_uncertainty) {
    // R of the sensitivities at the estimate (cached from the last Jacobian pass).
    const Eigen::MatrixXd r_physical = stages.cost()->SquareRootInformationAt(stages.z());
    ComputeUncertainty(stages.coordinates(), stages.z(), r_physical, begin.FreeColumns(), &result);
  }
  return result;
}

JointOutputErrorFitResult FitOutputErrorJoint(std::span<const JointFitRecord> records, const Parameters& start,
                                              const OutputErrorFitOptions& options) {
  if (records.empty()) throw std::invalid_argument("joint output-error fit: no records");
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("output-error fit options: " + why);
  if (!start.IsValid(&why)) throw std::invalid_argument("output-error start: " + why);
  const bool offsets = options.extensions.Has(ModelExtension::kOffsets);
  const std::size_t count = records.size();

  // Each record's start point (its own scales for x(t_0) and the offsets), the shared
  // columns on the first record's scales so that one z_s means one p for all.
  std::vector<StartPoint> points;
  std::vector<double> sample_time(count);
  for (std::size_t r = 0; r < count; ++r) {
    const JointFitRecord& record = records[r];
    if (record.data == nullptr) throw std::invalid_argument(fmt::format("joint fit: record {} has no data", r + 1));
    record.data->Validate();
    if (!(record.noise_sigma_rad > 0.0 && std::isfinite(record.noise_sigma_rad))) {
      throw std::invalid_argument(fmt::format("joint fit: record {} noise sigma must be > 0, got {}", r + 1,
                                              record.noise_sigma_rad));
    }
    if (!record.start_state.allFinite()) {
      throw std::invalid_argument(fmt::format("joint fit: record {} start state is not finite", r + 1));
    }
    Parameters p = start;
    if (offsets) {
      p.theta_offset = record.theta_offset;
      p.psi_offset = record.psi_offset;
    }
    points.push_back(MakeStartPoint(*record.data, p, record.start_state, options));
    const OutputErrorData& d = *record.data;
    sample_time[r] = (d.t.back() - d.t.front()) / static_cast<double>(d.size() - 1);
  }
  const Coordinates& c0 = points[0].coordinates;
  const int m = c0.size();
  std::vector<JointColumn> columns(static_cast<std::size_t>(m));
  int shared_size = 0, local_size = 0;
  for (int i = 0; i < m; ++i) {
    const bool own = IsRecordsOwn(c0, i);
    columns[static_cast<std::size_t>(i)] = {!own, own ? local_size++ : shared_size++};
  }
  Eigen::VectorXd z_shared(shared_size);
  std::vector<Eigen::VectorXd> z_local(count, Eigen::VectorXd(local_size));
  for (std::size_t r = 0; r < count; ++r) {
    for (int i = 0; i < m; ++i) {
      const JointColumn& c = columns[static_cast<std::size_t>(i)];
      if (c.shared) {
        points[r].coordinates.scale[i] = c0.scale[i];
        points[r].z[i] = points[0].z[i];
        if (r == 0) z_shared[c.index] = points[0].z[i];
      } else {
        z_local[r][c.index] = points[r].z[i];
      }
    }
  }

  JointOutputErrorFitResult out;
  OutputErrorFitResult& result = out.fit;
  out.records.resize(count);
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  std::vector<const JointRecordCost*> costs;
  for (std::size_t r = 0; r < count; ++r) {
    const OutputErrorData& d = *records[r].data;
    const int substeps = options.substeps > 0 ? options.substeps : AutomaticSubsteps(points[r].parameters, sample_time[r]);
    out.records[r].substeps = substeps;
    result.substeps = std::max(result.substeps, substeps);
    const double phase = NutationFrequency(points[r].parameters) * sample_time[r];
    auto inner = std::make_unique<TrajectoryCost>(d, d.size(), points[r].coordinates, substeps,
                                                  JacobianSubsteps(options, substeps, phase));
    auto* cost = new JointRecordCost(std::move(inner), columns, shared_size, local_size,
                                     1.0 / records[r].noise_sigma_rad);
    problem.AddResidualBlock(cost, nullptr, z_shared.data(), z_local[r].data());
    costs.push_back(cost);
    // Bounds: the shared ones from the first record, the own ones (offsets) per record.
    for (const auto& [i, bound] : points[r].lower) {
      const JointColumn& c = columns[static_cast<std::size_t>(i)];
      if (!c.shared) problem.SetParameterLowerBound(z_local[r].data(), c.index, bound);
      if (c.shared && r == 0) problem.SetParameterLowerBound(z_shared.data(), c.index, bound);
    }
    for (const auto& [i, bound] : points[r].upper) {
      const JointColumn& c = columns[static_cast<std::size_t>(i)];
      if (!c.shared) problem.SetParameterUpperBound(z_local[r].data(), c.index, bound);
      if (c.shared && r == 0) problem.SetParameterUpperBound(z_shared.data(), c.index, bound);
    }
  }
  std::vector<int> fixed_shared;
  for (int i : points[0].fixed) {
    if (columns[static_cast<std::size_t>(i)].shared) fixed_shared.push_back(columns[static_cast<std::size_t>(i)].index);
  }
  if (static_cast<int>(fixed_shared.size()) == shared_size) {
    problem.SetParameterBlockConstant(z_shared.data());
  } else if (!fixed_shared.empty()) {
    problem.SetManifold(z_shared.data(), new ceres::SubsetManifold(shared_size, fixed_shared));
  }
  ceres::Solver::Summary summary;
  ceres::Solve(LevenbergMarquardtOptions(options, false), &problem, &summary);
  result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.horizon_stages = 1;
  result.solver_time_s = summary.total_time_in_seconds;
  result.jacobian_time_s = summary.jacobian_evaluation_time_in_seconds;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.termination = ceres::TerminationTypeToString(summary.termination_type);
  for (const JointRecordCost* cost : costs) {
    result.jacobian_evaluations += cost->inner().jet_passes();
    result.residual_evaluations += cost->inner().double_passes();
  }

  // The solution: the first record's parameters carry the shared ones (and its offsets).
  std::vector<Eigen::VectorXd> z_record(count);
  double worst_phase = 0.0;
  bool finite = summary.IsSolutionUsable() && z_shared.allFinite();
  for (std::size_t r = 0; r < count; ++r) {
    z_record[r] = costs[r]->Gather(z_shared.data(), z_local[r].data());
    Eigen::VectorXd q, dq_dz;
    points[r].coordinates.ToPhysical(z_record[r].data(), &q, &dq_dz);
    finite = finite && q.allFinite();
    const Parameters p = points[r].coordinates.ToParameters(q);
    out.records[r].initial_state = points[r].coordinates.InitialState(q);
    out.records[r].theta_offset = p.theta_offset.value_or(0.0);
    out.records[r].psi_offset = p.psi_offset.value_or(0.0);
    if (r == 0) {
      result.parameters = p;
      result.initial_state = out.records[0].initial_state;
    }
    worst_phase = std::max(worst_phase, NutationPhasePerSample(p, sample_time[r]));
    out.records[r].residual_rms_rad =
        OutputErrorResidualRms(*records[r].data, p, out.records[r].initial_state, out.records[r].substeps);
  }
  result.nutation_phase_per_sample_rad = worst_phase;
  if (!(finite && result.parameters.IsValid(nullptr))) {
    result.status = Status(StatusCode::kFailure, summary.message);
    return out;
  }
  if (!(worst_phase <= kMaxResolvedNutationPhaseRad)) {
    result.termination = "UNRESOLVED_NUTATION";
    result.status = Status(StatusCode::kFailure,
                           fmt::format("the fitted nutation turns {:.3g} rad per sample on a record (> {}): an "
                                       "aliased fit to the noise",
                                       worst_phase, kMaxResolvedNutationPhaseRad));
    return out;
  }
  result.status = Status(summary.termination_type == ceres::CONVERGENCE ? StatusCode::kSuccess
                                                                        : StatusCode::kNotConverged,
                         summary.message);

  // Counts and the scale factor ŝ² = 2 cost / (n − dim q) of the weighted residuals.
  double squares = 0.0;
  for (std::size_t r = 0; r < count; ++r) {
    const std::size_t n = 2 * records[r].data->included();
    result.residual_count += n;
    squares += out.records[r].residual_rms_rad * out.records[r].residual_rms_rad * static_cast<double>(n);
  }
  result.free_unknowns = shared_size - static_cast<int>(fixed_shared.size()) + static_cast<int>(count) * local_size;
  const double n_residuals = static_cast<double>(result.residual_count);
  result.residual_rms_rad = std::sqrt(squares / n_residuals);
  result.noise_sigma_rad = std::sqrt(2.0 * result.final_cost / (n_residuals - result.free_unknowns));
  if (!options.compute_uncertainty) return out;

  // The information of the first record's columns with every other record's own ones
  // eliminated: the rows w_r R_r of each record in the joint columns [the other records'
  // own | the first record's m], then the trailing m × m block of their triangular factor
  // (the square root of the Schur complement; solvers/output_error_uncertainty.h).
  const int others = static_cast<int>(count - 1) * local_size;
  RowBlockQr joint(others + m);
  Eigen::VectorXd row(others + m);
  for (std::size_t r = 0; r < count; ++r) {
    const Eigen::MatrixXd rr = costs[r]->inner().SquareRootInformationAt(z_record[r]);
    if (rr.size() == 0) {
      result.covariance_message = "the model diverges at the estimate";
      return out;
    }
    for (Eigen::Index k = 0; k < rr.rows(); ++k) {
      row.setZero();
      for (int i = 0; i < m; ++i) {
        const JointColumn& c = columns[static_cast<std::size_t>(i)];
        const int at = (c.shared || r == 0) ? others + i : static_cast<int>(r - 1) * local_size + c.index;
        row[at] = costs[r]->weight() * rr(k, i);
      }
      joint.AddRow(row);
    }
  }
  const Eigen::MatrixXd r_first = joint.R().bottomRightCorner(m, m);
  ComputeUncertainty(c0, z_record[0], r_first, points[0].FreeColumns(), &result);
  return out;
}

}  // namespace hosmid
