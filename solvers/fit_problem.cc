#include "solvers/internal/fit_problem.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "core/check.h"
#include "core/parallel.h"
#include "core/zoh_integrator.h"
#include "solvers/internal/ceres_logging.h"
#include "solvers/output_sensitivities.h"
#include "solvers/row_block_qr.h"

namespace hosmid::internal {

// ---- TrajectoryCost ----

TrajectoryCost::TrajectoryCost(const OutputErrorData& data, std::size_t begin, std::size_t samples,
                               const Coordinates& coordinates, int substeps, int jacobian_substeps)
    : coordinates_(coordinates), substeps_(substeps), jacobian_substeps_(jacobian_substeps) {
  HOSMID_CHECK(begin + samples <= data.size());
  const auto first = static_cast<std::ptrdiff_t>(begin);
  const auto last = static_cast<std::ptrdiff_t>(begin + samples);
  t_.assign(data.t.begin() + first, data.t.begin() + last);
  torque_.assign(data.torque.begin() + first, data.torque.begin() + last);
  measured_.resize(static_cast<Eigen::Index>(2 * samples));
  for (std::size_t k = 0; k < samples; ++k) {
    measured_[static_cast<Eigen::Index>(2 * k)] = data.theta_measured[begin + k];
    measured_[static_cast<Eigen::Index>(2 * k + 1)] = data.psi_measured[begin + k];
  }
  if (!data.excluded.empty()) excluded_.assign(data.excluded.begin() + first, data.excluded.begin() + last);
  sample_time_s_ = samples >= 2 ? (t_.back() - t_.front()) / static_cast<double>(samples - 1) : 0.0;
  set_num_residuals(coordinates.size() + 1);
  mutable_parameter_block_sizes()->push_back(coordinates.size());
}

namespace {

bool SameZ(const Eigen::VectorXd& at, const double* z, int m) {
  return at.size() == m && std::equal(at.data(), at.data() + m, z);
}

}  // namespace

bool TrajectoryCost::EnsureResiduals(const double* z) const {
  const int m = coordinates_.size();
  if (SameZ(residual_z_, z, m)) return true;
  residual_z_.resize(0);
  residual_values_.resize(measured_.size());
  if (!ResidualPass(z, residual_values_.data())) return false;
  residual_z_ = Eigen::Map<const Eigen::VectorXd>(z, m);
  return true;
}

bool TrajectoryCost::EnsureJacobian(const double* z) const {
  const int m = coordinates_.size();
  // Ceres asks for the Jacobian at the same point more than once (the first point of a
  // stage that continues the last): the last compressed pair is kept.
  if (SameZ(last_z_, z, m)) return true;
  const double* accurate = nullptr;
  if (jacobian_substeps_ != substeps_) {
    // Residuals at `substeps` (usually those of the trial step Ceres just accepted), the
    // sensitivities from the cheaper pass. With equal counts the Jet pass's values are
    // the residual pass's, bit for bit.
    if (!EnsureResiduals(z)) return false;
    accurate = residual_values_.data();
  }
  last_z_.resize(0);
  if (!JetPass(z, jacobian_substeps_, accurate, &last_compressed_)) return false;
  last_z_ = Eigen::Map<const Eigen::VectorXd>(z, m);
  return true;
}

void TrajectoryCost::Prepare(const Eigen::VectorXd& z, bool jacobian) const {
  if (jacobian) {
    EnsureJacobian(z.data());
  } else if (!SameZ(last_z_, z.data(), coordinates_.size())) {
    EnsureResiduals(z.data());
  }
}

bool TrajectoryCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* z = parameters[0];
  const int m = coordinates_.size();
  if (jacobians == nullptr || jacobians[0] == nullptr) {
    // The cost alone (Ceres' trial points, the fit's cost at its solution): ‖r‖ in the
    // first entry — from the last Jacobian point's factor, ‖[c; ρ]‖, when it is that point.
    Eigen::Map<Eigen::VectorXd> out(residuals, m + 1);
    if (SameZ(last_z_, z, m)) {
      out.setZero();
      out[0] = last_compressed_.col(m).norm();
      return true;
    }
    if (!EnsureResiduals(z)) return false;
    out.setZero();
    out[0] = residual_values_.norm();
    return true;
  }
  if (!EnsureJacobian(z)) return false;
  Eigen::VectorXd q, dq_dz;
  coordinates_.ToPhysical(z, &q, &dq_dz);
  // r̃ = [Q₁ᵀr; ρ], J̃ = [R diag(dq/dz); 0] (the class comment).
  const Eigen::MatrixXd& a = last_compressed_;
  Eigen::Map<Eigen::VectorXd>(residuals, m + 1) = a.col(m);
  Eigen::Map<RowMajorMatrix> jacobian(jacobians[0], m + 1, m);
  jacobian.setZero();
  jacobian.topRows(m) = a.topLeftCorner(m, m) * dq_dz.asDiagonal();
  return true;
}

