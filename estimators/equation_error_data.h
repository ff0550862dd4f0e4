#ifndef HOSMID_ESTIMATORS_EQUATION_ERROR_DATA_H_
#define HOSMID_ESTIMATORS_EQUATION_ERROR_DATA_H_

// The valid window of a differentiated dataset as column vectors, the raw material of
// every equation-error regression (Eqs. 9, 11, 28, 31, 34), and the checks shared by
// the equation-error estimators (enough samples, the torques and the states excited).

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/differentiated_dataset.h"
#include "core/parameters.h"
#include "core/status.h"
#include "estimators/estimator.h"
#include "estimators/least_squares.h"

namespace hosmid {

/// Samples [valid_begin, valid_end) of a dataset — or of several records, stacked — one
/// Eigen column per signal.
struct EquationErrorData {
  Eigen::VectorXd theta, theta_d, psi, psi_d;  // x̂ = [θ, θ̇, ψ, ψ̇], rad and rad/s
  Eigen::VectorXd theta_dd, psi_dd;            // θ̈, ψ̈, rad/s²
  Eigen::VectorXd tau1, tau2;                  // held torques, N·m
  std::size_t first_index = 0;                 // dataset index of row 0 (of the first record)
  // τ, s; of several records the largest (what a prefilter's Nyquist check needs).
  double sample_time_s = 0.0;
  // The records' rows [begin, end) with their own sample time, in order: one piece per
  // record, covering every row. Time-series operations (the zero-phase prefilter, torque
  // differences) run within a piece, never across two records.
  struct Piece {
    Eigen::Index begin = 0, end = 0;
    double sample_time_s = 0.0;
  };
  std::vector<Piece> pieces;

