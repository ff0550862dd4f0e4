#ifndef HOSMID_SOLVERS_OUTPUT_SENSITIVITIES_H_
#define HOSMID_SOLVERS_OUTPUT_SENSITIVITIES_H_

// The model outputs y_k = [θ(t_k), ψ(t_k)] of the nonlinear model (docs/conventions.md §1) under
// zero-order-held torques, and their sensitivities S_k = ∂y_k/∂q with respect to the
// physical parameters and the initial state, by forward-mode automatic
// differentiation (ceres::Jet, inside the .cc only) through the fixed-step RK4
// integrator of core/zoh_integrator.h. This is the Jacobian of the output-error fit
// and the input of the Cramér–Rao bound.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/model_structure.h"
#include "core/parallel.h"
#include "core/parameters.h"
#include "core/predictor.h"

namespace hosmid {

/// Which quantities the sensitivities are taken with respect to. Column order of the
/// Jacobian: h, Jy, Jz, k1, k2, k3, k4, then D (if with_inertia_difference), then the
/// extension parameters of `extensions` (ModelStructure::ParameterNames order), then
/// θ0, θ̇0, ψ0, ψ̇0 (if with_initial_state), then the disturbance intensities q1, q2 of
/// the predictor (if with_disturbance; core/predictor.h). Physical units (no log scaling).
struct SensitivityLayout {
  bool with_inertia_difference = false;
  bool with_initial_state = true;
  bool with_disturbance = false;
  // When D is not a column: true ties D to Jy (docs/conventions.md §1, D = Jy unless estimated), so
  // ∂/∂Jy includes the large-angle terms; false holds model.D fixed.
  bool inertia_difference_is_Jy = true;
  // Extension groups whose parameters are columns (the model must have them on).
  ModelStructure extensions;