Eigen::MatrixXd TrajectoryCost::SquareRootInformationAt(const Eigen::VectorXd& z) const {
  if (const CacheEntry* hit = Find(z.data(), substeps_)) return hit->factor;
  // The last Jacobian pass of a fit is at its solution, with the iterations' substeps: its
  // sensitivities are within ~1e-5 of their size of the accurate ones (solvers/
  // output_error_fit.cc, JacobianSubsteps), far inside the standard errors' own sampling
  // error (√(2/N) relative), so the factor is taken from it rather than from a new pass.
  if (const CacheEntry* hit = Find(z.data(), jacobian_substeps_)) return hit->factor;
  Eigen::MatrixXd compressed;
  if (!JetPass(z.data(), substeps_, nullptr, &compressed)) return Eigen::MatrixXd();
  const CacheEntry* entry = Find(z.data(), substeps_);
  return entry != nullptr ? entry->factor : Eigen::MatrixXd();
}

const TrajectoryCost::CacheEntry* TrajectoryCost::Find(const double* z, int substeps) const {
  for (const CacheEntry& e : cache_) {
    if (e.substeps == substeps && e.z.size() == coordinates_.size() &&
        std::equal(e.z.data(), e.z.data() + e.z.size(), z)) {
      return &e;
    }
  }
  return nullptr;
}

bool TrajectoryCost::ResidualPass(const double* z, double* residuals) const {
  Eigen::VectorXd q, dq_dz;
  coordinates_.ToPhysical(z, &q, &dq_dz);
  ++double_passes_;
  const ModelParameters<double> model = coordinates_.Model(q);
  const bool predictor = coordinates_.layout.with_disturbance;
  const Eigen::Vector2d disturbance = coordinates_.Disturbance(q);
  const PredictorGain<double> gain =
      predictor ? SteadyStateKalmanGain(model, disturbance[0], disturbance[1], sample_time_s_) : PredictorGain<double>::Zero();
  const bool finite = IntegrateHeldTorques<double>(
      model, coordinates_.InitialState(q), t_, torque_, substeps_,
      [&](std::size_t k, State4d& x) {
        if (Excluded(k)) {
          residuals[2 * k] = residuals[2 * k + 1] = 0.0;
          return;
        }
        const Eigen::Vector2d y = MeasuredAngles<double>(x, model);
        residuals[2 * k] = y[0] - measured_[static_cast<Eigen::Index>(2 * k)];
        residuals[2 * k + 1] = y[1] - measured_[static_cast<Eigen::Index>(2 * k + 1)];
        if (predictor) CorrectPredictedState(&x, gain, -residuals[2 * k], -residuals[2 * k + 1]);
      },
      [](const State4d& x) { return x.allFinite(); });
  return finite && Eigen::Map<const Eigen::VectorXd>(residuals, measured_.size()).allFinite();
}

