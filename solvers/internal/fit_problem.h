#ifndef HOSMID_SOLVERS_INTERNAL_FIT_PROBLEM_H_
#define HOSMID_SOLVERS_INTERNAL_FIT_PROBLEM_H_

// The one Ceres problem of every output-error fit (solvers/output_error_fit.h;
// docs/output_error.md, "The fit problem"): internal to solvers/ (this folder is not
// installed), so it may name Ceres types.
//
// Unknowns, in parameter blocks:
//   shared — the physical parameters of the gyroscope (the seven, D, the extension
//            groups but the offsets), one block for all records;
//   log    — per log, its sensor offsets (θ_off, ψ_off) when the offsets group is on:
//            every record of one log (the pieces of a log split at a gap, later its
//            segments) shares them;
//   state  — per record, its x(t_0).
// One residual block per record, r_k = w (y_k(p, offsets, x0) − ỹ_k) over its samples
// (or a prefix of them: the horizon stages of a continuation), from TrajectoryCost: the
// RK4 pass of core/zoh_integrator.h for the residuals and the Jet sensitivity pass of
// solvers/output_sensitivities.h for the Jacobian, compressed to m + 1 rows per record.
// The next unknowns and residuals (several initial states per record, a predictor's
// residual) are added here.

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "solvers/fit_coordinates.h"
#include "solvers/output_error_fit.h"

namespace hosmid::internal {

// One record's residuals over its first `samples` samples from `begin`: r_k = y_k(q) − ỹ_k
// in one z (the record's Coordinates), handed to Ceres compressed (docs/output_error.md,
// "The fit problem"). Each Jacobian pass folds the rows [S_k | r_k] of the physical
// sensitivities and the residuals, as they are computed, into a RowBlockQr:
//
//   [S r] = Q [R  c; 0  ρ; 0  0],   so that for every step δ (physical)
//   ‖r + S δ‖² = ‖c + R δ‖² + ρ²,
//
// and Ceres sees m + 1 residuals r̃ = [c; ρ] with the Jacobian J̃ = [R diag(dq/dz); 0]:
// the same cost, gradient J̃ᵀr̃ = Jᵀr, Gauss–Newton matrix J̃ᵀJ̃ = JᵀJ and model cost of
// every step as the 2N residuals, hence Levenberg–Marquardt's steps, up to rounding, for
// O(m²) memory (and the pass's two chunks) instead of the 2N × m Jacobian and Ceres'
// copies of it. A residual-only evaluation (Ceres' trial points, which use the cost
// alone) returns r̃ = [‖r‖, 0, …].
// R is kept with the z it was taken at: the covariance and the CRLB at the solution
// reuse it.
class TrajectoryCost final : public ceres::CostFunction {
 public:
  // `substeps`: RK4 steps per interval of the residuals (the model's outputs);
  // `jacobian_substeps` (≤ substeps): of the Jacobian passes during the iterations.
  TrajectoryCost(const OutputErrorData& data, std::size_t begin, std::size_t samples, const Coordinates& coordinates,
                 int substeps, int jacobian_substeps);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // Computes what Evaluate at z will ask for (the residual pass, and with `jacobian` the
  // Jet pass) into the caches, so that Evaluate only copies: FitProblem's evaluation
  // callback runs this for every record side by side before Ceres evaluates them in order.
  // A pass that diverges leaves the cache as it was (Evaluate then reports it).
  void Prepare(const Eigen::VectorXd& z, bool jacobian) const;

  int jet_passes() const { return jet_passes_; }
  int double_passes() const { return double_passes_; }
  // R (physical units, m × m) with RᵀR = Σ S_kᵀ S_k at z: the cached factor of a pass at z
  // (with the residuals' substeps, else the Jacobian passes'), or one computed with the
  // residuals' substeps; empty if the model diverges there.
  Eigen::MatrixXd SquareRootInformationAt(const Eigen::VectorXd& z) const;