  Eigen::Index size() const { return theta.size(); }
  /// X = [θ θ̇ ψ ψ̇] as an N×4 matrix (the transpose of the paper's 4×N X).
  Eigen::MatrixXd States() const;
  /// The piece holding row k.
  const Piece& PieceOf(Eigen::Index k) const;
};

/// Which torque to pair with the derivative estimates at t_k (docs/conventions.md §1: torque sample k
/// is held over [t_k, t_{k+1}), so θ̈ jumps at every t_k).
enum class TorqueAlignment {
  // Smooth derivative estimates (any differentiator) see the held torque's smooth part,
  // which lags the samples by half a step: pair them with ½ (τ_{k−1} + τ_k). Using τ_k
  // instead is a half-sample timing error, ≈3 % in the k's on the docs/conventions.md §4 multisine.
  kMidpoint,
  // Exact right-limit accelerations (the simulator's, DatasetFromStates): τ_k.
  kHeld,
  // kHeld for datasets whose differentiator is "truth" (DatasetFromStates), else
  // kMidpoint.
  kAutomatic,
};

/// Fewest valid samples an equation-error estimator accepts (more than its unknowns).
inline constexpr std::size_t kMinEquationErrorSamples = 16;

/// The valid window, torques aligned as asked (kMidpoint at the first sample of the
/// record uses τ_0).
EquationErrorData ExtractValidWindow(const DifferentiatedDataset& data,
                                     TorqueAlignment alignment = TorqueAlignment::kAutomatic);
/// The valid windows of several records stacked in order (one piece each; the
/// alignment resolved per record), the rows of one regression over all of them.
EquationErrorData ExtractValidWindows(std::span<const DifferentiatedDataset> records,
                                      TorqueAlignment alignment = TorqueAlignment::kAutomatic);

/// Why the window cannot support an equation-error estimate, if it cannot: fewer than
/// `min_samples` valid samples (kInvalidData), both torques identically zero or the
/// states not moving (kInsufficientExcitation). nullopt when it can.
std::optional<Status> CheckEquationErrorData(const EquationErrorData& w, std::size_t min_samples);

/// Zero-phase low-pass: a second-order Butterworth section (bilinear transform, cutoff
/// `cutoff_hz`) run forward, then backward, from zero initial conditions. It is linear
/// and time-invariant, so applying it to every regressor column and to the torque of a
/// linear-in-parameters equation Φ p = τ leaves the equation exact (F[Φ] p = F[τ],
/// transients included) while removing the derivative noise above the cutoff. Requires
/// 0 < cutoff_hz < the Nyquist frequency (a CHECK).
void ZeroPhaseLowPass(double cutoff_hz, double sample_time_s, Eigen::Ref<Eigen::VectorXd> signal);

/// The triangular factors (estimators/least_squares.h) of the pitch and yaw channels'
/// augmented rows [φ_k y_k], `columns` values each, filled by fill(k, pitch_row, yaw_row)
/// for the rows k ∈ [0, w.size()) of `w`. With cutoff_hz > 0 each channel's columns are
/// time series zero-phase low-passed (ZeroPhaseLowPass) within each of w's pieces before
/// the factorization; otherwise the rows stream into the factors and no regressor matrix
/// is ever held. With `keep`, a channel's row k whose flag keep[ch][k] is 0 is left out
/// (a zero row) after the filtering; an empty flag vector keeps every row.
template <typename Fill>
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> ChannelFactors(const EquationErrorData& w, int columns,
                                                          double cutoff_hz, Fill fill,
                                                          const std::vector<unsigned char> (*keep)[2] = nullptr) {
  auto dropped = [keep](int ch, Eigen::Index k) {
    return keep != nullptr && !(*keep)[ch].empty() && (*keep)[ch][static_cast<std::size_t>(k)] == 0;
  };
  const Eigen::Index rows = w.size();
  if (cutoff_hz > 0.0) {
    Eigen::MatrixXd pitch(rows, columns), yaw(rows, columns);
    for (Eigen::Index k = 0; k < rows; ++k) {
      auto pitch_row = pitch.row(k);
      auto yaw_row = yaw.row(k);
      fill(k, pitch_row, yaw_row);
    }
    Eigen::MatrixXd* channels[2] = {&pitch, &yaw};
    for (int ch = 0; ch < 2; ++ch) {
      for (const EquationErrorData::Piece& piece : w.pieces) {
        for (int j = 0; j < columns; ++j) {
          ZeroPhaseLowPass(cutoff_hz, piece.sample_time_s, channels[ch]->col(j).segment(piece.begin, piece.end - piece.begin));
        }
      }
      for (Eigen::Index k = 0; k < rows; ++k) {
        if (dropped(ch, k)) channels[ch]->row(k).setZero();
      }
    }
    return {AugmentedFactor(pitch.leftCols(columns - 1), pitch.rightCols(1)),
            AugmentedFactor(yaw.leftCols(columns - 1), yaw.rightCols(1))};
  }
  Eigen::RowVectorXd yaw_row(columns);
  RowBlockQr yaw_qr(columns);
  Eigen::MatrixXd pitch_factor = StreamedFactor(rows, columns, [&](Eigen::Index k, auto& pitch_row) {
    fill(k, pitch_row, yaw_row);
    // A zero row adds nothing to a factor.
    if (dropped(0, k)) pitch_row.setZero();
    if (dropped(1, k)) yaw_row.setZero();
    yaw_qr.AddRow(yaw_row);
  });
  return {std::move(pitch_factor), yaw_qr.R()};
}

/// The least squares of both channels' factors (ChannelFactors; `columns` unknowns, the
/// last factor column the torque side), column-scaled, stacked: solved once, then — with
/// `reweight` — again with each channel weighted by 1 / its first-pass residual norm (the
/// channels' equation errors differ in size). `rows` counts the regression's rows.
LeastSquaresSolution SolveChannelFactors(const Eigen::MatrixXd& pitch_factor, const Eigen::MatrixXd& yaw_factor,
                                         int columns, double max_condition_number, Eigen::Index rows, bool reweight);

/// Parameters with every value NaN: a stage fills in what it identifies.
Parameters UnknownParameters();

/// A Summary carrying a failure status and its message (estimate left empty).
Summary FailedSummary(Status status);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_EQUATION_ERROR_DATA_H_