bool TrajectoryCost::JetPass(const double* z, int substeps, const double* accurate_residuals,
                             Eigen::MatrixXd* compressed) const {
  const int m = coordinates_.size();
  const auto width = static_cast<std::size_t>(m);
  Eigen::VectorXd q, dq_dz;
  coordinates_.ToPhysical(z, &q, &dq_dz);
  ++jet_passes_;
  PredictorInput predictor;
  predictor.measured = measured_.data();
  predictor.excluded = excluded_.empty() ? nullptr : excluded_.data();
  predictor.disturbance = coordinates_.Disturbance(q);
  predictor.sample_time_s = sample_time_s_;
  const PredictorInput* with_predictor = coordinates_.layout.with_disturbance ? &predictor : nullptr;
  // Rows [S_k | r_k] (physical sensitivities, the residual) folded into the QR a chunk at a
  // time, as the pass (one thread or two) hands them over.
  RowBlockQr factor(m + 1);
  double row[kMaxSensitivityColumns + 1];
  HOSMID_CHECK(m <= kMaxSensitivityColumns);
  bool finite = true;
  auto fold = [&](std::size_t r, double output, const double* s) {
    if (Excluded(r / 2)) return;
    const double residual = accurate_residuals != nullptr ? accurate_residuals[r]
                                                          : output - measured_[static_cast<Eigen::Index>(r)];
    std::copy_n(s, width, row);
    row[m] = residual;
    finite = finite && std::isfinite(residual);
    factor.AddRow(row);
  };
  const bool passed = ChunkOutputSensitivities(
      coordinates_.Model(q), coordinates_.InitialState(q), t_, torque_, substeps, coordinates_.layout,
      [&](std::size_t first, std::size_t count, const double* outputs, const double* rows) {
        for (std::size_t i = 0; i < 2 * count; ++i) fold(2 * first + i, outputs[i], rows + i * width);
      },
      with_predictor);
  finite = passed && finite;
  if (!finite) return false;
  *compressed = factor.R();
  if (!compressed->allFinite()) return false;
  // Replace the older entry: Ceres may return to the previous point (a step rejected by
  // the function tolerance), so two entries are kept.
  CacheEntry& slot = cache_[next_slot_];
  next_slot_ = 1 - next_slot_;
  slot.z = Eigen::Map<const Eigen::VectorXd>(z, m);
  slot.substeps = substeps;
  slot.factor = compressed->topLeftCorner(m, m);
  return true;
}

// ---- RecordCost ----

RecordCost::RecordCost(std::unique_ptr<TrajectoryCost> inner, std::vector<ColumnHome> columns, int shared_size,
                       int log_size, double weight)
    : inner_(std::move(inner)), columns_(std::move(columns)), sizes_{shared_size, log_size, 0},
      with_log_(log_size > 0), weight_(weight) {
  for (const ColumnHome& c : columns_) {
    if (c.block == ColumnHome::Block::kState) sizes_[2] = std::max(sizes_[2], c.index + 1);
  }
  set_num_residuals(inner_->num_residuals());
  mutable_parameter_block_sizes()->push_back(shared_size);
  if (with_log_) mutable_parameter_block_sizes()->push_back(log_size);
  mutable_parameter_block_sizes()->push_back(sizes_[2]);
}

const double* RecordCost::BlockOf(ColumnHome::Block b, double const* const* parameters) const {
  switch (b) {
    case ColumnHome::Block::kShared: return parameters[0];
    case ColumnHome::Block::kLog: return parameters[1];
    case ColumnHome::Block::kState: return parameters[with_log_ ? 2 : 1];
  }
  return nullptr;
}

Eigen::VectorXd RecordCost::Gather(const double* shared, const double* log, const double* state) const {
  Eigen::VectorXd z(static_cast<Eigen::Index>(columns_.size()));
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const ColumnHome& c = columns_[i];
    const double* block = c.block == ColumnHome::Block::kShared ? shared
                          : c.block == ColumnHome::Block::kLog  ? log
                                                                : state;
    z[static_cast<Eigen::Index>(i)] = block[c.index];
  }
  return z;
}