 private:
  struct CacheEntry {
    Eigen::VectorXd z;
    int substeps = 0;
    Eigen::MatrixXd factor;  // R, physical units
  };
  const CacheEntry* Find(const double* z, int substeps) const;
  bool ResidualPass(const double* z, double* residuals) const;
  // The residuals at z at `substeps` into residual_values_ (kept if already there).
  bool EnsureResiduals(const double* z) const;
  // The compressed factor at z into last_compressed_ (kept if already there).
  bool EnsureJacobian(const double* z) const;
  // The Jet pass with `substeps` RK4 steps per interval: *compressed = the (m + 1)² factor
  // [R c; 0 ρ] of the rows [S_k | r_k], r_k from `accurate_residuals` if given, else the
  // pass's own outputs; caches R. False if the model diverges.
  bool JetPass(const double* z, int substeps, const double* accurate_residuals, Eigen::MatrixXd* compressed) const;
  bool Excluded(std::size_t k) const { return !excluded_.empty() && excluded_[k] != 0; }

  Coordinates coordinates_;
  int substeps_;
  int jacobian_substeps_;
  double sample_time_s_ = 0.0;  // the samples' mean step (the predictor's linearization)
  std::vector<unsigned char> excluded_;  // empty = none
  std::vector<double> t_;
  std::vector<Eigen::Vector2d> torque_;
  Eigen::VectorXd measured_;
  mutable int jet_passes_ = 0;
  mutable int double_passes_ = 0;
  mutable CacheEntry cache_[2];
  mutable int next_slot_ = 0;
  // The last Jacobian evaluation's z and factor [R c; 0 ρ], and the last residual pass
  // (z and the 2N residuals at `substeps`).
  mutable Eigen::VectorXd last_z_;
  mutable Eigen::MatrixXd last_compressed_;
  mutable Eigen::VectorXd residual_z_;
  mutable Eigen::VectorXd residual_values_;
};

// Where column i of a record's coordinates lives in the problem.
struct ColumnHome {
  enum class Block { kShared, kLog, kState } block = Block::kShared;
  int index = 0;  // within its block
};

// One record's weighted residuals over its blocks [shared, (log,) state]: the record's
// z (its coordinates' order) is gathered from them; the Jacobian of the wrapped
// TrajectoryCost is scattered back.
class RecordCost final : public ceres::CostFunction {
 public:
  RecordCost(std::unique_ptr<TrajectoryCost> inner, std::vector<ColumnHome> columns, int shared_size,
             int log_size, double weight);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // TrajectoryCost::Prepare at the record's z in these blocks.
  void Prepare(const double* shared, const double* log, const double* state, bool jacobian) const {
    inner_->Prepare(Gather(shared, log, state), jacobian);
  }

  // The record's z from its blocks (log = nullptr when there is no log block).
  Eigen::VectorXd Gather(const double* shared, const double* log, const double* state) const;
  const TrajectoryCost& inner() const { return *inner_; }
  double weight() const { return weight_; }

 private:
  const double* BlockOf(ColumnHome::Block b, double const* const* parameters) const;
  std::unique_ptr<TrajectoryCost> inner_;
  std::vector<ColumnHome> columns_;
  int sizes_[3];
  bool with_log_;
  double weight_;
  mutable std::vector<double> jacobian_;  // the record's 2N × m Jacobian, row-major
};

// The fit's records in the blocks above, and the Levenberg–Marquardt runs on them (the
// horizon stages of one fit), all moving the same blocks.
class FitProblem {
 public:
  // From this many records on, the normal equations are solved by eliminating the
  // records' x(t_0) first (Ceres' DENSE_SCHUR): the segments of a multiple-shooting fit
  // make hundreds of such blocks, each coupled to the shared ones only.
  static constexpr std::size_t kSchurRecords = 5;

