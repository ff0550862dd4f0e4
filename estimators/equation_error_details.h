#ifndef HOSMID_ESTIMATORS_EQUATION_ERROR_DETAILS_H_
#define HOSMID_ESTIMATORS_EQUATION_ERROR_DETAILS_H_

// What the equation-error strategies (eq9, eq11, separated, joint and their shared paper
// stages, estimators/paper_stages.h) report besides the common Summary fields: the typed
// details of their Summary (Summary::Details<EquationErrorDetails>()). The result
// document writes each figure that is set under "diagnostics" with the key of its name.

#include <array>
#include <optional>

#include "estimators/estimator.h"

namespace hosmid {

struct EquationErrorDetails {
  // The law of the gyroscope (Eq. 28): samples averaged, h, the spread of the ratios.
  std::optional<double> law_of_gyroscope_samples, law_of_gyroscope_h, law_of_gyroscope_ratio_spread;
  // Newton–Raphson on Eq. 31: iterations, start and final residual per inertia, and the
  // condition number of its regressor.
  std::optional<int> newton_iterations_Jy, newton_iterations_Jz;
  std::optional<double> newton_initial_Jy, newton_initial_Jz, newton_residual_Jy, newton_residual_Jz;
  std::optional<double> condition_number_newton_raphson;
  // The joint regression (large parameters from it, or the joint strategy itself); the
  // paper stages failed before it (large_parameters = auto).
  std::optional<double> condition_number_joint, residual_rms_pitch_Nm, residual_rms_yaw_Nm;
  bool paper_stages_failed = false;
  // Eq. 9: the condition numbers (column-scaled, unscaled) and the four samples solved on.
  std::optional<double> condition_number_eq9, condition_number_eq9_unscaled;
  std::array<std::optional<double>, 4> eq9_samples;
  // Eq. 11.
  std::optional<double> condition_number_eq11, condition_number_eq11_unscaled;
  // Eq. 34 per channel.
  std::optional<double> condition_number_separated_pitch, condition_number_separated_yaw;

  /// The figures that are set, under their result-document keys.
  void VisitFigures(const FigureVisitor& figure) const;
  bool operator==(const EquationErrorDetails&) const = default;
};

/// The equation-error details of `s`, made (empty) if it has none.
EquationErrorDetails& EquationErrorDetailsOf(Summary* s);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_EQUATION_ERROR_DETAILS_H_