bool RecordCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::VectorXd z = Gather(BlockOf(ColumnHome::Block::kShared, parameters),
                                   with_log_ ? BlockOf(ColumnHome::Block::kLog, parameters) : nullptr,
                                   BlockOf(ColumnHome::Block::kState, parameters));
  const double* z_pointer = z.data();
  const int rows = num_residuals();
  const int m = static_cast<int>(columns_.size());
  const int blocks = with_log_ ? 3 : 2;
  bool jacobian = false;
  for (int b = 0; jacobians != nullptr && b < blocks; ++b) jacobian = jacobian || jacobians[b] != nullptr;
  if (jacobian) jacobian_.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(m));
  double* inner_jacobians[1] = {jacobian ? jacobian_.data() : nullptr};
  if (!inner_->Evaluate(&z_pointer, residuals, jacobian ? inner_jacobians : nullptr)) return false;
  for (int k = 0; k < rows; ++k) residuals[k] *= weight_;
  if (!jacobian) return true;
  // Each column's output block, its width and its index there.
  const int widths[3] = {sizes_[0], with_log_ ? sizes_[1] : sizes_[2], sizes_[2]};
  for (int b = 0; b < blocks; ++b) {
    if (jacobians[b] != nullptr) std::fill_n(jacobians[b], static_cast<std::size_t>(rows) * widths[b], 0.0);
  }
  // Row by row (both sides row-major): each column to its block's place.
  HOSMID_CHECK(m <= kMaxSensitivityColumns);
  int block_of[kMaxSensitivityColumns];
  for (int i = 0; i < m; ++i) {
    const ColumnHome& c = columns_[static_cast<std::size_t>(i)];
    block_of[i] = c.block == ColumnHome::Block::kShared ? 0 : c.block == ColumnHome::Block::kLog ? 1 : blocks - 1;
  }
  for (int k = 0; k < rows; ++k) {
    const double* in = jacobian_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(m);
    for (int i = 0; i < m; ++i) {
      double* out = jacobians[block_of[i]];
      if (out == nullptr) continue;
      out[static_cast<std::size_t>(k) * static_cast<std::size_t>(widths[block_of[i]]) +
          static_cast<std::size_t>(columns_[static_cast<std::size_t>(i)].index)] = weight_ * in[i];
    }
  }
  return true;
}

// ---- FitProblem ----

namespace {

// A log's own parameter: its sensor offsets (the offsets group of the parameter table).
bool IsLogsOwn(const std::string& name) {
  const ParameterInfo* info = FindParameterInfo(name);
  return info != nullptr && info->kind == ParameterKind::kExtension && info->extension == ModelExtension::kOffsets;
}

}  // namespace

FitProblem::FitProblem(std::span<const FitRecord> records, std::vector<StartPoint> points)
    : records_(records.begin(), records.end()), points_(std::move(points)) {
  HOSMID_CHECK(!records_.empty() && points_.size() == records_.size());
  const Coordinates& c0 = points_[0].coordinates;
  const int m = c0.size();
  const int state = c0.layout.initial_state_offset();
  // The column homes (the same for every record: one structure).
  std::vector<ColumnHome> homes(static_cast<std::size_t>(m));
  int state_size = 0;
  for (int i = 0; i < m; ++i) {
    ColumnHome& h = homes[static_cast<std::size_t>(i)];
    if (i >= state && i < c0.layout.predictor_offset()) {
      h = {ColumnHome::Block::kState, state_size++};
    } else if (IsLogsOwn(c0.names[static_cast<std::size_t>(i)])) {
      h = {ColumnHome::Block::kLog, log_size_++};
    } else {
      h = {ColumnHome::Block::kShared, shared_size_++};
    }
  }
  homes_.assign(records_.size(), homes);
  for (const FitRecord& r : records_) log_count_ = std::max(log_count_, static_cast<std::size_t>(r.log) + 1);
  storage_.assign(static_cast<std::size_t>(shared_size_) + log_count_ * static_cast<std::size_t>(log_size_) +
                      records_.size() * static_cast<std::size_t>(state_size),
                  0.0);
  double* at = storage_.data();
  new (&z_shared_) Eigen::Map<Eigen::VectorXd>(at, shared_size_);  // Eigen's way to rebind a Map
  at += shared_size_;
  z_log_.clear();
  for (std::size_t l = 0; l < log_count_; ++l, at += log_size_) z_log_.emplace_back(at, log_size_);
  z_state_.clear();
  for (std::size_t r = 0; r < records_.size(); ++r, at += state_size) z_state_.emplace_back(at, state_size);
  std::vector<int> first_of_log(log_count_, -1);
  for (std::size_t r = 0; r < records_.size(); ++r) {
    const auto log = static_cast<std::size_t>(records_[r].log);
    if (first_of_log[log] < 0) first_of_log[log] = static_cast<int>(r);
    const StartPoint& owner = points_[static_cast<std::size_t>(first_of_log[log])];
    for (int i = 0; i < m; ++i) {
      const ColumnHome& h = homes[static_cast<std::size_t>(i)];
      StartPoint& p = points_[r];
      switch (h.block) {
        case ColumnHome::Block::kShared:
          p.coordinates.scale[i] = c0.scale[i];
          p.z[i] = points_[0].z[i];
          if (r == 0) z_shared_[h.index] = p.z[i];
          break;
        case ColumnHome::Block::kLog:
          p.coordinates.scale[i] = owner.coordinates.scale[i];
          p.z[i] = owner.z[i];
          if (first_of_log[log] == static_cast<int>(r)) z_log_[log][h.index] = p.z[i];
          break;
        case ColumnHome::Block::kState:
          z_state_[r][h.index] = p.z[i];
          break;
      }
    }
  }
}