  int extension_offset() const { return 7 + (with_inertia_difference ? 1 : 0); }
  int initial_state_offset() const { return extension_offset() + extensions.size(); }
  int predictor_offset() const { return initial_state_offset() + (with_initial_state ? 4 : 0); }
  int size() const { return predictor_offset() + (with_disturbance ? kDisturbanceSize : 0); }
  /// Column names in order (kAllParameterNames entries, then theta0, theta_rate0, psi0,
  /// psi_rate0, then kDisturbanceNames).
  std::vector<std::string> ColumnNames() const;
  /// The parameter table's row (core/parameters.h) of each parameter column, in order
  /// (initial_state_offset() entries).
  std::vector<std::size_t> ParameterRows() const;
};

/// The largest number of columns (7 parameters + D + 12 extension parameters + 4 initial
/// states + 2 disturbance intensities).
inline constexpr int kMaxSensitivityColumns = 26;

/// What turns the simulation into the one-step predictor of core/predictor.h: the
/// measured angles it corrects towards, the disturbance intensities of its gain (the
/// columns' values when the layout has them, else constants) and the sample time of its
/// linearization. Null = the output-error simulation.
struct PredictorInput {
  const double* measured = nullptr;         // [θ̃_0, ψ̃_0, θ̃_1, …], 2N values, rad
  const unsigned char* excluded = nullptr;  // N flags (nonzero: not corrected), or null
  Eigen::Vector2d disturbance = Eigen::Vector2d::Zero();  // q1, q2, (N·m/rad)²
  double sample_time_s = 0.0;               // the record's mean step
};

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct OutputTrajectory {
  // [θ_0, ψ_0, θ_1, ψ_1, …], rad; 2N entries.
  Eigen::VectorXd outputs;
  // 2N × layout.size(), row 2k = ∂θ_k/∂q, row 2k+1 = ∂ψ_k/∂q (empty if not asked).
  RowMajorMatrix jacobian;
  // False if the integration produced a non-finite state (the model diverged); the
  // outputs after that point are NaN.
  bool finite = true;
};

/// Outputs (and, if with_jacobian, sensitivities) of the model `model` (D explicit)
/// from x(t_0) = x0 on the grid t with torque[k] held over [t_k, t_{k+1}), RK4 with
/// `substeps` steps per interval; with `predictor` the one-step predictions ŷ_k of
/// core/predictor.h instead. CHECKs equal lengths and substeps ≥ 1.
OutputTrajectory ComputeOutputTrajectory(const ModelParameters<double>& model,
                                         const State4d& x0, const std::vector<double>& t,
                                         const std::vector<Eigen::Vector2d>& torque,
                                         int substeps, const SensitivityLayout& layout,
                                         bool with_jacobian, const PredictorInput* predictor = nullptr);

/// Receives sample k's outputs θ_k, ψ_k and their sensitivity rows ∂θ_k/∂q, ∂ψ_k/∂q
/// (layout.size() values each, the column order above), in order k = 0, 1, …
using SensitivitySink = std::function<void(std::size_t k, double theta, double psi,
                                           const double* dtheta_dq, const double* dpsi_dq)>;

/// The same pass as ComputeOutputTrajectory(…, with_jacobian = true) without storing
/// anything: each sample is handed to `sink` as it is computed (O(1) memory; the
/// output-error fit streams the rows into Ceres' Jacobian and into a RowBlockQr).
/// Returns false if the model diverged (the sink has then seen the samples before).
/// With `predictor`: the one-step predictions and their sensitivities (through the
/// corrections; K's columns when the layout has them).
bool StreamOutputSensitivities(const ModelParameters<double>& model, const State4d& x0,
                               const std::vector<double>& t,
                               const std::vector<Eigen::Vector2d>& torque, int substeps,
                               const SensitivityLayout& layout, const SensitivitySink& sink,
                               const PredictorInput* predictor = nullptr);

/// The fewest columns ComputeOutputSensitivities shares between two threads.
inline constexpr int kMinSplitColumns = 8;
/// Whether ComputeOutputSensitivities splits a pass of `columns` columns in two halves
/// (two or more worker threads and at least kMinSplitColumns columns).
inline bool SplitsOutputSensitivities(int columns) { return WorkerThreads() >= 2 && columns >= kMinSplitColumns; }

/// Receives the samples [first, first + count) of a pass: their outputs [θ, ψ, …] (2 count
/// values) and sensitivity rows (2 count × layout.size(), row-major, rows as
/// ComputeOutputTrajectory's), in order of `first`, one call at a time; the arrays are
/// valid during the call only.
using SensitivityChunkSink = std::function<void(std::size_t first, std::size_t count, const double* outputs,
                                                const double* rows)>;
/// Samples per chunk of ChunkOutputSensitivities (the last may have fewer).
inline constexpr std::size_t kSensitivityChunkSamples = 512;

/// The pass of StreamOutputSensitivities in chunks of kSensitivityChunkSamples samples, on
/// two threads as ComputeOutputSensitivities when SplitsOutputSensitivities: the halves
/// meet at each chunk's end and the sink gets it while they fill the next, so memory is
/// two chunks whatever the record's length (the output-error fit folds them into its QR,
/// solvers/internal/fit_problem.h). The rows are those of the one-thread pass, bit for
/// bit. Returns false if the model diverged (the sink has then seen chunks before).
bool ChunkOutputSensitivities(const ModelParameters<double>& model, const State4d& x0,
                              const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque, int substeps,
                              const SensitivityLayout& layout, const SensitivityChunkSink& sink,
                              const PredictorInput* predictor = nullptr);

/// The same pass as StreamOutputSensitivities, into arrays: outputs [θ_0, ψ_0, θ_1, …] (2N
/// values) and jacobian (2N × layout.size(), row-major, rows as ComputeOutputTrajectory's).
/// With two or more worker threads (core/parallel.h) and at least kMinSplitColumns columns,
/// two passes run side by side, each integrating the values and carrying half of the
/// columns: the figures are the one-thread pass's (each column's dual part depends only on
/// the values and its own column), at a little over half its wall time. Returns false if
/// the model diverged.
bool ComputeOutputSensitivities(const ModelParameters<double>& model, const State4d& x0,
                                const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque,
                                int substeps, const SensitivityLayout& layout, double* outputs, double* jacobian,
                                const PredictorInput* predictor = nullptr);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_OUTPUT_SENSITIVITIES_H_