  // `points[r]` is record r's start in its own coordinates (solvers/fit_coordinates.h);
  // `logs[r]` the index of its log. The shared columns take the first record's scales,
  // the log columns the scales of the log's first record, so that one z means one p.
  FitProblem(std::span<const FitRecord> records, std::vector<StartPoint> points);
  ~FitProblem();
  FitProblem(const FitProblem&) = delete;  // its evaluation callback points to it
  FitProblem& operator=(const FitProblem&) = delete;

  std::size_t records() const { return records_.size(); }
  const Coordinates& coordinates(std::size_t r) const { return points_[r].coordinates; }
  const StartPoint& start(std::size_t r) const { return points_[r]; }
  // Record r's z now (its coordinates' order).
  Eigen::VectorXd RecordZ(std::size_t r) const;
  // Record r's physical q now (layout order), its parameters (its log's offsets) and x(t_0).
  Eigen::VectorXd RecordQ(std::size_t r) const;
  Parameters RecordParameters(std::size_t r) const;
  State4d RecordInitialState(std::size_t r) const;

  // One Levenberg–Marquardt run over the first prefix[r] samples of each record, with
  // substeps[r] RK4 steps per interval (the Jacobian passes' from jacobian_substeps[r]);
  // `solver` the Ceres options. Adds its counts to `result`; false when it left no
  // usable solution.
  bool Run(const std::vector<std::size_t>& prefix, const std::vector<int>& substeps,
           const std::vector<int>& jacobian_substeps, const ceres::Solver::Options& solver,
           OutputErrorFitResult* result);

  const ceres::Solver::Summary& summary() const { return summary_; }
  // ½ Σ_k ‖r_k‖² of record r's block at the solution (weighted), from the last run.
  double CostOf(std::size_t r) const;
  // R of record r's sensitivities at the solution (physical units), from the last run.
  Eigen::MatrixXd SquareRootInformation(std::size_t r) const;
  // The free columns' count of the whole problem (the shared ones free, every log's and
  // record's own).
  int FreeUnknowns() const;

  // The square-root information of record 0's m coordinates with every other record's
  // own unknowns (its x(t_0), the other logs' offsets) eliminated — the trailing m × m
  // block of the triangular factor of all records' weighted rows in the columns
  // [the others' own | record 0's m] (the square root of the Schur complement); empty if
  // the model diverges on a record at the solution.
  Eigen::MatrixXd SquareRootInformationOfFirst() const;

 private:
  std::vector<FitRecord> records_;
  std::vector<StartPoint> points_;
  std::vector<std::vector<ColumnHome>> homes_;  // per record, per column
  int shared_size_ = 0, log_size_ = 0;
  std::size_t log_count_ = 0;
  // The blocks, views of one buffer laid out [shared | the logs' | the states'] (the
  // problems hold their data(): never resized after construction). One buffer in that
  // order because Ceres orders the blocks of an ordering group by their addresses: with a
  // heap allocation each, the Jacobian's column order — and so the last bits of every
  // fit — followed the heap's layout (the input file's name moved a Quanser fit).
  std::vector<double> storage_;
  Eigen::Map<Eigen::VectorXd> z_shared_{nullptr, 0};
  std::vector<Eigen::Map<Eigen::VectorXd>> z_log_, z_state_;
  // Before each of Ceres' evaluations: every record's passes side by side (ParallelFor),
  // each into its own cost's caches; Ceres then evaluates the blocks in order on one
  // thread, so that its sums of costs and gradients — and the fit — do not depend on the
  // threads' timing.
  class PrepareRecords;
  std::unique_ptr<PrepareRecords> prepare_;
  class LastAcceptedPoint;  // Run's iteration callback: a FAILURE after good steps keeps them
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<const RecordCost*> costs_;  // owned by problem_
  std::vector<ceres::ResidualBlockId> blocks_;
  ceres::Solver::Summary summary_;
};

}  // namespace hosmid::internal

#endif  // HOSMID_SOLVERS_INTERNAL_FIT_PROBLEM_H_