Eigen::VectorXd FitProblem::RecordZ(std::size_t r) const {
  Eigen::VectorXd z(points_[r].coordinates.size());
  for (int i = 0; i < z.size(); ++i) {
    const ColumnHome& h = homes_[r][static_cast<std::size_t>(i)];
    z[i] = h.block == ColumnHome::Block::kShared ? z_shared_[h.index]
           : h.block == ColumnHome::Block::kLog  ? z_log_[static_cast<std::size_t>(records_[r].log)][h.index]
                                                 : z_state_[r][h.index];
  }
  return z;
}

Eigen::VectorXd FitProblem::RecordQ(std::size_t r) const {
  const Eigen::VectorXd z = RecordZ(r);
  Eigen::VectorXd q, dq_dz;
  points_[r].coordinates.ToPhysical(z.data(), &q, &dq_dz);
  return q;
}

Parameters FitProblem::RecordParameters(std::size_t r) const {
  return points_[r].coordinates.ToParameters(RecordQ(r));
}

State4d FitProblem::RecordInitialState(std::size_t r) const {
  return points_[r].coordinates.InitialState(RecordQ(r));
}

class FitProblem::PrepareRecords final : public ceres::EvaluationCallback {
 public:
  explicit PrepareRecords(FitProblem* problem) : problem_(*problem) {}
  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_evaluation_point*/) override {
    FitProblem& p = problem_;
    const std::size_t lanes = std::min<std::size_t>(p.costs_.size(), static_cast<std::size_t>(WorkerThreads()));
    ParallelFor(lanes, [&](std::size_t lane) {
      for (std::size_t r = lane; r < p.costs_.size(); r += lanes) {
        const double* log = p.log_size_ > 0 ? p.z_log_[static_cast<std::size_t>(p.records_[r].log)].data() : nullptr;
        p.costs_[r]->Prepare(p.z_shared_.data(), log, p.z_state_[r].data(), evaluate_jacobians);
      }
    });
  }

 private:
  FitProblem& problem_;
};

// Keeps the minimizer's last accepted point. Ceres leaves the parameter blocks where they
// are when it ends in FAILURE — with an evaluation callback, at its last trial point — so a
// fit whose Jacobian turned non-finite after good steps (five invalid steps in a row) would
// otherwise lose them all.
class FitProblem::LastAcceptedPoint final : public ceres::IterationCallback {
 public:
  explicit LastAcceptedPoint(FitProblem* problem) : problem_(*problem) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    // With update_state_every_iteration the blocks hold the accepted point here.
    if (summary.iteration == 0 || summary.step_is_successful) {
      shared_ = problem_.z_shared_;
      log_.assign(problem_.z_log_.begin(), problem_.z_log_.end());
      state_.assign(problem_.z_state_.begin(), problem_.z_state_.end());
      accepted_ = summary.iteration > 0;
    }
    return ceres::SOLVER_CONTINUE;
  }
  // Puts the last accepted point back; false when no step was accepted.
  bool Restore() const {
    if (!accepted_) return false;
    // Element-wise copies of equal sizes: the blocks keep their storage (Ceres holds it).
    problem_.z_shared_ = shared_;
    for (std::size_t i = 0; i < log_.size(); ++i) problem_.z_log_[i] = log_[i];
    for (std::size_t i = 0; i < state_.size(); ++i) problem_.z_state_[i] = state_[i];
    return true;
  }

 private:
  FitProblem& problem_;
  Eigen::VectorXd shared_;
  std::vector<Eigen::VectorXd> log_, state_;
  bool accepted_ = false;
};

FitProblem::~FitProblem() = default;

bool FitProblem::Run(const std::vector<std::size_t>& prefix, const std::vector<int>& substeps,
                     const std::vector<int>& jacobian_substeps, const ceres::Solver::Options& solver,
                     OutputErrorFitResult* result) {
  ceres::Problem::Options problem_options;
  if (prepare_ == nullptr) prepare_ = std::make_unique<PrepareRecords>(this);
  problem_options.evaluation_callback = prepare_.get();
  problem_ = std::make_unique<ceres::Problem>(problem_options);
  costs_.clear();
  blocks_.clear();
  for (std::size_t r = 0; r < records_.size(); ++r) {
    const FitRecord& record = records_[r];
    auto inner = std::make_unique<TrajectoryCost>(*record.data, record.begin, prefix[r], points_[r].coordinates,
                                                  substeps[r], jacobian_substeps[r]);
    auto* cost = new RecordCost(std::move(inner), homes_[r], shared_size_, log_size_, record.weight);
    std::vector<double*> blocks{z_shared_.data()};
    if (log_size_ > 0) blocks.push_back(z_log_[static_cast<std::size_t>(record.log)].data());
    blocks.push_back(z_state_[r].data());
    blocks_.push_back(problem_->AddResidualBlock(cost, nullptr, blocks));
    costs_.push_back(cost);
  }
  // Bounds and fixed columns: the shared ones from record 0, a log's from its records
  // (the same in each), the states' are free.
  std::vector<int> fixed_shared, fixed_log;
  for (std::size_t r = 0; r < records_.size(); ++r) {
    const StartPoint& p = points_[r];
    const bool first_of_log =
        std::none_of(records_.begin(), records_.begin() + static_cast<std::ptrdiff_t>(r),
                     [&](const FitRecord& other) { return other.log == records_[r].log; });
    auto home_block = [&](int i) -> double* {
      const ColumnHome& h = homes_[r][static_cast<std::size_t>(i)];
      if (h.block == ColumnHome::Block::kShared) return r == 0 ? z_shared_.data() : nullptr;
      if (h.block == ColumnHome::Block::kLog) {
        return first_of_log ? z_log_[static_cast<std::size_t>(records_[r].log)].data() : nullptr;
      }
      return z_state_[r].data();
    };
    for (const auto& [i, bound] : p.lower) {
      if (double* b = home_block(i)) problem_->SetParameterLowerBound(b, homes_[r][static_cast<std::size_t>(i)].index, bound);
    }
    for (const auto& [i, bound] : p.upper) {
      if (double* b = home_block(i)) problem_->SetParameterUpperBound(b, homes_[r][static_cast<std::size_t>(i)].index, bound);
    }
    if (r == 0) {
      for (int i : p.fixed) {
        const ColumnHome& h = homes_[0][static_cast<std::size_t>(i)];
        (h.block == ColumnHome::Block::kShared ? fixed_shared : fixed_log).push_back(h.index);
      }
    }
  }
  auto hold = [&](double* block, int size, const std::vector<int>& fixed) {
    if (fixed.empty()) return;
    if (static_cast<int>(fixed.size()) == size) {
      problem_->SetParameterBlockConstant(block);
    } else {
      problem_->SetManifold(block, new ceres::SubsetManifold(size, fixed));
    }
  };
  hold(z_shared_.data(), shared_size_, fixed_shared);
  for (Eigen::Map<Eigen::VectorXd>& log : z_log_) hold(log.data(), log_size_, fixed_log);
  ceres::Solver::Options options = solver;
  // The records' passes run side by side in the evaluation callback (PrepareRecords);
  // Ceres itself evaluates and sums the blocks on one thread. (With Ceres' own threads its
  // per-thread sums of costs and gradients depended on which thread took which block:
  // rank-deficient fits of the Quanser runs landed in a different place on every run.)
  options.num_threads = 1;
  if (records_.size() >= kSchurRecords) {
    // The states first (each in one residual block), then the shared and the logs' blocks.
    options.linear_solver_type = ceres::DENSE_SCHUR;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (Eigen::Map<Eigen::VectorXd>& state : z_state_) ordering->AddElementToGroup(state.data(), 0);
    ordering->AddElementToGroup(z_shared_.data(), 1);
    if (log_size_ > 0) {
      for (Eigen::Map<Eigen::VectorXd>& log : z_log_) ordering->AddElementToGroup(log.data(), 1);
    }
    options.linear_solver_ordering = ordering;
  }
  LastAcceptedPoint last_accepted(this);
  options.update_state_every_iteration = true;
  options.callbacks.push_back(&last_accepted);
  ceres::Solve(options, problem_.get(), &summary_);
  if (summary_.termination_type == ceres::FAILURE && last_accepted.Restore()) {
    // Not a failure of the estimate: the fit stops where its last good step left it.
    summary_.termination_type = ceres::NO_CONVERGENCE;
    summary_.message = "stopped at the last accepted step (" + summary_.message + ")";
  }
  std::size_t samples = 0;
  for (std::size_t n : prefix) samples += n;
  ReportSolve(summary_, fmt::format("output-error fit, {} record{}, {} samples", records_.size(),
                                    records_.size() == 1 ? "" : "s", samples));
  if (result->horizon_stages == 0) result->initial_cost = summary_.initial_cost;
  result->iterations += summary_.num_successful_steps + summary_.num_unsuccessful_steps;
  for (const RecordCost* cost : costs_) {
    result->jacobian_evaluations += cost->inner().jet_passes();
    result->residual_evaluations += cost->inner().double_passes();
  }
  result->solver_time_s += summary_.total_time_in_seconds;
  result->jacobian_time_s += summary_.jacobian_evaluation_time_in_seconds;
  ++result->horizon_stages;
  bool finite = summary_.IsSolutionUsable() && z_shared_.allFinite();
  for (const Eigen::Map<Eigen::VectorXd>& z : z_log_) finite = finite && z.allFinite();
  for (const Eigen::Map<Eigen::VectorXd>& z : z_state_) finite = finite && z.allFinite();
  return finite;
}

double FitProblem::CostOf(std::size_t r) const {
  double cost = 0.0;
  if (!problem_->EvaluateResidualBlock(blocks_[r], /*apply_loss_function=*/false, &cost, nullptr, nullptr)) {
    return std::numeric_limits<double>::infinity();
  }
  return cost;
}

Eigen::MatrixXd FitProblem::SquareRootInformation(std::size_t r) const {
  return costs_[r]->inner().SquareRootInformationAt(RecordZ(r));
}

int FitProblem::FreeUnknowns() const {
  const std::vector<int> free = points_[0].FreeColumns();
  int shared = 0, log = 0;
  for (int i : free) {
    const ColumnHome& h = homes_[0][static_cast<std::size_t>(i)];
    if (h.block == ColumnHome::Block::kShared) ++shared;
    if (h.block == ColumnHome::Block::kLog) ++log;
  }
  return shared + static_cast<int>(log_count_) * log + static_cast<int>(records_.size()) * static_cast<int>(z_state_[0].size());
}

Eigen::MatrixXd FitProblem::SquareRootInformationOfFirst() const {
  const int m = points_[0].coordinates.size();
  // One record: nothing to eliminate (its rows weighted as the problem's are).
  if (records_.size() == 1) return records_[0].weight * SquareRootInformation(0);
  // Columns: [other records' x(t_0) | other logs' offsets | record 0's m].
  const int states = static_cast<int>(z_state_[0].size());
  const int others_state = static_cast<int>(records_.size() - 1) * states;
  const int log0 = records_[0].log;
  std::vector<int> log_column(log_count_, -1);
  int at = others_state;
  for (std::size_t l = 0; l < log_count_; ++l) {
    if (static_cast<int>(l) == log0) continue;
    log_column[l] = at;
    at += log_size_;
  }
  const int own = at;
  RowBlockQr joint(own + m);
  Eigen::VectorXd row(own + m);
  for (std::size_t r = 0; r < records_.size(); ++r) {
    const Eigen::MatrixXd rr = SquareRootInformation(r);
    if (rr.size() == 0) return Eigen::MatrixXd();
    for (Eigen::Index k = 0; k < rr.rows(); ++k) {
      row.setZero();
      for (int i = 0; i < m; ++i) {
        const ColumnHome& h = homes_[r][static_cast<std::size_t>(i)];
        int column = own + i;
        if (h.block == ColumnHome::Block::kState && r != 0) {
          column = static_cast<int>(r - 1) * states + h.index;
        } else if (h.block == ColumnHome::Block::kLog && records_[r].log != log0) {
          column = log_column[static_cast<std::size_t>(records_[r].log)] + h.index;
        }
        row[column] = records_[r].weight * rr(k, i);
      }
      joint.AddRow(row);
    }
  }
  return joint.R().bottomRightCorner(m, m);
}

}  // namespace hosmid::internal
